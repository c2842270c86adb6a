//! LQR design on named outputs: `Q_state = C_yᵀ Q_y C_y` with cross terms, the Riccati
//! equation solved by [`super::care`], and the gain `K = R⁻¹ (Bᵀ P + Nᵀ)`.

use super::*;

/// An LQR design: gain, Riccati solution and closed-loop eigenvalues.
#[derive(Debug, Clone)]
pub struct LqrDesign {
    pub states: Vec<String>,
    pub actuators: Vec<String>,
    /// `u = −K (x − x_ss)`, actuators × states, N per state unit.
    pub k: DMatrix<f64>,
    pub p: DMatrix<f64>,
    /// `Q_state = C_yᵀ Q_y C_y`, `N = C_yᵀ Q_y D_yu`, `R_total = R + D_yuᵀ Q_y D_yu`.
    pub q_state: DMatrix<f64>,
    pub n_cross: DMatrix<f64>,
    pub r_total: DMatrix<f64>,
    /// Relative Riccati residual (see [`care::Care::residual`]).
    pub riccati_residual: f64,
    pub open_loop_eigenvalues: Vec<Complex<f64>>,
    pub closed_loop_eigenvalues: Vec<Complex<f64>>,
    /// What the student should know about the design (e.g. weights that give `K = 0`).
    pub warnings: Vec<String>,
}

/// `K` counts as zero when `‖BᵀP + Nᵀ‖_F ≤ ZERO_GAIN·(‖B‖_F ‖P‖_F + ‖N‖_F)`: the weighted
/// modes give the actuators nothing to do (round-off level, far below any real design).
pub const ZERO_GAIN: f64 = 1e-9;

pub(super) fn actuator_names(ss: &StateSpace) -> &[String] {
    &ss.inputs[ss.n_road..]
}

pub(super) fn no_actuators(model: &str) -> ControlError {
    ControlError::Spec(format!(
        "model '{model}' has no actuators; a controller needs an [[actuators]] entry in the model file"
    ))
}

/// The rows `(c, d)` of a named output, or of a state (`c` a unit row, `d = 0`).
pub(super) fn output_row(
    ss: &StateSpace,
    name: &str,
    model: &str,
) -> Result<(DVector<f64>, DVector<f64>), ControlError> {
    if let Some(i) = ss.output_index(name) {
        return Ok((ss.c.row(i).transpose(), ss.d.row(i).transpose()));
    }
    if let Some(i) = ss.states.iter().position(|s| s == name) {
        let mut c = DVector::zeros(ss.n_states());
        c[i] = 1.0;
        return Ok((c, DVector::zeros(ss.inputs.len())));
    }
    let mut known = ss.outputs.clone();
    known.extend(
        ss.states
            .iter()
            .filter(|s| !ss.outputs.contains(s))
            .cloned(),
    );
    Err(ControlError::Spec(crate::diag::unknown(
        "output", name, &known, model,
    )))
}

/// Designs an LQR for the actuators of `ss`: minimises `J = ∫ yᵀQ_y y + uᵀRu dt` with
/// `y = C_y x + D_yu u` (road = 0, coordinates relative to static equilibrium), i.e.
/// `Q = C_yᵀQ_yC_y`, cross term `N = C_yᵀQ_yD_yu`, `R + D_yuᵀQ_yD_yu`; `K = R⁻¹(BᵀP + Nᵀ)`.
/// Weights that see only modes the actuators cannot move (uncontrollable) give `K = 0`
/// ([`ZERO_GAIN`]): the design says so in `warnings`. `token` cancels the Riccati solve
/// ([`ControlError::Cancelled`]).
pub fn lqr(
    ss: &StateSpace,
    spec: &LqrSpec,
    model: &str,
    token: &crate::cancel::Token,
) -> Result<LqrDesign, ControlError> {
    let (n, nr) = (ss.n_states(), ss.n_road);
    let acts = actuator_names(ss).to_vec();
    let na = acts.len();
    if na == 0 {
        return Err(no_actuators(model));
    }
    let p = spec.weights.len();
    let mut cy = DMatrix::zeros(p, n);
    let mut dyu = DMatrix::zeros(p, na);
    let mut qy = DMatrix::zeros(p, p);
    for (i, (name, w)) in spec.weights.iter().enumerate() {
        if !(w.is_finite() && *w >= 0.0) {
            return Err(ControlError::Spec(format!(
                "LQR weight of '{name}' is {w}; weights must be finite and >= 0"
            )));
        }
        let (c, d) = output_row(ss, name, model)?;
        cy.set_row(i, &c.transpose());
        for j in 0..na {
            dyu[(i, j)] = d[nr + j];
        }
        qy[(i, i)] = *w;
    }
    let mut r = DMatrix::zeros(na, na);
    match &spec.r {
        RWeight::Scalar(x) => {
            if !(x.is_finite() && *x > 0.0) {
                return Err(ControlError::Spec(format!(
                    "LQR r is {x}; it must be > 0 (the price of force, 1/N²)"
                )));
            }
            r.fill_diagonal(*x);
        }
        RWeight::PerActuator(list) => {
            for (name, x) in list {
                let j = acts.iter().position(|a| a == name).ok_or_else(|| {
                    ControlError::Spec(crate::diag::unknown("actuator", name, &acts, model))
                })?;
                r[(j, j)] = *x;
            }
            if let Some(j) = (0..na).find(|&j| r[(j, j)].is_nan() || r[(j, j)] <= 0.0) {
                return Err(ControlError::Spec(format!(
                    "LQR r: actuator '{}' needs a weight > 0 (list every actuator: {})",
                    acts[j],
                    acts.join(", ")
                )));
            }
        }
    }
    let q_state = cy.transpose() * &qy * &cy;
    let n_cross = cy.transpose() * &qy * &dyu;
    let r_total = &r + dyu.transpose() * &qy * &dyu;
    let bu = ss.b.columns(nr, na).into_owned();
    let sol =
        care::solve_cross(&ss.a, &bu, &q_state, &r_total, &n_cross, token).map_err(
            |e| match e {
                care::CareError::Cancelled(c) => ControlError::Cancelled(c),
                e => ControlError::Riccati(e),
            },
        )?;
    let open = crate::lti::eigenvalues(&ss.a).map_err(|e| ControlError::Spec(e.to_string()))?;
    let mut warnings = Vec::new();
    let drive = (bu.transpose() * &sol.p + n_cross.transpose()).norm();
    let weighted = q_state.norm() > 0.0 || n_cross.norm() > 0.0;
    if weighted && drive <= ZERO_GAIN * (bu.norm() * sol.p.norm() + n_cross.norm()) {
        let names: Vec<&str> = spec
            .weights
            .iter()
            .filter(|(_, w)| *w > 0.0)
            .map(|(n, _)| n.as_str())
            .collect();
        warnings.push(format!(
            "K = 0: the weighted outputs ({}) see only modes the actuators cannot move (uncontrollable), so the controller applies no force; weight an output the actuators can move",
            names.join(", ")
        ));
    }
    Ok(LqrDesign {
        states: ss.states.clone(),
        actuators: acts,
        k: sol.k,
        p: sol.p,
        q_state,
        n_cross,
        r_total,
        riccati_residual: sol.residual,
        open_loop_eigenvalues: open,
        closed_loop_eigenvalues: sol.closed_loop_eigenvalues,
        warnings,
    })
}
