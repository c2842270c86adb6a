//! Everything that can happen to the app: the messages the key map produces and `update`
//! applies.

use super::screens::sandbox::Choice;

/// Everything that can happen to the app.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Message {
    Quit,
    /// Close the overlay, cancel typing, or go back a screen (quit from the first).
    Back,
    ToggleHelp,
    FocusNext,
    FocusPrev,
    /// Move the focused slider by this many steps (fractions are fine steps).
    Step(f64),
    ToMin,
    ToMax,
    Reset,
    ResetAll,
    EditStart,
    EditChar(char),
    EditBackspace,
    EditCommit,
    Choose(Choice),
    NextChoice,
    NextMethod,
    NextOutputs,
    ZoomIn,
    ZoomOut,
    NextMode,
    PrevMode,
    /// Pin the current curves (with the slider values in the legend).
    Pin,
    /// Drop every pinned curve.
    Unpin,
    /// Move the reading cursor by this fraction of the chart's x range.
    Cursor(f64),
    /// Hide the reading cursor.
    CursorOff,
    /// Show the poles in the complex plane instead of the chart, or back.
    TogglePoles,
    /// An animation tick (~20 per second while something moves).
    Tick,
    /// Pack home: open the selected lesson (at the step the student left) or sandbox.
    Open,
    NextStep,
    PrevStep,
    ScrollDown,
    ScrollUp,
    /// Scroll the page's equations and matrices sideways.
    ScrollRight,
    ScrollLeft,
    /// Folds the lesson text away (or back) so the experiment gets the room.
    FoldText,
    /// The next question of the page.
    NextQuestion,
    /// The next live experiment (chart, modes, compare) of the page.
    NextLive,
    /// Start typing an answer to the step's question.
    Answer,
    Hint,
    /// Give up: show the answer and the explanation.
    Reveal,
}
