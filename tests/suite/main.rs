//! The integration tests: one test crate (one binary to compile and link) with a module per
//! area. Before, each file under `tests/` was its own crate, and a fresh `cargo test` linked
//! twelve binaries, each with its own copy of the library's generic code and full debuginfo.
//!
//! Adding tests:
//! - to an area that exists, add `#[test]` functions to its module below;
//! - for a new area, put the file in this directory (`tests/suite/NAME.rs`, written as any
//!   integration test: `use suspension_lab::...`, `#[test] fn ...`) and add `mod NAME;` below,
//!   in alphabetical order. A `tests/NAME.rs` from another branch moves here with
//!   `git mv tests/NAME.rs tests/suite/NAME.rs` plus the `mod` line; then
//!   - paths relative to the file (`include_str!`, `insta::glob!`) get one more `../`
//!     (paths built from `env!("CARGO_MANIFEST_DIR")` stay as they are);
//!   - its insta snapshots move from `tests/snapshots/NAME__*.snap` to
//!     `tests/suite/snapshots/suite__NAME__*.snap` (insta prefixes the module path,
//!     `suite::NAME`), contents unchanged:
//!     `for f in tests/snapshots/NAME__*.snap; do git mv "$f" tests/suite/snapshots/suite__$(basename "$f"); done`
//!   - all modules share one process: temporary files need names no other test uses (the
//!     tests here use a prefix of their own plus the process id), and no test may change
//!     process-wide state (environment variables, the current directory).
//!
//! `cargo test --test suite MODULE::` runs one module (the filter is a substring of
//! `MODULE::test_name`). The binary the tests run is `env!("CARGO_BIN_EXE_suspension-lab")`,
//! built by cargo for the same run.

mod broken_pack;
mod check_packs;
// the SSH classroom's tests need the `classroom` feature (on by default)
#[cfg(feature = "classroom")]
mod classroom;
#[cfg(feature = "classroom")]
mod classroom_postgres;
mod cli_csv;
mod cli_snapshots;
mod control;
mod control_spec;
mod core_cancel;
mod core_closed_forms;
mod core_properties;
mod core_reference;
mod fuzz;
mod grades;
mod hostile_io;
mod hostile_model;
mod invalid_models;
mod lesson_check;
mod lesson_jobs;
mod lesson_nonlinear;
mod lesson_pack;
mod lesson_progress;
mod lesson_screen;
mod limits;
mod linear_validity;
mod modal_closed_loop;
mod modal_forms;
mod model_laws;
mod nonlinear_physics;
mod nonlinear_reference;
mod pack_new;
mod pack_reading;
mod progress_limits;
mod progress_tui;
mod road_plan;
mod scenario_api;
mod solver_conventions;
mod solver_limits;
mod terminal_frictions;
mod tmux;
mod tui_background;
mod tui_e2e;
mod tui_lesson_screen;
mod tui_page_fit;
mod tui_restore_e2e;
mod tui_session;
mod tui_snapshots;
mod typed_views;
mod variants;
