//! The shipped models against values computed independently in Python (numpy 2.4 / scipy 1.17)
//! from hand-written M, C, K. Provenance: tests/reference/values.md, produced by
//! `python3 tests/reference/run_all.py` (each block names its script).

use std::sync::Arc;
use suspension_lab::analysis;
use suspension_lab::cancel::Token;
use suspension_lab::catalog::Catalog;
use suspension_lab::experiment::{BodeSpec, Experiment, Kind, Outcome, Simulation};
use suspension_lab::lti::StateSpace;
use suspension_lab::mechanics;
use suspension_lab::model::Model;
use suspension_lab::road::RoadSpec;

fn builtin(id: &str) -> Arc<Model> {
    Catalog::builtin().unwrap().get(id).unwrap()
}

fn close(got: f64, want: f64, tol: f64, what: &str) {
    let err = (got - want).abs() / want.abs().max(1e-12);
    assert!(
        err < tol,
        "{what}: got {got}, want {want} (rel err {err:e})"
    );
}

fn modes_of(id: &str, set: &[(&str, f64)]) -> analysis::Modes {
    let mut e = Experiment::new(builtin(id), Kind::Modes);
    for (k, v) in set {
        e.set(k, *v).unwrap();
    }
    match e.run().unwrap() {
        Outcome::Modes(m) => m,
        _ => unreachable!(),
    }
}

#[test]
fn quarter_car_matrices() {
    // values.md "Quarter car: matrices" (quarter_car.py)
    let m = builtin("quarter-car");
    let mech = mechanics::assemble(&m, &m.defaults()).unwrap();
    let ss = StateSpace::from_mechanics(&mech).unwrap();
    assert_eq!(mech.k.as_slice(), &[16812.0, -16812.0, -16812.0, 206812.0]);
    assert_eq!(mech.c.as_slice(), &[1000.0, -1000.0, -1000.0, 1000.0]);
    close(ss.a[(2, 0)], -57.97241379310345, 1e-14, "A[2,0]");
    close(ss.a[(3, 1)], -3446.866666666667, 1e-14, "A[3,1]");
    close(ss.b[(3, 0)], 3166.6666666666665, 1e-14, "B[3,0]");
    close(ss.b[(3, 1)], -0.016666666666666666, 1e-14, "B[3,1]");
    let acc = ss.output_index("body_accel").unwrap();
    close(
        ss.d[(acc, 1)],
        0.0034482758620689655,
        1e-14,
        "D[body_accel,u]",
    );
    let td = ss.output_index("tire_deflection").unwrap();
    assert_eq!(ss.d[(td, 0)], -1.0);
}

#[test]
fn quarter_car_modes() {
    // values.md "Quarter car: modes"; acceptance: bounce near 1.16 Hz, wheel hop near 9.35 Hz
    let m = modes_of("quarter-car", &[]);
    close(m.undamped[0].freq_hz, 1.1606958278576542, 1e-9, "f1");
    close(m.undamped[1].freq_hz, 9.350475721706383, 1e-9, "f2");
    close(m.undamped[0].shape[0], 0.05868065443559936, 1e-8, "φ1 body");
    close(
        m.undamped[1].shape[1],
        0.12900849903831696,
        1e-8,
        "φ2 wheel",
    );
    close(m.damped[0].freq_hz, 1.169414422317503, 1e-9, "fn1");
    close(m.damped[0].damping_ratio, 0.19996625316215325, 1e-8, "ζ1");
    close(m.damped[1].freq_hz, 9.280763048193545, 1e-9, "fn2");
    close(m.damped[1].damping_ratio, 0.14727806746130287, 1e-8, "ζ2");
    // the hand estimates of the issue, within 1 %
    close(m.undamped[0].freq_hz, 1.161501450714149, 1e-2, "hand f1");
    close(m.undamped[1].freq_hz, 9.343990187869233, 1e-2, "hand f2");
}

