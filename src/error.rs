//! Errors a user can cause: every one names the file, the field or line, and what was expected.
//!
//! Numerical failures (a degenerate hull, a finger that touches nothing) are not errors: they are
//! ordinary results that carry a reason. The CLI prints an [`Error`] on stderr and exits with
//! status 2.

use std::path::{Path, PathBuf};

/// A user-facing error.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{path}: {action}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What was being done ("cannot read", "cannot write").
        action: &'static str,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A file is not valid TOML / JSON / mesh syntax (the message carries the line).
    #[error("{path}: {message}")]
    Syntax {
        /// The file.
        path: PathBuf,
        /// The parser's message, with line and column where the parser gives them.
        message: String,
    },
    /// A field has a value that is not allowed.
    #[error("{path}: field `{field}`: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The field, as a dotted path (`chains[1].joints[0].min`).
        field: String,
        /// What was wrong and what was expected.
        message: String,
    },
    /// A request that is wrong in itself, not tied to one file (a bad command-line combination).
    #[error("{0}")]
    Usage(String),
}

impl Error {
    /// An I/O error while reading `path`.
    pub fn read(path: &Path, source: std::io::Error) -> Self {
        Error::Io { path: path.to_path_buf(), action: "cannot read", source }
    }

    /// An I/O error while writing `path`.
    pub fn write(path: &Path, source: std::io::Error) -> Self {
        Error::Io { path: path.to_path_buf(), action: "cannot write", source }
    }

    /// A syntax error in `path`.
    pub fn syntax(path: &Path, message: impl Into<String>) -> Self {
        Error::Syntax { path: path.to_path_buf(), message: message.into() }
    }

    /// An invalid value of `field` in `path`.
    pub fn invalid(path: &Path, field: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Invalid { path: path.to_path_buf(), field: field.into(), message: message.into() }
    }
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, Error>;

/// Reads a whole text file, mapping the failure to [`Error::Io`].
pub fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| Error::read(path, e))
}
