//! The screens of the lab, one a file: the pack home, a lesson page, the sandbox.

pub mod home;
pub mod lesson;
pub mod sandbox;
