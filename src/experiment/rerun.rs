//! The benchmark workload of one slider move (`suspension-lab bench`, `benches/slider.rs`).

use super::ExperimentError;
use crate::analysis;
use crate::lti::StateSpace;
use crate::mechanics;
use crate::model::Model;
use crate::solve::{self, LinearSystem};
use nalgebra::DVector;
use std::sync::Arc;

/// The work of one slider move, timed by `bench` and the criterion benchmark: re-assemble with
/// one parameter changed, an exact step response over 5 s at 1 kHz, a 400-point Bode plot and
/// the modes. Returns a checksum so the work cannot be optimised away.
pub fn slider_rerun(model: &Arc<Model>, param: usize, value: f64) -> Result<f64, ExperimentError> {
    let mut params = model.defaults();
    if let Some(p) = params.get_mut(param) {
        *p = value;
    }
    let mech = mechanics::assemble(model, &params).map_err(ExperimentError::from)?;
    let ss = StateSpace::from_mechanics(&mech).map_err(ExperimentError::from)?;
    let height = 0.05;
    let road = |t: f64, w: &mut DVector<f64>| {
        let w = w.as_mut_slice();
        w.fill(0.0);
        if t >= 0.0 {
            w[0] = height;
        }
    };
    let plant = LinearSystem {
        a: &ss.a,
        b: &ss.b,
        input: &road,
    };
    // the step holds its height from t = 0 on
    let until = |t: f64| if t < 0.0 { 0.0 } else { f64::INFINITY };
    let sys = solve::WithHolds {
        sys: &plant,
        until: &until,
    };
    // one eigendecomposition for the time response and the Bode plot
    let modal = crate::lti::ModalForm::new(&ss.a).map_err(ExperimentError::from)?;
    let (c0, d0) = (ss.c.rows(0, 1).into_owned(), ss.d.rows(0, 1).into_owned());
    let x0 = DVector::zeros(ss.n_states());
    let run = solve::Run::new(&sys, &x0, 1e-3, 5.0);
    let out = solve::exact_outputs(run, Some(&modal), &c0, &d0).map_err(ExperimentError::from)?;
    let y_sum: f64 = out.y.iter().flatten().sum();
    let never = crate::cancel::Token::never();
    let fr = analysis::bode_with(&ss, &modal, (0, 0), (0.1, 100.0, 400), &never)
        .map_err(ExperimentError::from)?;
    let modes = analysis::modes_with(&mech, &modal).map_err(ExperimentError::from)?;
    Ok(y_sum + fr.magnitude_db.iter().sum::<f64>() + modes.undamped[0].freq_hz)
}
