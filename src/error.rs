//! One error type for the library and the binary: a message meant for the
//! user (naming the problem and the fix) and whether it was a usage error.

use std::fmt;

/// Whether the user asked for something invalid or the work failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorKind {
    /// A bad flag or value: exit code 2.
    Usage,
    /// Unreadable input, failed write and the like: exit code 1.
    Runtime,
}

/// A failure, with a message for the user that names the problem and the
/// fix.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Error {
    /// Usage or runtime: decides the exit code.
    pub kind: ErrorKind,
    /// What went wrong and how to fix it; empty for [`Error::quiet`].
    pub message: String,
}

impl Error {
    /// A usage error: a bad flag or value (exit code 2).
    pub fn usage(message: impl Into<String>) -> Self {
        Self {
            kind: ErrorKind::Usage,
            message: message.into(),
        }
    }

    /// A runtime error: unreadable input, failed write and the like (exit
    /// code 1).
    pub fn runtime(message: impl Into<String>) -> Self {
        Self {
            kind: ErrorKind::Runtime,
            message: message.into(),
        }
    }

    /// A failure with nothing to say: standard output's reader went away
    /// (a broken pipe), so the binary exits 1 without a message, as common
    /// tools do.
    pub fn quiet() -> Self {
        Self::runtime(String::new())
    }

    /// The process exit code for this error.
    pub fn exit_code(&self) -> i32 {
        match self.kind {
            ErrorKind::Usage => 2,
            ErrorKind::Runtime => 1,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Error {}