#[test]
fn quarter_car_bode() {
    // values.md "Quarter car: frequency response (input road)"
    let m = builtin("quarter-car");
    let mech = mechanics::assemble(&m, &m.defaults()).unwrap();
    let ss = StateSpace::from_mechanics(&mech).unwrap();
    let body = ss.output_index("body").unwrap();
    let wheel = ss.output_index("wheel").unwrap();
    for (f, db, ph, out) in [
        (1.0, 7.89581523104586, -33.18495693798263, body),
        (5.0, -15.503428953568301, -125.10548267058589, body),
        (9.35, -14.237656026020112, -195.9497699419671, body),
        (20.0, -43.10765103202428, -266.3944484343108, body),
        (9.35, 9.916595826758156, -93.3965534056306, wheel),
    ] {
        let fr = analysis::bode(&ss, 0, out, (0.01, f, 800), &Token::never()).unwrap();
        let n = fr.f_hz.len() - 1;
        close(fr.f_hz[n], f, 1e-12, "grid end");
        close(fr.magnitude_db[n], db, 1e-9, "magnitude dB");
        assert!(
            (fr.phase_deg[n] - ph).abs() < 1e-7,
            "phase at {f}: {} vs {ph}",
            fr.phase_deg[n]
        );
    }
    // acceptance: two resonance peaks road → body
    let mut e = Experiment::new(
        m,
        Kind::Bode(BodeSpec {
            from: Some("road".into()),
            to: Some("body".into()),
            ..Default::default()
        }),
    );
    let Outcome::Bode(fr) = e.run().unwrap() else {
        unreachable!()
    };
    assert_eq!(fr.peaks.len(), 2, "{:?}", fr.peaks);
    close(fr.peaks[0].f_hz, 1.130681471566913, 1e-6, "peak 1 f");
    close(
        fr.peaks[0].magnitude_db,
        8.968952250066645,
        1e-9,
        "peak 1 dB",
    );
    close(fr.peaks[1].f_hz, 8.815437076911534, 1e-6, "peak 2 f");
    close(
        fr.peaks[1].magnitude_db,
        -13.647492652414376,
        1e-9,
        "peak 2 dB",
    );
}

#[test]
fn quarter_car_step_response() {
    // values.md "Quarter car: step response (road step 0.05 m)": exact (expm) at the samples
    let mut e = Experiment::new(
        builtin("quarter-car"),
        Kind::Simulate(Simulation {
            roads: vec![RoadSpec::parse("step:height=0.05").unwrap()],
            outputs: vec!["body".into()],
            t_end: 10.0,
            dt: 5e-4,
            ..Default::default()
        }),
    );
    let Outcome::Series(s) = e.run().unwrap() else {
        unreachable!()
    };
    let y = s.output("body").unwrap();
    for (t, want) in [
        (0.1, 0.02378354013879837),
        (0.25, 0.06504406504768398),
        (0.5, 0.0698527976883738),
        (1.0, 0.044757975404124066),
        (2.0, 0.05125543586471226),
    ] {
        let k = (t / 5e-4f64).round() as usize;
        assert!(
            (y[k] - want).abs() < 1e-11,
            "body({t}) = {} vs {want}",
            y[k]
        );
    }
    let m = analysis::metrics(&s.t, y, s.final_values[0], &s.event);
    assert!(
        (m.peak - 0.07943374329086342).abs() < 1e-6,
        "peak {}",
        m.peak
    );
    assert!(
        (m.peak_time - 0.38346966703137436).abs() <= 5e-4,
        "t_peak {}",
        m.peak_time
    );
    assert!((m.overshoot_pct.unwrap() - 58.86748658172682).abs() < 1e-3);
    let ts = m.settling.time().unwrap();
    assert!((ts - 2.643700994341463).abs() <= 5e-4, "settling {ts}");
}

