//! Invariants over random parameter values inside every slider range (proptest, seeded by
//! proptest's default deterministic config per test name; 32 cases each to keep debug runs quick).

use proptest::prelude::*;
use suspension_lab::analysis;
use suspension_lab::catalog::Catalog;
use suspension_lab::lti::StateSpace;
use suspension_lab::mechanics;

fn check_model(id: &str, fractions: &[f64]) -> Result<(), TestCaseError> {
    let model = Catalog::builtin().unwrap().get(id).unwrap();
    // every parameter somewhere in [min, max]; damping strictly positive keeps A stable
    let params: Vec<f64> = model
        .parameters
        .iter()
        .zip(fractions.iter().cycle())
        .map(|(p, f)| p.min + (p.max - p.min) * f)
        .map(|v| v.max(1e-3))
        .collect();
    let mech = mechanics::assemble(&model, &params).unwrap();
    let ss = StateSpace::from_mechanics(&mech).unwrap();
    // passive and damped: every eigenvalue in the open left half-plane
    for l in ss.eigenvalues().unwrap() {
        prop_assert!(l.re < 0.0, "{id}: eigenvalue {l} with params {params:?}");
    }
    // undamped modes are M-orthonormal
    let modes = analysis::undamped_modes(&mech).unwrap();
    let n = mech.dofs.len();
    let phi = nalgebra::DMatrix::from_fn(n, n, |i, j| modes[j].shape[i]);
    let g = phi.transpose() * &mech.m * &phi - nalgebra::DMatrix::identity(n, n);
    prop_assert!(g.amax() < 1e-9, "{id}: ΦᵀMΦ − I = {}", g.amax());
    // a road raised everywhere lifts the car rigidly: DC gain of every heave/wheel DOF is 1
    let dc = analysis::dc_gain(&ss).unwrap();
    for (i, name) in ss.outputs.iter().enumerate() {
        let total: f64 = (0..ss.n_road).map(|j| dc[(i, j)]).sum();
        if name.ends_with("wheel") || name.ends_with("body") || name == "heave" {
            prop_assert!(
                (total - 1.0).abs() < 1e-9,
                "{id}: DC gain of {name} = {total}"
            );
        }
        if name.ends_with("travel") || name == "pitch" || name == "roll" {
            prop_assert!(total.abs() < 1e-9, "{id}: DC gain of {name} = {total}");
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn quarter_car_invariants(f in proptest::collection::vec(0.0f64..1.0, 5)) {
        check_model("quarter-car", &f)?;
    }

    #[test]
    fn half_car_invariants(f in proptest::collection::vec(0.0f64..1.0, 11)) {
        check_model("half-car", &f)?;
    }

    #[test]
    fn full_car_invariants(f in proptest::collection::vec(0.0f64..1.0, 10)) {
        check_model("full-car", &f)?;
    }

    #[test]
    fn expressions_never_panic(s in "[-+*/^()a-z0-9. ,]{0,40}") {
        let _ = suspension_lab::expr::parse(&s);
    }

    #[test]
    fn road_specs_never_panic(s in "[a-z=:,.0-9A-H_-]{0,40}") {
        let _ = suspension_lab::road::RoadSpec::parse(&s);
    }
}
