//! The TUI's errors, one enum per concern: why a chart shows no result, why the sandbox cannot
//! open an experiment, why a typed slider value is refused, why the lab stops. Their messages
//! are the ones the screens show, word for word.

use crate::control::ControlError;
use crate::experiment::ExperimentError;
use crate::model::ValueError;
use crate::road::RoadError;
use crate::scenario::ScenarioError;

/// Why a live chart shows no result (drawn in the chart's place).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ChartError {
    /// Nothing is solved yet (a new experiment whose first solve has not arrived): the chart
    /// area stays empty.
    #[error("")]
    NotSolved,
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error(transparent)]
    Experiment(#[from] ExperimentError),
    #[error(transparent)]
    Sandbox(#[from] SandboxError),
    /// The metrics of a `compare` directive cannot be taken from the model's outputs.
    #[error(transparent)]
    Metrics(#[from] ControlError),
    #[error("the chart has no experiment")]
    NoExperiment,
    #[error("not a time response")]
    NotTimeResponse,
    /// One labelled run of an overlay or a comparison failed ("pid: ...").
    #[error("{label}: {source}")]
    Run {
        label: String,
        #[source]
        source: Box<ChartError>,
    },
    /// Every overlaid run failed: each one's [`ChartError::Run`], joined by "; ".
    #[error("{}", join(.0))]
    NoRun(Vec<ChartError>),
    #[error("internal error: the solver panicked; please report it")]
    Panicked,
}

impl ChartError {
    /// `source` as the failure of the run labelled `label`.
    pub fn run(label: &str, source: ChartError) -> ChartError {
        ChartError::Run {
            label: label.to_string(),
            source: Box::new(source),
        }
    }
}

fn join(errors: &[ChartError]) -> String {
    errors
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("; ")
}

/// Why the sandbox cannot open a model or build one of its experiments.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SandboxError {
    /// A parameter override is unknown or out of range.
    #[error(transparent)]
    Value(#[from] ValueError),
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error(transparent)]
    Controller(#[from] ControlError),
    #[error(transparent)]
    Road(#[from] RoadError),
    /// The sandbox's chart cannot be built.
    #[error(transparent)]
    Chart(#[from] Box<ChartError>),
    /// The model (its id) has no actuator.
    #[error("model '{0}' has no actuator; PID and LQR need one (add [[actuators]] to the model)")]
    NoActuator(String),
    /// The model (its id) has no `*travel` output.
    #[error("model '{0}' has no travel output for the PID")]
    NoTravel(String),
    /// The model (its id) has none of the outputs the LQR weights.
    #[error("model '{0}' has no outputs to weight for the LQR")]
    NothingToWeight(String),
}

/// Why a value typed into a slider is refused (shown under the sliders).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SliderInputError {
    /// `example` is a value to type instead, formatted.
    #[error("'{text}' is not a number; type e.g. {example}")]
    NotANumber { text: String, example: String },
    /// The slider's name.
    #[error("{0} must be a finite number")]
    NotFinite(String),
    /// The slider's name, range and unit, and the value typed, formatted.
    #[error("{name} must be between {min} and {max} {unit} (got {got})")]
    OutOfRange {
        name: String,
        min: String,
        max: String,
        unit: String,
        got: String,
    },
}

/// Why the terminal lab stops with an error.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LabError {
    #[error(transparent)]
    Sandbox(#[from] SandboxError),
    #[error("terminal error: {0}")]
    Terminal(#[source] std::io::Error),
}