#[test]
fn half_car_damping_sweep_of_paper_000() {
    // values.md "Half car: step response of front_body to a unit step on `front`"
    let cases = [
        (
            500.0,
            [
                1.4154529314292854,
                1.384458278035746,
                1.0639048863139204,
                1.0876300408904456,
            ],
            1.7410333012664299,
        ),
        (
            1500.0,
            [
                1.3664355944602349,
                1.1612273162662317,
                1.002406813374959,
                1.0045720788410166,
            ],
            1.4571407509972467,
        ),
        (
            3000.0,
            [
                1.2718376713160302,
                1.0649709942135654,
                0.9955146465668269,
                0.9999695598041638,
            ],
            1.272861099987146,
        ),
        (
            4000.0,
            [
                1.2073559178020807,
                1.0478901057660228,
                0.9999637220834628,
                1.000000572902751,
            ],
            1.2222006412296156,
        ),
    ];
    let mut peaks = Vec::new();
    for (c, at, peak) in cases {
        let mut e = Experiment::new(
            builtin("half-car"),
            Kind::Simulate(Simulation {
                roads: vec![RoadSpec::parse("front=step:height=1").unwrap()],
                outputs: vec!["front_body".into()],
                t_end: 2.0,
                ..Default::default()
            }),
        );
        e.set("c", c).unwrap();
        let Outcome::Series(s) = e.run().unwrap() else {
            unreachable!()
        };
        let y = s.output("front_body").unwrap();
        for (t, want) in [0.25, 0.5, 1.0, 2.0].iter().zip(at) {
            let k = (t / 1e-3f64).round() as usize;
            assert!(
                (y[k] - want).abs() < 1e-10,
                "c={c}: front_body({t}) = {} vs {want}",
                y[k]
            );
        }
        let m = analysis::metrics(&s.t, y, None, &s.event);
        assert!((m.peak - peak).abs() < 1e-5, "c={c}: peak {}", m.peak);
        peaks.push(m.peak);
    }
    // the paper's figure: lower damping, more overshoot
    assert!(peaks.windows(2).all(|w| w[0] > w[1]));
}

#[test]
fn half_car_modes() {
    // values.md "Half car: modes"
    let m = modes_of("half-car", &[]);
    for (got, want) in m.undamped.iter().zip([
        1.174378059493023,
        1.3579301111819018,
        10.563764555572547,
        10.566036037020533,
    ]) {
        close(got.freq_hz, want, 1e-9, "half-car undamped");
    }
    for (got, (f, z)) in m.damped.iter().zip([
        (1.194404243705272, 0.2826617141429372),
        (1.3898346726400996, 0.32827879187255604),
        (10.323485787880223, 0.26427608827534765),
        (10.386645379983833, 0.2611660319947915),
    ]) {
        close(got.freq_hz, f, 1e-9, "half-car fn");
        close(got.damping_ratio, z, 1e-8, "half-car ζ");
    }
    // c = 4000: one pair becomes two real eigenvalues (values.md, "damped modes for c = 4000")
    let m = modes_of("half-car", &[("c", 4000.0)]);
    let real: Vec<f64> = m
        .damped
        .iter()
        .filter(|d| d.eigenvalue.im == 0.0)
        .map(|d| d.eigenvalue.re)
        .collect();
    assert_eq!(real.len(), 2, "{:?}", m.damped);
    let mut real = real;
    real.sort_by(f64::total_cmp);
    close(real[0], -20.558673331817836, 1e-8, "real λ");
    close(real[1], -7.320545794626436, 1e-8, "real λ");
}

