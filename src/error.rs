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

    /// This error, for a file named by `field` of `path`: a file that cannot be read becomes an
    /// error of that field, so the message also says which file refers to it. Errors inside the
    /// referenced file already name it and its field or line, and stay as they are.
    pub fn referred_from(self, path: &Path, field: impl Into<String>) -> Self {
        match self {
            Error::Io { .. } => Error::invalid(path, field, self.to_string()),
            other => other,
        }
    }
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, Error>;

/// Reads a whole text file, mapping the failure to [`Error::Io`].
pub fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| Error::read(path, e))
}

/// `x` as an error message shows it: plainly for everyday magnitudes, in exponent form for huge
/// or tiny ones (1e300 would otherwise print 301 digits).
pub fn shown(x: f64) -> String {
    if x == 0.0 || (1e-4..1e6).contains(&x.abs()) || !x.is_finite() {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}
