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
        // A value its flag refuses: one line, like every other usage error
        // (clap adds a blank line and a pointer to --help).
        Err(e) if e.kind() == clap::error::ErrorKind::ValueValidation => {
            let text = e.render().to_string();
            let line = text.lines().next().unwrap_or_default();
            let _ = writeln!(std::io::stderr(), "scribgen: {line} (see --help)");
            std::process::exit(2);
        }
        Err(e) => e.exit(),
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
