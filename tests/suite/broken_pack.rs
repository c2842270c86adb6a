//! The lab with a broken pack: a lesson that does not load is listed in the pack home with its
//! error; a broken pack.toml opens the lessons found in the directory, with a notice, instead
//! of locking the class out (while `check` still fails).

use ratatui::backend::TestBackend;
use ratatui::Terminal;
use std::path::PathBuf;
use std::sync::Arc;
use suspension_lab::lesson::Pack;
use suspension_lab::progress::{Progress, BROKEN_PACK_VERSION};
use suspension_lab::tui::app::App;
use suspension_lab::tui::theme::Theme;
use suspension_lab::tui::view;

fn copy_example(tag: &str) -> PathBuf {
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/pack");
    let dir = std::env::temp_dir()
        .join(format!(
            "suspension-lab-broken-{tag}-{}",
            std::process::id()
        ))
        .join("week-3");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("models")).expect("dir");
    for f in [
        "pack.toml",
        "01-one-dof.md",
        "02-add-a-wheel.md",
        "models/one-dof.toml",
        "models/bus.toml",
    ] {
        std::fs::copy(src.join(f), dir.join(f)).expect("copy");
    }
    dir
}

fn screen(pack: Pack) -> String {
    let key = pack.progress_key("ann");
    let app = App::home(Arc::new(pack), Progress::new(key), None, Theme::default());
    let mut t = Terminal::new(TestBackend::new(120, 40)).expect("terminal");
    t.draw(|f| view::view(&app, f)).expect("draw");
    t.backend().to_string()
}

#[test]
fn a_lesson_that_does_not_load_is_listed_with_its_error() {
    let dir = copy_example("lesson");
    // the second lesson loses its front matter's closing line
    let text = std::fs::read_to_string(dir.join("02-add-a-wheel.md")).expect("read");
    let broken = text.replacen("+++", "", 2).replacen("", "+++\n", 1);
    std::fs::write(dir.join("02-add-a-wheel.md"), broken).expect("write");
    let pack = Pack::load(&dir).expect("the first lesson still opens");
    assert_eq!(pack.lessons.len(), 1);
    assert_eq!(pack.unloaded.len(), 1);
    assert_eq!(pack.unloaded[0].file, "02-add-a-wheel.md");
    let shown = screen(pack);
    assert!(shown.contains("✗  02-add-a-wheel.md:"), "{shown}");
    assert!(shown.contains("never closed"), "{shown}");
    let _ = std::fs::remove_dir_all(dir.parent().expect("parent"));
}

#[test]
fn a_broken_pack_toml_opens_what_can_be_opened() {
    let dir = copy_example("manifest");
    std::fs::write(
        dir.join("pack.toml"),
        "format_version = 1\nid = \"x\nlessons = [\n",
    )
    .expect("write");
    let pack = Pack::load(&dir).expect("the lessons in the directory open");
    assert_eq!(pack.lessons.len(), 2);
    assert!(pack.catalog.get("one-dof").is_some(), "its models too");
    let e = pack.manifest_error.clone().expect("what is wrong");
    assert!(e.contains("pack.toml:"), "{e}");
    assert_eq!(pack.progress_key("ann").pack, "week-3");
    assert_eq!(pack.progress_key("ann").version, BROKEN_PACK_VERSION);
    // check still fails
    let report = suspension_lab::lesson::check_dir(&dir);
    assert_eq!(report.exit_code(), 1);
    let _ = std::fs::remove_dir_all(dir.parent().expect("parent"));
}
