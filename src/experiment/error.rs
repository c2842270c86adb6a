//! Why an experiment could not run: typed causes, with the solver's, the model's and the
//! controller's errors as sources.

use crate::control;
use crate::solve::{self, Method};

/// Why an experiment could not run; messages are for students.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ExperimentError {
    /// The model cannot be assembled at these parameters.
    #[error(transparent)]
    Mechanics(#[from] crate::mechanics::MechanicsError),
    /// The state space cannot be built or analysed (never `LtiError::Cancelled`: a cancel
    /// becomes [`ExperimentError::Cancelled`]).
    #[error(transparent)]
    Lti(crate::lti::LtiError),
    /// The time integration failed (never `SolveError::Cancelled`, as above).
    #[error(transparent)]
    Solve(solve::SolveError),
    /// What was asked for is not valid (a name, a number, a road, a controller).
    #[error(transparent)]
    Input(#[from] InputError),
    /// A numerical step has no answer at these values.
    #[error(transparent)]
    Numerics(#[from] NumericsError),
    /// A controlled loop cannot run; `label` names the controller in a comparison.
    #[error("{}{cause}", .label.as_ref().map(|l| format!("{l}: ")).unwrap_or_default())]
    Unstable {
        label: Option<String>,
        #[source]
        cause: UnstableCause,
    },
    /// Whoever started the run cancelled it (a newer slider value, a page left): not a
    /// failure of the input; front ends drop the run without a message.
    #[error(transparent)]
    Cancelled(#[from] crate::cancel::Cancelled),
}

/// A cancelled solve is [`ExperimentError::Cancelled`]: the one cancelled outcome.
impl From<solve::SolveError> for ExperimentError {
    fn from(e: solve::SolveError) -> Self {
        match e {
            solve::SolveError::Cancelled(c) => ExperimentError::Cancelled(c),
            other => ExperimentError::Solve(other),
        }
    }
}

/// A cancelled modal form, Bode plot or modes are [`ExperimentError::Cancelled`].
impl From<crate::lti::LtiError> for ExperimentError {
    fn from(e: crate::lti::LtiError) -> Self {
        match e {
            crate::lti::LtiError::Cancelled(c) => ExperimentError::Cancelled(c),
            other => ExperimentError::Lti(other),
        }
    }
}

impl ExperimentError {
    /// True when the run was cancelled rather than failed.
    pub fn is_cancelled(&self) -> bool {
        matches!(self, ExperimentError::Cancelled(_))
    }

    /// This error with `label` (a controller's) in front, when it is about a controlled loop.
    pub fn labelled(self, label: &str) -> ExperimentError {
        match self {
            ExperimentError::Unstable { cause, .. } => ExperimentError::Unstable {
                label: Some(label.to_string()),
                cause,
            },
            other => other,
        }
    }
}

/// What is wrong with the experiment asked for.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum InputError {
    /// A name the model does not have (`kind`: "parameter", "output", …); `message` says
    /// which names there are.
    #[error("{message}")]
    Unknown {
        kind: &'static str,
        name: String,
        message: String,
    },
    /// A value that must be finite (`what`: "parameter 'c'", "initial body", …).
    #[error("{what} must be finite")]
    NotFinite { what: String },
    /// What the physics asked for cannot do (`exact` in nonlinear physics, a semi-active law
    /// in linear physics or on a damper without `c_min`/`c_max`): the message says what is
    /// missing.
    #[error("{0}")]
    Physics(String),
    #[error("dt must be > 0, got {0}")]
    BadStep(f64),
    #[error("t_end must be > 0, got {0}")]
    BadEnd(f64),
    /// Too many samples, or a bad dt/t_end pair, as the solver counts them.
    #[error(transparent)]
    Samples(solve::SolveError),
    #[error("frequency range must satisfy 0 < f_min < f_max, got {0} .. {1}")]
    BadFrequencyRange(f64, f64),
    #[error("points must be 2..100000, got {0}")]
    BadPoints(usize),
    #[error("the model has no inputs or outputs")]
    NoInputsOrOutputs,
    #[error(transparent)]
    Road(#[from] crate::road::RoadError),
    /// The controller's text or names are wrong (or its outputs for a comparison).
    #[error(transparent)]
    Controller(control::ControlError),
}

/// A numerical result that does not exist at these values.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum NumericsError {
    #[error("the state-space matrices are not finite")]
    NotFinite,
    /// A random road's sinusoid at `freq_hz` meets an undamped mode.
    #[error("a mode at {} Hz is undamped: a random road has no stationary state", crate::fmt_sig(*.freq_hz, 4))]
    NoStationaryState { freq_hz: f64 },
    #[error("the stationary state of the random road is not finite (an undamped mode)")]
    StationaryNotFinite,
    /// A broken invariant of the program, not of the student's input.
    #[error("internal: {0}")]
    Internal(&'static str),
}

/// Why a controlled loop cannot run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum UnstableCause {
    /// The closed loop is unstable or LQR has no solution.
    #[error(transparent)]
    Loop(control::ControlError),
    /// The numerical solution of the loop diverged at `t` s.
    #[error("the {} solution diverged at t = {} s; use a smaller dt or lower the gains", .method.name(), crate::fmt_sig(*.t, 4))]
    Diverged { method: Method, t: f64 },
}
