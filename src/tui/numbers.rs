//! A lesson page's numbers off the UI thread: its computed `{{ }}` values, the ones in its
//! questions' texts, and the answers a key asks for (grading a typed answer, revealing it,
//! judging a design) go to the jobs service like every solve ([`super::background`]).
//!
//! The page shows its text at once with "computing…" where a number goes; the number fills
//! in when its job ends. A key that needs an answer shows "checking…" and the keys go on
//! working meanwhile; leaving the page cancels what it still computes. Inline (the tests'
//! mode) the jobs run at once inside `update`, so a frame never shows "computing…".

use crate::cancel::{Cancelled, Token};
use crate::lesson::answer::Values;
use crate::lesson::design::Verdict;
use crate::lesson::inline::{self, Number};
use crate::lesson::Question;

use super::background::next_id;

/// What a number stands in for while it is computed.
pub const COMPUTING: &str = "computing…";

/// A job of a page's numbers or of a question's answer.
#[derive(Debug, Clone)]
pub struct NumberJob {
    pub panel: u64,
    pub generation: u64,
    pub ask: Ask,
}

/// What a [`NumberJob`] computes.
#[derive(Debug, Clone)]
pub enum Ask {
    /// Computed numbers of a text, by marker index.
    Inline(Vec<(usize, Number)>),
    /// A question's answer at the values on screen.
    Answer(Box<Question>, Values),
    /// A design challenge judged on the sliders' values.
    Judge(Box<Question>, Values),
}

/// The result of a [`NumberJob`].
#[derive(Debug, Clone)]
pub struct NumberDone {
    pub panel: u64,
    pub generation: u64,
    pub got: Got,
}

#[derive(Debug, Clone)]
pub enum Got {
    Inline(Vec<(usize, Result<String, String>)>),
    Answer(Result<f64, String>),
    Judge(Box<Verdict>),
    /// The job panicked (a bug): its numbers show as failed.
    Panicked,
}

impl NumberJob {
    /// Computes, checking `token` between numbers and inside each run.
    pub fn run(self, token: &Token) -> Result<NumberDone, Cancelled> {
        let got = match self.ask {
            Ask::Inline(numbers) => {
                let mut out = Vec::with_capacity(numbers.len());
                for (i, n) in numbers {
                    token.check()?;
                    out.push((i, n.compute(token)));
                }
                Got::Inline(out)
            }
            Ask::Answer(q, values) => Got::Answer(q.answer_at_cancellable(&values, token)),
            Ask::Judge(q, values) => match &q.design {
                Some(d) => Got::Judge(Box::new(crate::lesson::design::judge_cancellable(
                    &q, d, &values, token,
                ))),
                None => Got::Answer(Err("not a design question".into())),
            },
        };
        token.check()?;
        Ok(NumberDone {
            panel: self.panel,
            generation: self.generation,
            got,
        })
    }
}

impl NumberDone {
    /// What a panicked job of `panel` leaves.
    pub fn panicked(panel: u64, generation: u64) -> NumberDone {
        NumberDone {
            panel,
            generation,
            got: Got::Panicked,
        }
    }
}

/// One number of a text: being computed, computed, or why not.
#[derive(Debug, Clone, PartialEq)]
enum Slot {
    Computing,
    Value(String),
    Failed(String),
}

/// The computed numbers of one text (a page's Markdown, a question's texts).
#[derive(Debug, Clone)]
pub struct Numbers {
    /// Its panel for the jobs service.
    pub id: u64,
    slots: Vec<Slot>,
    /// The job it waits for.
    pending: Option<u64>,
    request: Option<NumberJob>,
}

impl Numbers {
    /// The numbers of a text, their job asked for (none when there are none).
    pub fn new(numbers: &[Number]) -> Numbers {
        let id = next_id();
        let generation = next_id();
        let any = !numbers.is_empty();
        Numbers {
            id,
            slots: vec![Slot::Computing; numbers.len()],
            pending: any.then_some(generation),
            request: any.then(|| NumberJob {
                panel: id,
                generation,
                ask: Ask::Inline(numbers.iter().cloned().enumerate().collect()),
            }),
        }
    }

