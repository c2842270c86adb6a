//! Active suspension control: PID on a named output and LQR with weights on named outputs,
//! closed-loop assembly for every solver, and passive-vs-active comparison metrics.
//!
//! Plant (see [`crate::lti`]): `x' = A x + B_r r + B_u u`, `y = C x + D_r r + D_u u`, `u` the
//! actuator forces in N (`u > 0` pushes the actuator's `from` point up and its `to` point down).
//!
//! Both controllers regulate to the **passive static equilibrium for the current road**, so a
//! road step changes the ride height without the controller fighting it:
//! - PID: `e = y − y_ss(r)`, `y_ss(r) = G_dc,r r` with the passive DC gain
//!   `G_dc,r = D_r − C A⁻¹ B_r`; `u = −(Kp e + Ki ∫e dt + Kd ẏ_f)`, `ẏ_f = (y − z)/tf`,
//!   `z' = (y − z)/tf` (first-order filtered derivative of the **measurement** y,
//!   `D(s) = s/(tf s + 1)`): P and I act on the error, D on y alone, so a road step moves the
//!   set-point without a derivative kick.
//! - LQR: `u = −K (x − x_ss(r))`, `x_ss(r) = −A⁻¹ B_r r`; `K` minimises
//!   `J = ∫ yᵀ Q_y y + uᵀ R u dt` with `y = C_y x + D_yu u` at `r = 0` ([`lqr`]).
//!
//! Positive gains act like extra springs/dampers on the measured output: `u = −Kp·travel` is a
//! spring between body and wheel, `u = −Kp·body_velocity` a skyhook damper, and `Kd` on `body`
//! is the same skyhook damper seen through the derivative filter,
//! `Kd s/(tf s + 1)·body = Kd/(tf s + 1)·body_velocity`. Where the output's rest value moves
//! with the road (`body` after a step), P and I pull towards the new rest value `y_ss(r)`, not
//! towards 0: they are springs to the new ride height, not to the old one.
//!
//! Force limits: each actuator's `max_force` from the model, or `umax=` in the controller
//! (`umax=none` removes it), clamps `u` to `[−umax, umax]`; the PID integrator then stops
//! integrating in the direction that deepens the saturation (clamping anti-windup).

pub mod care;
pub mod closed_loop;
pub mod compare;
pub mod lqr;
pub mod semi_active;
pub mod spec;

pub use closed_loop::*;
pub use lqr::*;
pub use semi_active::{SemiActiveLaw, SemiActiveSpec};
pub use spec::*;

use crate::lti::StateSpace;
use crate::mechanics::Mechanics;
use crate::solve::{Dynamics, Trajectory};
use nalgebra::{Complex, DMatrix, DVector};

/// Default time constant of the PID derivative filter, s: 1 ms puts the filter pole at
/// 1000 rad/s (159 Hz), well above the wheel hop (≈ 10 Hz), and keeps Euler/RK4 at dt = 1 ms
/// inside their stability limits (2 ms and 2.8 ms).
pub const DEFAULT_TF: f64 = 1e-3;

/// Why a controller cannot be built or run; messages are for students.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// The controller text or its names are wrong.
    #[error("{0}")]
    Spec(String),
    /// The closed loop is not asymptotically stable.
    #[error("{0}")]
    Unstable(String),
    /// The Riccati equation has no usable solution.
    #[error("LQR: {0}")]
    Riccati(#[from] care::CareError),
    /// Whoever started the design cancelled it: not an error of the input.
    #[error(transparent)]
    Cancelled(crate::cancel::Cancelled),
}

impl ControlError {
    /// True for [`ControlError::Cancelled`] (a front end drops it without a message).
    pub fn is_cancelled(&self) -> bool {
        matches!(self, ControlError::Cancelled(_))
    }
}
