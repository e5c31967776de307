//! Limits on what scribgen reads, so that no input can make it take
//! unbounded memory or time: every file is read with a size limit suited to
//! its kind, refused with a message that names the limit.

use crate::Error;
use std::io::Read;
use std::path::Path;

/// An image read from standard input (files are streamed to the decoder,
/// which has its own limits).
#[cfg(feature = "cli")]
pub const MAX_STDIN_BYTES: u64 = 256 << 20;
/// A `--config` preset.
pub const MAX_CONFIG_BYTES: u64 = 1 << 20;
/// A plotter profile.
pub const MAX_PROFILE_BYTES: u64 = 1 << 20;
/// An SVG or HP-GL file given to `eval` (scribgen's largest drawings are
/// about 2 MB).
#[cfg(feature = "cli")]
pub const MAX_EVAL_BYTES: u64 = 32 << 20;
/// A batch manifest read back by `--resume`.
pub const MAX_MANIFEST_BYTES: u64 = 256 << 20;

/// `bytes` as `12 MiB` or `512 KiB`.
pub fn human(bytes: u64) -> String {
    if bytes >= 1 << 20 {
        format!("{} MiB", bytes >> 20)
    } else {
        format!("{} KiB", bytes >> 10)
    }
}

/// Untrusted `text` (a value read from a file) as an error message may
/// quote it: on one line, control characters made spaces, and at most 80
/// characters.
#[cfg(feature = "cli")]
pub fn quoted(text: &str) -> String {
    const MOST: usize = 80;
    let mut shown: String = text
        .chars()
        .take(MOST)
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect();
    if text.chars().nth(MOST).is_some() {
        shown.push('…');
    }
    shown
}

/// Reads at most `limit` bytes from `reader`; more is an error naming
/// `what` and the limit.
pub fn read_limited(reader: impl Read, limit: u64, what: &str) -> Result<Vec<u8>, Error> {
    let mut bytes = Vec::new();
    reader
        .take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::runtime(format!("cannot read {what}: {e}")))?;
    if bytes.len() as u64 > limit {
        return Err(too_large(what, limit));
    }
    Ok(bytes)
}

fn too_large(what: &str, limit: u64) -> Error {
    Error::runtime(format!(
        "{what} is larger than the {} scribgen reads for it: is it the right file?",
        human(limit)
    ))
}

/// Reads the file at `path` (`what` names it in messages, e.g. "--config
/// 'p.toml'"), refusing folders and anything over `limit` bytes before
/// reading it all (a symlink to /dev/zero stops at the limit).
pub fn read_file(path: &Path, limit: u64, what: &str) -> Result<Vec<u8>, Error> {
    if path.is_dir() {
        return Err(Error::runtime(format!(
            "cannot read {what}: it is a folder, not a file"
        )));
    }
    let file = std::fs::File::open(path)
        .map_err(|e| Error::io(format!("cannot read {what}: {e}"), path, e))?;
    if let Ok(meta) = file.metadata()
        && meta.is_file()
        && meta.len() > limit
    {
        return Err(too_large(what, limit));
    }
    read_limited(file, limit, what)
}

/// [`read_file`] as UTF-8 text.
pub fn read_text(path: &Path, limit: u64, what: &str) -> Result<String, Error> {
    String::from_utf8(read_file(path, limit, what)?)
        .map_err(|_| Error::runtime(format!("cannot read {what}: it is not UTF-8 text")))
}

thread_local! {
    /// How deep this thread is in [`no_panic`] calls.
    static GUARDED: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// Runs `f`, a call into a third-party decoder or renderer with untrusted
/// input, turning a panic inside it into a runtime error saying `message`.
/// The panic's own report is kept off stderr, so the user sees one line.
pub(crate) fn no_panic<T>(message: &str, f: impl FnOnce() -> Result<T, Error>) -> Result<T, Error> {
    static HOOK: std::sync::Once = std::sync::Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if GUARDED.with(|g| g.get()) == 0 {
                previous(info);
            }
        }));
    });
    GUARDED.with(|g| g.set(g.get() + 1));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    GUARDED.with(|g| g.set(g.get() - 1));
    result.unwrap_or_else(|_| Err(Error::runtime(message)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_in_a_guarded_call_is_an_error() {
        let e = no_panic(
            "cannot decode 'x': the decoder failed",
            || -> Result<(), Error> { panic!("upstream bug") },
        )
        .unwrap_err();
        assert_eq!(e.message, "cannot decode 'x': the decoder failed");
        assert_eq!(no_panic("unused", || Ok(7)).unwrap(), 7);
    }

    #[test]
    fn an_endless_source_stops_at_the_limit() {
        let e = read_limited(std::io::repeat(0), 1000, "stdin").unwrap_err();
        assert!(e.message.contains("larger than the 0 KiB"), "{e}");
        assert_eq!(read_limited(&b"abc"[..], 3, "x").unwrap(), b"abc");
        #[cfg(unix)]
        {
            let e = read_file(Path::new("/dev/zero"), MAX_CONFIG_BYTES, "--config").unwrap_err();
            assert!(
                e.message.contains("1024 KiB") || e.message.contains("1 MiB"),
                "{e}"
            );
        }
    }
}
