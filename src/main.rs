//! The `suspension-lab` binary: the command line, and (without a subcommand) the lessons.

use clap::Parser;
use suspension_lab::catalog::Catalog;
use suspension_lab::cli::{self, Cli};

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
                Err(e) => eprintln!("warning: --pack {}: {e}", dir.display()),
            }
        }
    }
    let code = match &args.command {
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
        None => {
            eprintln!("the lesson UI is not built yet; try `suspension-lab --help`");
            1
        }
    };
    std::process::exit(code);
}
