use clap::Parser;

fn main() {
    // Ctrl-C: outputs are only ever renamed into place complete, so all
    // there is to clean up is a temporary file being written.
    let _ = ctrlc::set_handler(|| {
        scribgen::output::file::remove_temporaries();
        eprintln!(
            "scribgen: interrupted (files not yet renamed into place were left as they were)"
        );
        std::process::exit(130);
    });
    if let Err(e) = scribgen::cli::run(scribgen::cli::Cli::parse()) {
        eprintln!("scribgen: error: {e}");
        std::process::exit(e.exit_code());
    }
}
