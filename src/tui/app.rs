//! The lab's state (`App`), everything that can happen to it (`Message`) and the one place
//! where it changes (`update`), gathered under one name. The parts live one a file:
//! [`super::state`], [`super::message`], [`super::update`], [`super::live`],
//! [`super::sliders`] and the screens in [`super::screens`]. Rendering ([`super::view`]) only
//! reads this state.

pub use super::live::{output_pages, Live, ZOOMS};
pub use super::message::Message;
pub use super::screens::home::Home;
pub use super::screens::lesson::{LessonView, QuestionState};
pub use super::screens::sandbox::{Choice, Lab};
pub use super::side_view::SideView;
pub use super::sliders::{Slider, SliderExt, Target};
pub use super::state::{App, Screen};
pub use super::update::{update, update_live};