#[test]
fn mpv_free_response_from_front_wheel_displacement() {
    // values.md "MPV pitch plane: free response from front_wheel = 0.05 m" (expm)
    let mut e = Experiment::new(
        builtin("mpv-pitch-plane"),
        Kind::Simulate(Simulation {
            initial: vec![("front_wheel".into(), 0.05)],
            outputs: vec![
                "pitch".into(),
                "front_wheel".into(),
                "rear_wheel".into(),
                "heave".into(),
            ],
            t_end: 1.0,
            ..Default::default()
        }),
    );
    let Outcome::Series(s) = e.run().unwrap() else {
        unreachable!()
    };
    let rows = [
        (
            0.01,
            [
                -4.975788408548461e-05,
                0.036987028171898896,
                7.863997107196062e-07,
                -4.5825580304633864e-05,
            ],
        ),
        (
            0.05,
            [
                -0.005843516427383837,
                -0.020567549450097502,
                0.0007338993772150069,
                -0.0055792992148513305,
            ],
        ),
        (
            0.1,
            [
                -0.009320994390613168,
                0.0012085644963142517,
                -4.1229217619563254e-05,
                -0.00990148685506348,
            ],
        ),
        (
            0.5,
            [
                0.0021259847636612757,
                0.0005815440971405783,
                0.00031082193949636766,
                0.004196689426218331,
            ],
        ),
    ];
    for (t, want) in rows {
        let k = (t / 1e-3f64).round() as usize;
        for (i, w) in want.iter().enumerate() {
            let got = s.outputs[i].2[k];
            assert!(
                (got - w).abs() < 1e-12,
                "{}({t}) = {got} vs {w}",
                s.outputs[i].0
            );
        }
    }
    let m = modes_of("mpv-pitch-plane", &[]);
    for (got, want) in m.undamped.iter().zip([
        1.417563775567899,
        1.716860015238713,
        12.626273425548044,
        12.630118409884533,
    ]) {
        close(got.freq_hz, want, 1e-9, "mpv undamped");
    }
    for (got, (f, z)) in m.damped.iter().zip([
        (1.4463983665256464, 0.30786614952366104),
        (1.7705579606942445, 0.37573709103974),
        (12.247068871531699, 0.28664881036079326),
        (12.37456308213771, 0.28175978270265567),
    ]) {
        close(got.freq_hz, f, 1e-9, "mpv fn");
        close(got.damping_ratio, z, 1e-8, "mpv ζ");
    }
}

#[test]
fn full_car_modes() {
    // values.md "Full car: modes"
    let m = modes_of("full-car", &[]);
    let want = [
        1.9037685076380793,
        2.2308839869965147,
        2.486224486935685,
        9.787856472947482,
        9.82547032365363,
        9.840395384987307,
        9.854125878651162,
    ];
    for (got, w) in m.undamped.iter().zip(want) {
        close(got.freq_hz, w, 1e-9, "full-car undamped");
    }
    // mode 1 is roll: its roll entry 0.2227173296432316 (mass-normalised)
    let roll = m.dofs.iter().position(|d| d == "roll").unwrap();
    close(
        m.undamped[0].shape[roll],
        0.2227173296432316,
        1e-8,
        "roll shape",
    );
    let complex: Vec<(f64, f64)> = m
        .damped
        .iter()
        .filter(|d| d.eigenvalue.im > 0.0)
        .map(|d| (d.freq_hz, d.damping_ratio))
        .collect();
    let want = [
        (2.324089641628979, 0.5970872723304242),
        (3.532072904188232, 0.7827464636936249),
        (5.318384507264957, 0.4744362918357667),
        (6.215268225084368, 0.7377024586332107),
        (8.048493758525371, 0.6711697085481512),
        (9.787856472947475, 0.5420149737986778),
    ];
    assert_eq!(complex.len(), 6);
    for ((f, z), (wf, wz)) in complex.iter().zip(want) {
        close(*f, wf, 1e-8, "full-car fn");
        close(*z, wz, 1e-7, "full-car ζ");
    }
}

/// A simulation of a built-in model (parameters `set`), as the CLI would run it.
fn series_of(id: &str, set: &[(&str, f64)], sim: Simulation) -> suspension_lab::experiment::Series {
    let mut e = Experiment::new(builtin(id), Kind::Simulate(sim));
    for (k, v) in set {
        e.set(k, *v).unwrap();
    }
    match e.run().unwrap() {
        Outcome::Series(s) => s,
        _ => unreachable!(),
    }
}

fn body_metrics_for_step_at(at: f64) -> analysis::Metrics {
    let s = series_of(
        "quarter-car",
        &[],
        Simulation {
            roads: vec![RoadSpec::parse(&format!("step:height=0.05,at={at}")).unwrap()],
            outputs: vec!["body".into()],
            dt: 5e-4,
            t_end: at + 10.0,
            ..Default::default()
        },
    );
    let y = s.output("body").unwrap();
    analysis::metrics(&s.t, y, s.final_values[0], &s.event)
}

