use clap::{CommandFactory, FromArgMatches};
use std::io::Write;

/// mimalloc, not glibc's malloc: a run allocates and frees rasters of a
/// few hundred kB by the dozen (the target, the measures' SSIM planes),
/// and glibc hands each back to the kernel and faults it in again, with a
/// TLB shoot-down to the other thread per page (about 7000 page faults per
/// default run; with mimalloc about 260). The default job runs 0.88× as
/// long for it (BENCHMARKS.md); the bytes written are the same.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    // SIGINT, SIGTERM and SIGHUP: outputs are only ever renamed into place
    // complete, so all there is to clean up is the temporary files being
    // written; then exit 128 + the signal's number, as shells expect.
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        if let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) {
            std::thread::spawn(move || {
                if let Some(signal) = signals.forever().next() {
                    scribgen::output::file::remove_temporaries();
                    let name = match signal {
                        SIGINT => "interrupted",
                        SIGTERM => "terminated (SIGTERM)",
                        _ => "hung up (SIGHUP)",
                    };
                    let _ = writeln!(
                        std::io::stderr(),
                        "scribgen: {name}: files not yet renamed into place were left as they were"
                    );
                    std::process::exit(128 + signal);
                }
            });
        }
    }
    let matches = match scribgen::cli::Cli::command().try_get_matches() {
        Ok(m) => m,
        Err(e) if !e.use_stderr() => {
            // --help and --version go to stdout, which may be full or closed.
            let styled = e.render();
            let text = if std::io::IsTerminal::is_terminal(&std::io::stdout()) {
                styled.ansi().to_string()
            } else {
                styled.to_string()
            };
            if let Err(e) = scribgen::cli::write_stdout(text.as_bytes()) {
                if !e.message.is_empty() {
                    let _ = writeln!(std::io::stderr(), "scribgen: error: {e}");
                }
                std::process::exit(e.exit_code());
            }
            std::process::exit(0);
        }
        // `scribgen` alone: the commands to choose from, in one line too.
        Err(e) if e.kind() == clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            let command = scribgen::cli::Cli::command();
            let names: Vec<&str> = command
                .get_subcommands()
                .map(|c| c.get_name())
                .filter(|&name| name != "help")
                .collect();
            let _ = writeln!(
                std::io::stderr(),
                "scribgen: error: give a command: {} (see --help)",
                names.join(", ")
            );
            std::process::exit(2);
        }
        // Every other usage error in one line, like scribgen's own (clap
        // spreads one over a screen, with the usage and a pointer to --help).
        Err(e) => {
            let _ = writeln!(std::io::stderr(), "scribgen: {} (see --help)", one_line(&e));
            std::process::exit(2);
        }
    };
    let cli = scribgen::cli::Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    if let Err(e) = scribgen::cli::run(cli) {
        // An empty message is a quiet failure (the reader of stdout left).
        if !e.message.is_empty() {
            let _ = writeln!(std::io::stderr(), "scribgen: error: {e}");
        }
        std::process::exit(e.exit_code());
    }
}

/// A clap error as one line: its message (the lines of its first
/// paragraph joined, so that a list of missing arguments stays), then
/// what it suggests instead, if anything.
fn one_line(e: &clap::Error) -> String {
    use clap::error::{ContextKind, ContextValue};
    let text = e.render().to_string();
    let message: Vec<&str> = text
        .lines()
        .take_while(|line| !line.trim().is_empty())
        .map(str::trim)
        .collect();
    let mut line = message.join(" ");
    for kind in [
        ContextKind::SuggestedArg,
        ContextKind::SuggestedSubcommand,
        ContextKind::SuggestedValue,
    ] {
        match e.get(kind) {
            Some(ContextValue::String(s)) => line.push_str(&format!(": did you mean '{s}'?")),
            Some(ContextValue::Strings(s)) if !s.is_empty() => {
                line.push_str(&format!(": did you mean '{}'?", s.join("', '")))
            }
            _ => {}
        }
    }
    line
}
