//! The command line: parse flags, call the library, report. All printing
//! happens here (the library never prints). One module per command.

mod batch;
mod compare;
mod draw;
mod eval;
mod plotter;
mod profiles;
mod progress;
mod scribble_args;

use crate::Error;
use clap::{Parser, Subcommand};
use std::path::Path;

pub use batch::BatchArgs;
pub use compare::CompareArgs;
pub use draw::DrawArgs;
pub use eval::EvalArgs;
pub use plotter::PlotterArgs;
pub use profiles::ProfilesArgs;
pub use scribble_args::ScribbleArgs;

#[derive(Parser, Debug)]
#[command(
    name = "scribgen",
    version,
    about = "Scribble art for pen plotters from photographs"
)]
pub struct Cli {
    /// Worker threads of draw and compare (also accepted after them; see
    /// `scribgen draw --help`).
    #[arg(long)]
    pub threads: Option<usize>,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Draw a scribble of INPUT.
    Draw(DrawArgs),
    /// Draw INPUT with several backbones and compare them side by side.
    Compare(CompareArgs),
    /// Measure a written drawing (.svg, .png, .hpgl) against the LoG target of its input.
    Eval(EvalArgs),
    /// List the built-in plotter profiles, or show one.
    Profiles(ProfilesArgs),
    /// Draw every image of a folder into a mirrored folder, with a manifest.
    Batch(BatchArgs),
}

/// The worker threads of the commands that draw, shared by `draw` and
/// `compare` (`batch` has `--jobs`).
#[derive(clap::Args, Debug, Clone)]
pub struct ThreadsArgs {
    /// Worker threads [default: all cores, or RAYON_NUM_THREADS when set];
    /// scoring uses at most one per core. Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<(), Error> {
    let own = match &cli.command {
        Command::Draw(a) => Some(a.threads.threads),
        Command::Compare(a) => Some(a.threads.threads),
        Command::Eval(_) | Command::Profiles(_) | Command::Batch(_) => None,
    };
    let threads = match own {
        Some(own) => own.or(cli.threads),
        None if cli.threads.is_some() => {
            let (name, fix) = match &cli.command {
                Command::Batch(_) => ("batch", "use --jobs"),
                Command::Eval(_) => ("eval", "drop it"),
                _ => ("profiles", "drop it"),
            };
            return Err(Error::usage(format!(
                "--threads is for draw and compare; {name} does not use it: {fix}"
            )));
        }
        None => None,
    };
    if let Some(threads) = threads {
        if !(1..=1024).contains(&threads) {
            return Err(Error::usage(format!(
                "--threads {threads} is out of range: use a value from 1 to 1024"
            )));
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build_global()
            .map_err(|e| Error::runtime(format!("cannot start {threads} threads: {e}")))?;
    }
    match cli.command {
        Command::Draw(args) => draw::run(&args),
        Command::Compare(args) => compare::run(&args),
        Command::Eval(args) => eval::run(&args),
        Command::Profiles(args) => profiles::run(&args),
        Command::Batch(args) => batch::run(&args),
    }
}

fn check_png_size(size: u32) -> Result<(), Error> {
    if (16..=16384).contains(&size) {
        Ok(())
    } else {
        Err(Error::usage(format!(
            "--png-size {size} is out of range: use a value from 16 to 16384"
        )))
    }
}

/// Checks an optional side output's extension.
fn side_output_format(path: &Path, flag: &str, allowed: &[&str]) -> Result<(), Error> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if ext.as_deref().is_some_and(|e| allowed.contains(&e)) {
        Ok(())
    } else {
        Err(Error::usage(format!(
            "{flag} '{}': use a file ending in .{}",
            path.display(),
            allowed.join(" or .")
        )))
    }
}

fn refuse_input_as_output(input: &Path, output: &Path) -> Result<(), Error> {
    let same = match (input.canonicalize(), output.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => input == output,
    };
    if same {
        return Err(Error::usage(format!(
            "output '{}' is the input image: choose another output name",
            output.display()
        )));
    }
    Ok(())
}

/// Reads and decodes an image ([`crate::input::open`]).
pub fn load_image(path: &Path) -> Result<image::DynamicImage, Error> {
    crate::input::open(path)
}