/// t_peak and settling count from the first input event: moving the step from 0.5 s to 2 s
/// leaves them unchanged (they were 3.1 and 4.6 s from t = 0), and both equal the reference
/// step response of values.md "Quarter car: step response" (a step at 0, SciPy).
#[test]
fn metrics_count_from_the_step_not_from_t0() {
    let a = body_metrics_for_step_at(0.5);
    let b = body_metrics_for_step_at(2.0);
    assert!((a.peak_time - b.peak_time).abs() < 1e-9, "{a:?} vs {b:?}");
    let (ta, tb) = (a.settling.time().unwrap(), b.settling.time().unwrap());
    assert!((ta - tb).abs() < 1e-9, "settling {ta} vs {tb}");
    assert!(
        (a.peak_time - 0.38346966703137436).abs() <= 5e-4,
        "{}",
        a.peak_time
    );
    assert!((ta - 2.643700994341463).abs() <= 5e-4, "settling {ta}");
    // band: 2 % of the static change 0.05 m
    assert!((a.band - 0.001).abs() < 1e-15, "band {}", a.band);
}

/// A response still outside its band at t_end is "not settled" (never t_end), and the
/// static value and the value at t_end are two numbers: half car, c = 500, unit step on the
/// front input, t_end = 2 s: static 1 (the body follows the road), front_body(2 s) =
/// 1.0876300408904456 (values.md "Half car: step response", SciPy).
#[test]
fn unsettled_response_and_static_vs_at_t_end() {
    let s = series_of(
        "half-car",
        &[("c", 500.0)],
        Simulation {
            roads: vec![RoadSpec::parse("front=step:height=1").unwrap()],
            outputs: vec!["front_body".into()],
            t_end: 2.0,
            ..Default::default()
        },
    );
    let y = s.output("front_body").unwrap();
    let m = analysis::metrics(&s.t, y, s.final_values[0], &s.event);
    assert_eq!(m.settling, analysis::Settling::NotSettled);
    assert!((m.static_value.unwrap() - 1.0).abs() < 1e-12);
    assert!(
        (m.at_t_end - 1.0876300408904456).abs() < 1e-10,
        "{}",
        m.at_t_end
    );
    let text = suspension_lab::report::series_text(&s);
    assert!(text.contains("not settled"), "{text}");
    assert!(
        text.contains("t_peak and settling from the step at 0 s"),
        "{text}"
    );
    assert!(
        text.contains("static") && text.contains("at t_end"),
        "{text}"
    );
}

/// Sine and random roads keep the car moving: no settling time, static value or overshoot.
#[test]
fn no_settling_on_sine_or_random_roads() {
    for road in [
        "sine:amplitude=0.01,freq=1.5",
        "random:class=C,speed=20,seed=1",
    ] {
        let s = series_of(
            "quarter-car",
            &[],
            Simulation {
                roads: vec![RoadSpec::parse(road).unwrap()],
                outputs: vec!["body".into()],
                t_end: 3.0,
                ..Default::default()
            },
        );
        let m = analysis::metrics(&s.t, s.output("body").unwrap(), s.final_values[0], &s.event);
        assert_eq!(m.settling, analysis::Settling::NotApplicable, "{road}");
        assert_eq!((m.static_value, m.overshoot_pct), (None, None), "{road}");
        assert!(!s.event.settles, "{road}");
        let text = suspension_lab::report::series_text(&s);
        assert!(text.contains("no settling time"), "{text}");
    }
}

/// An initial condition is an event at t = 0; its static change is 0, so the band is 2 % of
/// peak |y| (the initial offset here) and there is no overshoot.
#[test]
fn initial_condition_band_from_peak() {
    let s = series_of(
        "quarter-car",
        &[],
        Simulation {
            initial: vec![("body".into(), 0.02)],
            outputs: vec!["body".into()],
            t_end: 8.0,
            ..Default::default()
        },
    );
    assert_eq!(s.event.kind, "initial condition");
    let m = analysis::metrics(&s.t, s.output("body").unwrap(), s.final_values[0], &s.event);
    assert!((m.peak - 0.02).abs() < 1e-15);
    assert!((m.band - 0.02 * 0.02).abs() < 1e-15);
    assert_eq!(m.overshoot_pct, None);
    assert!(m.settling.time().is_some());
}
