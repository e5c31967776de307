//! Writing output files safely: into a temporary file beside the destination,
//! then renamed into place, so a failed or interrupted run never leaves a
//! partial file or clobbers the previous one.

use crate::Error;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Temporary files being written right now, for [`remove_temporaries`].
static IN_FLIGHT: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Deletes every temporary file still being written: for an interrupt
/// handler, so that Ctrl-C leaves nothing behind.
pub fn remove_temporaries() {
    let files = IN_FLIGHT.lock().unwrap_or_else(|e| e.into_inner());
    for path in files.iter() {
        let _ = std::fs::remove_file(path);
    }
}

/// The output formats, chosen by file extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Svg,
    Png,
    /// HP-GL for pen plotters (`.hpgl`, `.plt`).
    Hpgl,
    /// G-code for GRBL-style pen plotters (`.gcode`, `.nc`).
    Gcode,
}

impl Format {
    /// The format for `path`'s extension, or a usage error naming the valid ones.
    pub fn from_path(path: &Path) -> Result<Self, Error> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some(ext) => Self::from_name(ext).ok_or_else(|| unknown(path)),
            None => Err(unknown(path)),
        }
    }
}

impl Format {
    /// The format called `name` (an extension without the dot, or `hpgl`).
    pub fn from_name(name: &str) -> Option<Self> {
        match name.to_ascii_lowercase().as_str() {
            "svg" => Some(Self::Svg),
            "png" => Some(Self::Png),
            "hpgl" | "plt" => Some(Self::Hpgl),
            "gcode" | "nc" => Some(Self::Gcode),
            _ => None,
        }
    }

    /// The usual file extension.
    pub fn extension(self) -> &'static str {
        match self {
            Self::Svg => "svg",
            Self::Png => "png",
            Self::Hpgl => "hpgl",
            Self::Gcode => "gcode",
        }
    }

    /// True for the plotter languages, which need a profile and paper.
    pub fn is_plotter(self) -> bool {
        matches!(self, Self::Hpgl | Self::Gcode)
    }
}

fn unknown(path: &Path) -> Error {
    Error::usage(format!(
        "cannot tell the output format of '{}': use a .svg, .png, .hpgl/.plt or .gcode/.nc extension",
        path.display()
    ))
}

/// Checks, before any work, that `path` can be written: its folder exists and
/// accepts a new file.
pub fn check_writable(path: &Path) -> Result<(), Error> {
    let dir = parent_dir(path);
    if !dir.is_dir() {
        return Err(Error::runtime(format!(
            "cannot write '{}': folder '{}' does not exist (create it first)",
            path.display(),
            dir.display()
        )));
    }
    if path.is_dir() {
        return Err(Error::usage(format!(
            "cannot write '{}': it is a folder; give a file name",
            path.display()
        )));
    }
    let probe = tempfile_in(&dir, path)?;
    drop(probe.file);
    let _ = std::fs::remove_file(&probe.path);
    Ok(())
}

/// Writes `bytes` to `path` atomically (temporary file + rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let dir = parent_dir(path);
    let mut temp = tempfile_in(&dir, path)?;
    track(&temp.path, true);
    let result = temp
        .file
        .write_all(bytes)
        .and_then(|_| temp.file.sync_all())
        .and_then(|_| std::fs::rename(&temp.path, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&temp.path);
    }
    track(&temp.path, false);
    result.map_err(|e| Error::runtime(format!("cannot write '{}': {e}", path.display())))
}

/// Registers (or forgets) a temporary file being written.
fn track(path: &Path, writing: bool) {
    let mut files = IN_FLIGHT.lock().unwrap_or_else(|e| e.into_inner());
    if writing {
        files.push(path.to_path_buf());
    } else {
        files.retain(|p| p != path);
    }
}

fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

struct TempFile {
    file: std::fs::File,
    path: PathBuf,
}

/// A new hidden file `.NAME.scribgen-PID-N.tmp` in `dir`.
fn tempfile_in(dir: &Path, target: &Path) -> Result<TempFile, Error> {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    for attempt in 0..100u32 {
        let path = dir.join(format!(
            ".{name}.scribgen-{}-{attempt}.tmp",
            std::process::id()
        ));
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
        {
            Ok(file) => return Ok(TempFile { file, path }),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => {
                return Err(Error::runtime(format!(
                    "cannot write '{}': {e} (check the folder's permissions)",
                    target.display()
                )));
            }
        }
    }
    Err(Error::runtime(format!(
        "cannot create a temporary file beside '{}'",
        target.display()
    )))
}
