//! Unit tests of the road profiles, their routing and their tables.

use super::*;

#[test]
fn parses_targets_and_kinds() {
    let s = RoadSpec::parse("front=step:height=1,at=0").unwrap();
    assert_eq!(s.target.as_deref(), Some("front"));
    assert_eq!(
        s.profile,
        Profile::Step {
            height: 1.0,
            at: 0.0
        }
    );
    let s = RoadSpec::parse("sine:amplitude=0.05,freq=1").unwrap();
    assert_eq!(s.target, None);
    assert!(RoadSpec::parse("stpe:height=1")
        .unwrap_err()
        .0
        .contains("unknown road kind"));
    assert!(RoadSpec::parse("step:hieght=1")
        .unwrap_err()
        .0
        .contains("did you mean 'height'"));
    assert!(RoadSpec::parse("step:height=abc").is_err());
    assert!(RoadSpec::parse("random:class=Z").is_err());
}

/// A 10 cm, 1 m bump at 10 m/s under a front and a rear wheel 2.5 m apart.
fn front_and_rear_bump() -> RoadSet {
    let spec = RoadSpec::parse("bump:height=0.1,length=1,speed=10,at=0").unwrap();
    RoadSet::new(
        &[spec],
        &["front".into(), "rear".into()],
        &[1.3, -1.2],
        &[0.0, 0.0],
    )
    .unwrap()
}

#[test]
fn rear_input_is_delayed_by_wheelbase_over_speed() {
    let set = front_and_rear_bump();
    let mut out = [0.0; 2];
    // front peak at s = 0.5 m → t = 0.05 s; rear 2.5 m later → t = 0.3 s
    set.eval(0.05, &mut out);
    assert!((out[0] - 0.1).abs() < 1e-12 && out[1] == 0.0);
    set.eval(0.3, &mut out);
    assert!((out[1] - 0.1).abs() < 1e-12 && out[0] == 0.0);
}

/// A road holds its value before each event and after a step or a bump; the rear wheel's
/// stretches are the front's delayed by wheelbase/speed (2.5 m at 10 m/s: 0.25 s).
#[test]
fn constant_stretches_end_at_the_next_event_of_any_wheel() {
    let step = Profile::Step {
        height: 0.1,
        at: 1.0,
    };
    assert_eq!(step.constant_until(0.2), 1.0);
    assert_eq!(step.constant_until(1.0), f64::INFINITY);
    let sine = Profile::Sine {
        amplitude: 0.01,
        freq: 1.0,
        at: 0.5,
    };
    assert_eq!(sine.constant_until(0.1), 0.5);
    assert_eq!(sine.constant_until(0.6), 0.6);
    let set = front_and_rear_bump();
    // front bump over [0, 0.1] s, rear over [0.25, 0.35] s
    assert_eq!(set.constant_until(-1.0), 0.0);
    assert_eq!(set.constant_until(0.05), 0.05);
    assert!((set.constant_until(0.12) - 0.25).abs() < 1e-12);
    assert_eq!(set.constant_until(0.3), 0.3);
    assert_eq!(set.constant_until(0.4), f64::INFINITY);
}

/// The tabulated set reads the cosine sums within the table's bound, front and delayed
/// rear alike; moving the axles by 20 cm keeps the same table (shared, not rebuilt).
#[test]
fn tabulated_roads_match_the_sums_and_survive_a_wheelbase_change() {
    let spec = RoadSpec::parse("random:class=C,speed=20,seed=1").unwrap();
    let names: Vec<String> = vec!["front".into(), "rear".into()];
    let plain = RoadSet::new(
        std::slice::from_ref(&spec),
        &names,
        &[1.3, -1.2],
        &[0.0, 0.0],
    )
    .unwrap();
    let mut set = plain.clone();
    set.tabulate(-1e-3, 3.0, None);
    let bound = set.tables[0].1.error_bound();
    let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
    for k in 0..=3000 {
        let t = k as f64 * 1e-3 + 3.7e-4;
        plain.eval(t, &mut a);
        set.eval(t, &mut b);
        assert!((a[0] - b[0]).abs() <= bound && (a[1] - b[1]).abs() <= bound);
    }
    let mut moved = RoadSet::new(&[spec], &names, &[1.4, -1.3], &[0.0, 0.0]).unwrap();
    moved.tabulate(-1e-3, 3.0, Some(&set));
    assert!(std::sync::Arc::ptr_eq(&moved.tables[0].1, &set.tables[0].1));
}

#[test]
fn random_road_variance_matches_iso8608_integral() {
    // ∫ Gd0 (n/n0)^-2 dn over [n1, n2] = Gd0 n0² (1/n1 − 1/n2); class C, Gd0 = 256e-6 m³.
    let r = RandomRoad::new(2, 20.0, 7);
    let expected = 256e-6 * 0.01 * (1.0 / 0.011 - 1.0 / 2.83);
    let rel = (r.variance() - expected).abs() / expected;
    assert!(rel < 1e-3, "variance {} vs {expected}", r.variance());
    // same seed, same profile
    assert_eq!(
        r.at_distance(12.3),
        RandomRoad::new(2, 20.0, 7).at_distance(12.3)
    );
}
