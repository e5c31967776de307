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
/// handler, so that Ctrl-C leaves nothing behind. The list stays locked
/// for the rest of the process, so no new temporary file can be made
/// between this and the handler's exit (the main thread, still running,
/// waits at its next one).
pub fn remove_temporaries() {
    let files = IN_FLIGHT.lock().unwrap_or_else(|e| e.into_inner());
    for path in files.iter() {
        let _ = std::fs::remove_file(path);
    }
    std::mem::forget(files);
}

/// The output formats, chosen by file extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// SVG with one Inkscape layer per pen (`.svg`).
    Svg,
    /// A raster rendering (`.png`).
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

    /// True for the plotter languages, which need a profile and paper
    /// (and get their layout record beside them, for `eval`).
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
    // Outputs are renamed into place, which would replace a device or a
    // FIFO (as root, /dev/null itself) with a plain file.
    if path.symlink_metadata().is_ok() && !path.metadata().is_ok_and(|m| m.is_file()) {
        return Err(Error::usage(format!(
            "cannot write '{}': it is not a regular file (a device, FIFO or broken link); scribgen writes files, use -o - for stdout",
            path.display()
        )));
    }
    let probe = tempfile_in(&dir, path)?;
    drop(probe.file);
    let _ = std::fs::remove_file(&probe.path);
    untrack(&probe.path);
    Ok(())
}

/// Writes `bytes` to `path` atomically (temporary file + rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    write_set(&[(path, bytes)])
}

/// Writes several files as a set: every temporary file first (written and
/// synced), then all renamed into place. When any temporary cannot be
/// written (a full disk, a missing permission) every temporary is removed
/// and every old file is kept, so a run never leaves some outputs new and
/// others old. The renames run under the same lock the signal handler takes
/// ([`remove_temporaries`]), so an interrupt lands before or after them.
pub fn write_set(files: &[(&Path, &[u8])]) -> Result<(), Error> {
    write_set_then(files, || Ok(()))
}

/// [`write_set`] with one more output, `last`, written once every
/// temporary file is (standard output, which cannot be taken back): when
/// it fails, the temporaries are removed and no file is replaced.
pub fn write_set_then(
    files: &[(&Path, &[u8])],
    last: impl FnOnce() -> Result<(), Error>,
) -> Result<(), Error> {
    let mut temps: Vec<PathBuf> = Vec::with_capacity(files.len());
    let discard = |temps: &[PathBuf]| {
        for t in temps {
            let _ = std::fs::remove_file(t);
            untrack(t);
        }
    };
    for &(path, bytes) in files {
        let dir = parent_dir(path);
        let mut temp = match tempfile_in(&dir, path) {
            Ok(t) => t,
            Err(e) => {
                discard(&temps);
                return Err(e);
            }
        };
        temps.push(temp.path.clone());
        if let Err(e) = temp
            .file
            .write_all(bytes)
            .and_then(|_| temp.file.sync_all())
        {
            discard(&temps);
            return Err(Error::io(
                format!(
                    "cannot write '{}': {e}; no output was changed",
                    path.display()
                ),
                path,
                e,
            ));
        }
    }
    if let Err(e) = last() {
        discard(&temps);
        return Err(e);
    }
    let mut in_flight = IN_FLIGHT.lock().unwrap_or_else(|e| e.into_inner());
    let mut failure = None;
    for (&(path, _), temp) in files.iter().zip(&temps) {
        if failure.is_none()
            && let Err(e) = std::fs::rename(temp, path)
        {
            failure = Some(Error::io(
                format!("cannot write '{}': {e}", path.display()),
                path,
                e,
            ));
        }
        if failure.is_some() {
            let _ = std::fs::remove_file(temp);
        }
        in_flight.retain(|p| p != temp);
    }
    drop(in_flight);
    match failure {
        Some(e) => Err(e),
        None => {
            sync_dirs(files.iter().map(|f| f.0));
            Ok(())
        }
    }
}

/// Syncs the folders of `paths`, so that the renames survive a crash.
fn sync_dirs<'a>(paths: impl Iterator<Item = &'a Path>) {
    let mut dirs: Vec<PathBuf> = paths.map(parent_dir).collect();
    dirs.sort();
    dirs.dedup();
    for dir in dirs {
        if let Ok(d) = std::fs::File::open(&dir) {
            let _ = d.sync_all();
        }
    }
}

