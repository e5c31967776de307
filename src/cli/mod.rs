//! The command line: parse flags, call the library, report. All printing
//! happens here (the library never prints). One module per command.

/// `eprintln!` that never panics: a full or closed stderr loses the line.
macro_rules! log_line {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($t)*);
    }};
}

/// `eprint!` that never panics.
macro_rules! log_text {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stderr(), $($t)*);
    }};
}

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
pub use scribble_args::{BackboneArgs, GaArgs, PageArgs, Pens, RasterArgs, ScribbleArgs};

/// The parsed command line of the `scribgen` binary.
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
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands of `scribgen`.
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
    crate::budget::check_env()?;
    let own = match &cli.command {
        Command::Draw(a) => Some(a.threads.threads),
        Command::Compare(a) => Some(a.threads.threads),
        Command::Eval(_) | Command::Profiles(_) | Command::Batch(_) => None,
    };
    let typed = match own {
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
    // --threads, else RAYON_NUM_THREADS (checked like the flag: rayon would
    // start 100 000 threads if told to), else all cores.
    let threads = match typed {
        Some(n) => Some(check_threads(n as f64, "--threads", &n.to_string())?),
        None => match std::env::var_os("RAYON_NUM_THREADS") {
            Some(v) => {
                let text = v.to_string_lossy().into_owned();
                match text.trim().parse::<f64>() {
                    // 0 means "all cores" to rayon.
                    Ok(0.0) => None,
                    Ok(n) => Some(check_threads(n, "RAYON_NUM_THREADS", &text)?),
                    Err(_) => return Err(threads_error("RAYON_NUM_THREADS", &text)),
                }
            }
            None => None,
        },
    };
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = threads.unwrap_or(cores);
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global()
        .map_err(|e| Error::runtime(format!("cannot start {threads} threads: {e}")))?;
    match cli.command {
        Command::Draw(args) => draw::run(&args),
        Command::Compare(args) => compare::run(&args),
        Command::Eval(args) => eval::run(&args),
        Command::Profiles(args) => profiles::run(&args),
        Command::Batch(args) => batch::run(&args),
    }
}

/// Most worker threads (`--threads`, `RAYON_NUM_THREADS`).
pub const MAX_THREADS: usize = 1024;

fn threads_error(source: &str, text: &str) -> Error {
    let shown = if source.starts_with("--") {
        format!("{source} {text}")
    } else {
        format!("{source}={text}")
    };
    Error::usage(format!(
        "{shown} is out of range: use a whole number from 1 to {MAX_THREADS}"
    ))
}

fn check_threads(n: f64, source: &str, text: &str) -> Result<usize, Error> {
    if n.fract() == 0.0 && (1.0..=MAX_THREADS as f64).contains(&n) {
        Ok(n as usize)
    } else {
        Err(threads_error(source, text))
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

/// The file `path` names, as far as it can be told before it exists: the
/// canonical path when it exists, else its folder's canonical path joined
/// with its name.
fn file_identity(path: &Path) -> std::path::PathBuf {
    if let Ok(p) = path.canonicalize() {
        return p;
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    match (dir.canonicalize(), path.file_name()) {
        (Ok(d), Some(name)) => d.join(name),
        _ => path.to_path_buf(),
    }
}

/// Refuses two outputs of one run that name the same file (one would
/// silently replace the other), e.g. `-o d.png --target-out d.png`.
fn refuse_same_outputs(outputs: &[(&str, &Path)]) -> Result<(), Error> {
    let ids: Vec<std::path::PathBuf> = outputs.iter().map(|o| file_identity(o.1)).collect();
    for i in 0..outputs.len() {
        for j in 0..i {
            if ids[i] == ids[j] {
                return Err(Error::usage(format!(
                    "{} '{}' and {} '{}' name the same file: give each output its own name",
                    outputs[j].0,
                    outputs[j].1.display(),
                    outputs[i].0,
                    outputs[i].1.display()
                )));
            }
        }
    }
    Ok(())
}

/// Reads and decodes an image ([`crate::read::image::open`]).
pub fn load_image(path: &Path) -> Result<image::DynamicImage, Error> {
    crate::read::image::open(path)
}

/// Writes `bytes` to standard output and flushes. A full or failing stdout
/// is a runtime error with a message; a reader that went away (broken pipe)
/// is a quiet failure ([`Error::quiet`]). Never a panic.
pub fn write_stdout(bytes: &[u8]) -> Result<(), Error> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(bytes).and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(Error::quiet()),
        Err(e) => Err(Error::runtime(format!("cannot write to stdout: {e}"))),
    }
}
