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
                &mut Quiet(stdout.lock()),
                &mut Quiet(stderr.lock()),
            )
        }
        None => home(
            args.pack.as_deref(),
            args.progress.as_deref(),
            args.student.as_deref(),
        ),
    };
    std::process::exit(code);
}

/// `suspension-lab lab MODEL`: the terminal sandbox.
fn lab(catalog: &Catalog, model: &str, set: &[String]) -> i32 {
    exit_code((|| {
        let model = catalog.resolve(model).map_err(|e| e.to_string())?;
        let overrides = cli::parse_assignments(set, "--set").map_err(|e| e.to_string())?;
        terminal_check().map_err(|why| format!("the lab needs a terminal: {why}"))?;
        suspension_lab::tui::run_lab(model, &overrides).map_err(|e| e.to_string())
    })())
}

/// `suspension-lab [--pack DIR]`: the lessons in the terminal.
fn home(
    pack: Option<&std::path::Path>,
    progress: Option<&std::path::Path>,
    student: Option<&str>,
) -> i32 {
    exit_code((|| {
        let pack = match pack {
            Some(dir) => suspension_lab::lesson::Pack::load(dir),
            None => suspension_lab::lesson::Pack::builtin(),
        }
        .map_err(|e| e.to_string())?;
        terminal_check().map_err(|why| {
            format!("the lessons need a terminal: {why}; see `suspension-lab --help`")
        })?;
        let store = suspension_lab::progress::FileStore::locate(progress).map(|s| {
            std::sync::Arc::new(s) as std::sync::Arc<dyn suspension_lab::progress::ProgressStore>
        });
        suspension_lab::tui::run_home(pack, store, &cli::student_id(student))
            .map_err(|e| e.to_string())
    })())
}

/// 0, or 1 after printing the error (control characters made visible) on stderr.
fn exit_code(r: Result<(), String>) -> i32 {
    match r {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {}", suspension_lab::report::sanitize(&e));
            1
        }
    }
}

/// A writer that ends the program quietly (exit 0) when its reader has gone: with
/// `suspension-lab simulate ... | head` the pipe closes early, which is not an error.
struct Quiet<W: std::io::Write>(W);

impl<W: std::io::Write> Quiet<W> {
    fn quiet<T>(r: std::io::Result<T>) -> std::io::Result<T> {
        if let Err(e) = &r {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(0);
            }
        }
        r
    }
}

impl<W: std::io::Write> std::io::Write for Quiet<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        Self::quiet(self.0.write(buf))
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Self::quiet(self.0.flush())
    }
}

/// Whether the lab can take the terminal: stdin and stdout are terminals and this process
/// is in the terminal's foreground process group (`tcgetpgrp(0) == getpgrp()`). Started in
/// the background (`suspension-lab &`), reading keys would stop it with SIGTTIN instead.
fn terminal_check() -> Result<(), &'static str> {
    use std::io::IsTerminal;
    if !std::io::stdout().is_terminal() {
        return Err("stdout is not one");
    }
    if !std::io::stdin().is_terminal() {
        return Err("stdin is not one");
    }
    #[cfg(unix)]
    {
        // SAFETY: both calls only read the process's and the terminal's process group ids.
        let (fg, own) = unsafe { (libc::tcgetpgrp(0), libc::getpgrp()) };
        if fg != own {
            return Err(
                "it was started in the background (run it without `&`, or in its own terminal)",
            );
        }
    }
    Ok(())
}