/// Forgets a temporary file [`tempfile_in`] registered, once it is gone.
fn untrack(path: &Path) {
    let mut files = IN_FLIGHT.lock().unwrap_or_else(|e| e.into_inner());
    files.retain(|p| p != path);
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

/// The longest file name most file systems take, bytes.
const NAME_MAX: usize = 255;

/// The name of temporary file `attempt` for `target`:
/// `.NAME.scribgen-PID-N.tmp`, with NAME shortened (from its end, never
/// splitting a character) so the whole name fits in [`NAME_MAX`] bytes
/// whenever the target's own name does. Non-UTF-8 names keep their bytes.
fn temp_name(target: &Path, attempt: u32) -> std::ffi::OsString {
    let suffix = format!(".scribgen-{}-{attempt}.tmp", std::process::id());
    let name = target
        .file_name()
        .unwrap_or_else(|| std::ffi::OsStr::new("output"));
    let room = NAME_MAX - 1 - suffix.len();
    #[cfg(unix)]
    {
        use std::os::unix::ffi::{OsStrExt, OsStringExt};
        let bytes = name.as_bytes();
        let mut cut = bytes.len().min(room);
        // Back off to a UTF-8 boundary when the name is UTF-8.
        if std::str::from_utf8(bytes).is_ok() {
            while std::str::from_utf8(&bytes[..cut]).is_err() {
                cut -= 1;
            }
        }
        let mut v = b".".to_vec();
        v.extend_from_slice(&bytes[..cut]);
        v.extend_from_slice(suffix.as_bytes());
        std::ffi::OsString::from_vec(v)
    }
    #[cfg(not(unix))]
    {
        let lossy = name.to_string_lossy();
        let mut cut = lossy.len().min(room);
        while !lossy.is_char_boundary(cut) {
            cut -= 1;
        }
        let mut out = std::ffi::OsString::from(".");
        out.push(&lossy[..cut]);
        out.push(&suffix);
        out
    }
}

/// A new hidden temporary file beside `target` in `dir` ([`temp_name`]),
/// registered for [`remove_temporaries`] in the same step as it is made
/// (under the list's lock), so an interrupt finds every file there is.
fn tempfile_in(dir: &Path, target: &Path) -> Result<TempFile, Error> {
    let mut in_flight = IN_FLIGHT.lock().unwrap_or_else(|e| e.into_inner());
    for attempt in 0..100u32 {
        let path = dir.join(temp_name(target, attempt));
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
        {
            Ok(file) => {
                in_flight.push(path.clone());
                return Ok(TempFile { file, path });
            }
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

#[cfg(test)]
mod tests {
    use super::*;

    fn registered(path: &Path) -> bool {
        IN_FLIGHT
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .iter()
            .any(|p| p == path)
    }

    #[test]
    fn a_temporary_file_is_registered_as_it_is_made_and_forgotten_when_gone() {
        // Issue 29.9: the files check_writable makes were never
        // registered, and write_set registered its own only after making
        // them, so an interrupt in between left them behind. tempfile_in
        // registers each under the lock it makes it in.
        let dir = std::env::temp_dir().join(format!("scribgen-register-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("out.svg");
        let temp = tempfile_in(&dir, &target).unwrap();
        assert!(registered(&temp.path), "not registered when made");
        drop(temp.file);
        std::fs::remove_file(&temp.path).unwrap();
        untrack(&temp.path);
        assert!(!registered(&temp.path));
        check_writable(&target).unwrap();
        assert!(
            !IN_FLIGHT
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .iter()
                .any(|p| p.starts_with(&dir)),
            "check_writable's probe is forgotten once removed"
        );
        assert!(
            std::fs::read_dir(&dir).unwrap().next().is_none(),
            "a file left"
        );
        std::fs::remove_dir(&dir).unwrap();
    }

    #[test]
    fn temporary_names_fit_whenever_the_target_name_fits() {
        for len in [5, 200, 233, 234, 240, 254, 255] {
            let name = "n".repeat(len - 4) + ".svg";
            let temp = temp_name(Path::new(&name), 99);
            assert!(temp.len() <= NAME_MAX, "{len}: {}", temp.len());
            assert!(temp.to_string_lossy().starts_with(".n"));
        }
        // A multi-byte name is never cut inside a character.
        let name = "é".repeat(127) + ".s";
        let temp = temp_name(Path::new(&name), 0);
        assert!(temp.len() <= NAME_MAX);
        assert!(temp.to_str().is_some());
    }

    #[test]
    fn a_set_with_an_unwritable_member_changes_no_file() {
        let dir = std::env::temp_dir().join(format!("scribgen-set-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let a = dir.join("a.svg");
        std::fs::write(&a, "old").unwrap();
        let missing = dir.join("no-such-folder").join("b.png");
        let err = write_set(&[(a.as_path(), b"new"), (missing.as_path(), b"new")]).unwrap_err();
        assert_eq!(err.kind, crate::ErrorKind::Runtime);
        assert_eq!(std::fs::read(&a).unwrap(), b"old");
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "only the old file: {names:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
