//! The `suspension-lab` binary: the command line, and (without a subcommand) the lessons.

use clap::Parser;
use suspension_lab::catalog::Catalog;
use suspension_lab::cli::{self, Cli, Command};

fn main() {
    let args = Cli::parse();
    let mut catalog = match Catalog::builtin() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: a built-in model does not load (a bug, please report):\n{e}");
            std::process::exit(2);
        }
    };
    // with --pack, the pack's own models are known to every model command too
    if let (Some(dir), Some(cmd)) = (&args.pack, &args.command) {
        if !matches!(cmd, cli::Command::Check { .. }) {
            match suspension_lab::lesson::Pack::load(dir) {
                Ok(pack) => catalog = pack.catalog,
                Err(e) => eprintln!(
                    "{}",
                    suspension_lab::report::sanitize(&format!(
                        "warning: --pack {}: {e}",
                        dir.display()
                    ))
                ),
            }
        }
    }
    let code = match &args.command {
        Some(Command::Lab { model, set }) => lab(&catalog, model, set),
        // the server's threads log to stderr: it must not stay locked by this thread
        Some(cmd @ Command::Serve(_)) => cli::run_command_with(
            cmd,
            &cli::Globals::of(&args),
            &catalog,
            &mut std::io::stdout(),
            &mut std::io::stderr(),
        ),
        Some(cmd) => {
            let stdout = std::io::stdout();
            let stderr = std::io::stderr();
            cli::run_command_with(
                cmd,
                &cli::Globals::of(&args),
                &catalog,
                &mut stdout.lock(),
                &mut stderr.lock(),
            )
        }
        None => home(args.pack.as_deref(), args.progress.as_deref()),
    };
    std::process::exit(code);
}

/// `suspension-lab lab MODEL`: the terminal sandbox.
fn lab(catalog: &Catalog, model: &str, set: &[String]) -> i32 {
    use std::io::IsTerminal;
    let model = match catalog.resolve(model) {
        Ok(m) => m,
        Err(e) => {
            eprintln!(
                "error: {}",
                suspension_lab::report::sanitize(&e.to_string())
            );
            return 1;
        }
    };
    let overrides = match cli::parse_assignments(set, "--set") {
        Ok(o) => o,
        Err(e) => {
            eprintln!(
                "error: {}",
                suspension_lab::report::sanitize(&e.to_string())
            );
            return 1;
        }
    };
    if !std::io::stdout().is_terminal() {
        eprintln!("error: the lab needs a terminal (stdout is not one)");
        return 1;
    }
    match suspension_lab::tui::run_lab(model, &overrides) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!(
                "error: {}",
                suspension_lab::report::sanitize(&e.to_string())
            );
            1
        }
    }
}

/// `suspension-lab [--pack DIR]`: the lessons in the terminal.
fn home(pack: Option<&std::path::Path>, progress: Option<&std::path::Path>) -> i32 {
    use std::io::IsTerminal;
    let pack = match pack {
        Some(dir) => suspension_lab::lesson::Pack::load(dir),
        None => suspension_lab::lesson::Pack::builtin(),
    };
    let pack = match pack {
        Ok(p) => p,
        Err(e) => {
            eprintln!(
                "error: {}",
                suspension_lab::report::sanitize(&e.to_string())
            );
            return 1;
        }
    };
    if !std::io::stdout().is_terminal() {
        eprintln!(
            "error: the lessons need a terminal (stdout is not one); see `suspension-lab --help`"
        );
        return 1;
    }
    let store = suspension_lab::lesson::progress::ProgressStore::locate(progress);
    match suspension_lab::tui::run_home(pack, store) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!(
                "error: {}",
                suspension_lab::report::sanitize(&e.to_string())
            );
            1
        }
    }
}
