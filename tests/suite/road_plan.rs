//! `RoadSet::eval` (the plan resolved once: tables per track, shared distances per axle, copies
//! of shared profiles) against a direct evaluation of every wheel's profile, for each built-in
//! model's road inputs: the routing rules written out again here (delay `(x_max − x)/speed`
//! for a profile driven over, a track's own random road for each lateral position after the
//! first, seeded `seed + track·1_000_003`), each random road by its 200-cosine sum
//! `RandomRoad::at_distance`. A wheel that read the wrong track's table or the right table at
//! the wrong shift is off by millimetres; the table's interpolation error is below 1e-5 of the
//! road's standard deviation (`RoadTable`'s Hermite bound, checked in `road::table`).

use suspension_lab::catalog::Catalog;
use suspension_lab::lti::StateSpace;
use suspension_lab::mechanics;
use suspension_lab::road::{Profile, RandomRoad, RoadSet, RoadSpec};

/// Input `i`'s value at `t` by the routing rules, and the tolerance it is held to.
fn direct(
    specs: &[RoadSpec],
    names: &[String],
    x: &[f64],
    y: &[f64],
    i: usize,
    t: f64,
) -> (f64, f64) {
    let x_max = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut tracks: Vec<f64> = Vec::new();
    for yi in y {
        if !tracks.iter().any(|t| (t - yi).abs() < 1e-9) {
            tracks.push(*yi);
        }
    }
    let track = tracks
        .iter()
        .position(|t| (t - y[i]).abs() < 1e-9)
        .unwrap_or(0);
    let (mut sum, mut tol) = (0.0, 1e-15);
    for s in specs {
        match &s.target {
            Some(name) if *name == names[i] => sum += s.profile.value(t),
            Some(_) => {}
            None => {
                let delay = s.profile.speed().map_or(0.0, |v| (x_max - x[i]) / v);
                match &s.profile {
                    Profile::Random(r) => {
                        let road = if track == 0 {
                            r.clone()
                        } else {
                            RandomRoad::new(r.class, r.speed, r.seed + track as u64 * 1_000_003)
                        };
                        sum += road.at_distance(road.speed * (t - delay));
                        tol += 1e-5 * road.variance().sqrt();
                    }
                    p => sum += p.value(t - delay),
                }
            }
        }
    }
    (sum, tol)
}

/// Every input of `set` against [`direct`] at sample times, stage-like times between them and
/// times outside the tables (where the set falls back to the cosine sums).
fn check(
    model: &str,
    what: &str,
    set: &RoadSet,
    specs: &[RoadSpec],
    names: &[String],
    x: &[f64],
    y: &[f64],
) {
    let mut out = vec![0.0; names.len()];
    let mut times: Vec<f64> = (0..=3000).step_by(7).map(|k| k as f64 * 1e-3).collect();
    times.extend((0..3000).step_by(11).map(|k| k as f64 * 1e-3 + 3.7e-4));
    times.extend([-0.5, -1e-3, 3.0 + 1e-3, 3.5, 10.0]);
    for &t in &times {
        set.eval(t, &mut out);
        for (i, v) in out.iter().enumerate() {
            let (want, tol) = direct(specs, names, x, y, i, t);
            assert!(
                (v - want).abs() <= tol,
                "{model} {what}: input {} at t = {t}: {v} vs direct {want} (tol {tol:e})",
                names[i]
            );
        }
    }
}

#[test]
fn every_wheel_reads_its_track_at_its_delay_on_every_builtin_model() {
    let catalog = Catalog::builtin().expect("built-in models load");
    for model in ["quarter-car", "half-car", "mpv-pitch-plane", "full-car"] {
        let m = catalog.get(model).expect("model exists");
        let mech = mechanics::assemble(&m, &m.defaults()).expect("assembles");
        let ss = StateSpace::from_mechanics(&mech).expect("state space");
        let names: Vec<String> = ss.inputs[..ss.n_road].to_vec();
        let (x, y) = (&mech.road_x, &mech.road_y);
        let first = &names[0];
        let road_lists: Vec<Vec<String>> = vec![
            vec!["random:class=C,speed=20,seed=1".into()],
            vec!["random:class=H,speed=33,seed=7".into()],
            // a random road, a sine on every wheel (shared), a bump (delayed), one wheel's step
            vec![
                "random:class=C,speed=20,seed=1".into(),
                "sine:amplitude=0.01,freq=2".into(),
                "bump:height=0.05,length=0.5,speed=10,at=0.2".into(),
                format!("{first}=step:height=0.02,at=0.5"),
            ],
            // two random roads at different speeds, and more terms than the plan keeps on
            // the stack on the full car (5 profiles x 4 wheels)
            vec![
                "random:class=B,speed=30,seed=9".into(),
                "random:class=D,speed=12,seed=2".into(),
                "sine:amplitude=0.01,freq=3".into(),
                "bump:height=0.02,speed=5".into(),
                "step:height=0.01,at=1".into(),
            ],
        ];
        for roads in road_lists {
            let specs: Vec<RoadSpec> = roads
                .iter()
                .map(|r| RoadSpec::parse(r).expect("road parses"))
                .collect();
            let what = roads.join(" ");
            let plain = RoadSet::new(&specs, &names, x, y).expect("routes");
            check(
                model,
                &format!("{what} (cosine sums)"),
                &plain,
                &specs,
                &names,
                x,
                y,
            );
            let mut set = plain.clone();
            set.tabulate(-1e-3, 3.0 + 1e-3, None);
            check(
                model,
                &format!("{what} (tabulated)"),
                &set,
                &specs,
                &names,
                x,
                y,
            );
            // the axles 10 cm further back: the tables kept from `set` (they cover the run)
            let moved_x: Vec<f64> = x.iter().map(|v| v - 0.1).collect();
            let mut moved = RoadSet::new(&specs, &names, &moved_x, y).expect("routes");
            moved.tabulate(-1e-3, 3.0 + 1e-3, Some(&set));
            check(
                model,
                &format!("{what} (kept tables)"),
                &moved,
                &specs,
                &names,
                &moved_x,
                y,
            );
        }
    }
}