    /// `text` with each marker replaced by its number, [`COMPUTING`], or `?`.
    pub fn fill(&self, text: &str) -> String {
        inline::fill(text, |i| match self.slots.get(i) {
            Some(Slot::Value(v)) => v.clone(),
            Some(Slot::Computing) => COMPUTING.to_string(),
            Some(Slot::Failed(_)) | None => "?".to_string(),
        })
    }

    /// True while its job is in flight.
    pub fn computing(&self) -> bool {
        self.pending.is_some()
    }

    /// Why each number that failed cannot be computed.
    pub fn failures(&self) -> impl Iterator<Item = &str> {
        self.slots.iter().filter_map(|s| match s {
            Slot::Failed(why) => Some(why.as_str()),
            _ => None,
        })
    }

    pub(crate) fn take_request(&mut self) -> Option<NumberJob> {
        self.request.take()
    }

    /// Takes a result if it is the one this text waits for; true if it was.
    pub(crate) fn apply(&mut self, done: &NumberDone) -> bool {
        if done.panel != self.id || self.pending != Some(done.generation) {
            return false;
        }
        self.pending = None;
        match &done.got {
            Got::Inline(values) => {
                for (i, v) in values {
                    if let Some(s) = self.slots.get_mut(*i) {
                        *s = match v {
                            Ok(v) => Slot::Value(v.clone()),
                            Err(e) => Slot::Failed(e.clone()),
                        };
                    }
                }
            }
            _ => {
                for s in &mut self.slots {
                    *s = Slot::Failed("the computation failed".into());
                }
            }
        }
        true
    }
}

/// What a key asked of a question's answer, waiting for it.
#[derive(Debug, Clone)]
pub enum Intent {
    /// Grade the typed text.
    Grade(String),
    /// Show the answer.
    Reveal,
    /// Judge the design on the sliders.
    Judge,
}

/// A question's answer job in flight: its panel, generation, what it is for and the values
/// it is computed at.
#[derive(Debug, Clone)]
pub struct Asking {
    pub panel: u64,
    pub generation: u64,
    pub intent: Intent,
    pub values: Values,
    pub(crate) request: Option<NumberJob>,
}

impl Asking {
    /// Asks for `q`'s answer (or its design's verdict) at `values`, as panel `panel`.
    pub fn new(panel: u64, q: &Question, intent: Intent, values: Values) -> Asking {
        let generation = next_id();
        let ask = match intent {
            Intent::Judge => Ask::Judge(Box::new(q.clone()), values.clone()),
            _ => Ask::Answer(Box::new(q.clone()), values.clone()),
        };
        Asking {
            panel,
            generation,
            intent,
            values,
            request: Some(NumberJob {
                panel,
                generation,
                ask,
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first page of the built-in pack with computed numbers.
    fn numbered_step() -> crate::lesson::Step {
        let pack = crate::lesson::Pack::builtin().expect("built-in pack");
        pack.lessons
            .iter()
            .flat_map(|l| l.steps.iter())
            .find(|s| !s.numbers.is_empty())
            .cloned()
            .expect("a page with computed numbers")
    }

    /// A cancelled job reports `Cancelled`, never values or an error; an uncancelled one
    /// gives the numbers the page's Markdown states when computed on this thread.
    #[test]
    fn a_cancelled_number_job_is_cancelled_and_a_finished_one_fills_the_text() {
        let step = numbered_step();
        let mut numbers = Numbers::new(&step.numbers);
        let job = numbers.take_request().expect("a job is asked for");
        assert!(numbers.take_request().is_none(), "once");
        let cancelled = Token::new();
        cancelled.cancel();
        assert!(matches!(job.clone().run(&cancelled), Err(Cancelled)));
        let done = job.run(&Token::never()).expect("runs");
        assert!(numbers.computing());
        assert!(numbers.apply(&done));
        assert!(!numbers.computing());
        let here = step.computed_markdown();
        let filled: Vec<String> = step
            .blocks
            .iter()
            .filter_map(|b| match b {
                crate::lesson::Block::Markdown(m) => Some(numbers.fill(m)),
                _ => None,
            })
            .collect();
        assert_eq!(filled, here);
        assert!(!filled.concat().contains(COMPUTING));
        // a late result of the same panel is not taken twice
        assert!(!numbers.apply(&done));
    }
}
