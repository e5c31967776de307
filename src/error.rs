//! One error type for the library and the binary: a message meant for the
//! user (naming the problem and the fix), what kind of failure it is (so a
//! library caller can tell them apart and the binary picks its exit code),
//! and the underlying I/O error where there is one.

use std::path::PathBuf;
use std::sync::Arc;

/// What kind of failure an [`Error`] is.
#[non_exhaustive]
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ErrorKind {
    /// A bad flag, setting or value, from any source: exit code 2.
    Usage,
    /// A plotter profile that does not parse or check, naming where: exit
    /// code 2 (a setting the user gave).
    Profile {
        /// The profile file, or `built-in NAME.toml`.
        file: String,
        /// The 1-based line at fault, when known.
        line: Option<usize>,
        /// The key at fault (`velocity.mm_s`), when known.
        key: Option<String>,
    },
    /// A file that could not be read or written: exit code 1.
    Io {
        /// The file.
        path: PathBuf,
    },
    /// An input that is not a decodable image, or one too large: exit
    /// code 1.
    Decode,
    /// The image has no edges to draw (flat or fully transparent): exit
    /// code 1.
    NothingToDraw,
    /// Any other failure of the work: exit code 1.
    Runtime,
}

/// A failure, with a message for the user that names the problem and the
/// fix.
#[derive(Clone, Debug, thiserror::Error)]
#[error("{message}")]
pub struct Error {
    /// What kind of failure: decides the exit code.
    pub kind: ErrorKind,
    /// What went wrong and how to fix it; empty for [`Error::quiet`].
    pub message: String,
    /// The I/O error underneath, for [`ErrorKind::Io`].
    #[source]
    source: Option<Arc<std::io::Error>>,
}

/// Errors are equal when they say the same: the kind and the message (an
/// I/O error underneath has no equality of its own).
impl PartialEq for Error {
    fn eq(&self, other: &Self) -> bool {
        self.kind == other.kind && self.message == other.message
    }
}

impl Eq for Error {}

impl Error {
    fn new(kind: ErrorKind, message: impl Into<String>) -> Self {
        Self {
            kind,
            message: message.into(),
            source: None,
        }
    }

    /// A usage error: a bad flag or value (exit code 2).
    pub fn usage(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Usage, message)
    }

    /// A runtime error: the work failed (exit code 1).
    pub fn runtime(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Runtime, message)
    }

    /// `path` could not be read or written because of `source` (exit code
    /// 1); `message` says so to the user.
    pub fn io(
        message: impl Into<String>,
        path: impl Into<PathBuf>,
        source: std::io::Error,
    ) -> Self {
        Self {
            source: Some(Arc::new(source)),
            ..Self::new(ErrorKind::Io { path: path.into() }, message)
        }
    }

    /// An input that is not a decodable image (exit code 1).
    pub fn decode(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Decode, message)
    }

    /// A malformed plotter profile (exit code 2).
    pub fn profile(
        message: impl Into<String>,
        file: impl Into<String>,
        line: Option<usize>,
        key: Option<String>,
    ) -> Self {
        let file = file.into();
        Self::new(ErrorKind::Profile { file, line, key }, message)
    }

    /// An image with nothing to draw (exit code 1).
    pub fn nothing_to_draw(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::NothingToDraw, message)
    }

    /// A failure with nothing to say: standard output's reader went away
    /// (a broken pipe), so the binary exits 1 without a message, as common
    /// tools do.
    pub fn quiet() -> Self {
        Self::runtime(String::new())
    }

    /// Whether this is a usage error (a setting the user gave, a profile
    /// included) rather than a failure of the work.
    pub fn is_usage(&self) -> bool {
        matches!(self.kind, ErrorKind::Usage | ErrorKind::Profile { .. })
    }

    /// The process exit code for this error: 2 for usage, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        if self.is_usage() { 2 } else { 1 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_decide_the_exit_code_and_io_keeps_its_source() {
        assert_eq!(Error::usage("u").exit_code(), 2);
        assert_eq!(Error::profile("p", "x.toml", Some(3), None).exit_code(), 2);
        assert_eq!(Error::decode("d").exit_code(), 1);
        assert_eq!(Error::nothing_to_draw("n").exit_code(), 1);
        let io = Error::io(
            "cannot read 'x'",
            "x",
            std::io::Error::from(std::io::ErrorKind::NotFound),
        );
        assert_eq!(io.exit_code(), 1);
        assert_eq!(io.kind, ErrorKind::Io { path: "x".into() });
        let source = std::error::Error::source(&io).expect("the I/O error underneath");
        assert!(source.to_string().contains("not found"), "{source}");
        assert_eq!(io.to_string(), "cannot read 'x'");
    }
}
