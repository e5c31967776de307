use clap::Parser;

fn main() {
    let cli = scribgen::cli::Cli::parse();
    if let Err(e) = scribgen::cli::run(cli) {
        eprintln!("scribgen: error: {e}");
        std::process::exit(e.exit_code());
    }
}
