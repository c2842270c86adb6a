//! Limits of the solvers against hostile numbers (issue 10, items 1 and 2): a sample count
//! from user numbers is checked before it is converted (never an overflow or a panic), and
//! rk45 has a step budget counted in steps, so a stiff problem or an input far faster than
//! the samples ends with an error that names the cause, the same on any machine load. None of
//! these tests is timed: the budget guarantees that they end.

use std::process::Command;
use std::sync::Arc;
use suspension_lab::catalog::Catalog;
use suspension_lab::experiment::{Experiment, ExperimentError, Kind, Simulation};
use suspension_lab::model::Model;
use suspension_lab::road::RoadSpec;
use suspension_lab::solve::{self, Method, SolveError, MAX_SAMPLES, RK45_STEP_BUDGET};

fn quarter_car() -> Arc<Model> {
    Catalog::builtin().unwrap().get("quarter-car").unwrap()
}

fn lab(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_suspension-lab"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn simulate(sim: Simulation) -> Result<(), ExperimentError> {
    Experiment::new(quarter_car(), Kind::Simulate(sim))
        .run()
        .map(|_| ())
}

#[test]
fn sample_count_is_checked_before_conversion() {
    // ⌊t_end/dt⌋ + 1 by hand: 5/0.001 → 5001; the limit itself passes, one more does not
    assert_eq!(solve::sample_count(1e-3, 5.0), Ok(5001));
    assert_eq!(
        solve::sample_count(1.0, (MAX_SAMPLES - 1) as f64),
        Ok(MAX_SAMPLES)
    );
    assert!(matches!(
        solve::sample_count(1.0, MAX_SAMPLES as f64),
        Err(SolveError::TooManySamples(_))
    ));
    // 1e8 / 1e-12 = 1e20 > usize::MAX; 5 / 5e-324 = inf
    for (dt, t_end) in [(1e-12, 1e8), (5e-324, 5.0), (1e-300, 5.0), (1e-300, 1e300)] {
        assert!(
            matches!(
                solve::sample_count(dt, t_end),
                Err(SolveError::TooManySamples(_))
            ),
            "dt {dt} t_end {t_end}"
        );
    }
}

#[test]
fn huge_sample_counts_are_an_error_in_every_front_end() {
    for args in [
        &["simulate", "quarter-car", "--t-end", "1e8", "--dt", "1e-12"][..],
        &["simulate", "quarter-car", "--dt", "5e-324"],
        &[
            "compare",
            "quarter-car",
            "--t-end",
            "1e8",
            "--dt",
            "1e-12",
            "--road",
            "step:height=0.05",
            "--controller",
            "pid:output=body_disp,kp=1000",
        ],
        &[
            "compare",
            "quarter-car",
            "--dt",
            "5e-324",
            "--road",
            "step:height=0.05",
            "--controller",
            "pid:output=body_disp,kp=1000",
        ],
    ] {
        let (rc, err) = lab(args);
        assert_eq!(rc, 1, "{args:?}: {err}");
        // the CLI's output budget (docs/limits.md) may refuse it first, before any solve
        assert!(
            err.contains("samples are too many") || err.contains("over the 268 MB budget"),
            "{args:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    // what a pack's dt slider at its minimum 1e-300 asks of the core (the lab and `check`)
    for dt in [1e-300, 5e-324] {
        let sim = Simulation {
            roads: vec![RoadSpec::parse("step:height=0.05").unwrap()],
            dt,
            ..Default::default()
        };
        let e = simulate(sim).unwrap_err();
        assert!(e.to_string().contains("samples are too many"), "{e}");
    }
}

fn rk45_budget_error(road: &str, set: Option<(&str, f64)>) {
    let sim = Simulation {
        roads: vec![RoadSpec::parse(road).unwrap()],
        method: Method::Rk45,
        ..Default::default()
    };
    let mut exp = Experiment::new(quarter_car(), Kind::Simulate(sim));
    if let Some((name, v)) = set {
        exp.set(name, v).unwrap();
    }
    let e = exp.run().unwrap_err();
    assert!(
        matches!(e, ExperimentError::Solve(SolveError::StepBudget { .. })),
        "{e:?}"
    );
    let text = e.to_string();
    assert!(
        text.contains("stiff") && text.contains("use exact"),
        "{text}"
    );
    assert!(text.contains(&RK45_STEP_BUDGET.to_string()), "{text}");
}

#[test]
fn rk45_gives_up_on_a_chirp_far_faster_than_the_samples() {
    rk45_budget_error("chirp:amplitude=0.01,f0=1,f1=1e15,duration=1", None);
}

#[test]
fn rk45_gives_up_on_a_stiff_quarter_car() {
    // mu = m_u / m_s = 1e-5: a wheel-hop mode of ~ sqrt(k_t / m_u) ≈ 5·10⁴ rad/s, far past
    // what the 1 ms samples need
    rk45_budget_error("step:height=0.05", Some(("mu", 1e-5)));
}
