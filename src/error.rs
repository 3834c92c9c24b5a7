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
    /// A request that cannot be carried out, not tied to one file or flag (a friction pair the
    /// hands and the object need but no table has, a standard output that cannot be written).
    #[error("{0}")]
    Usage(String),
    /// A command-line flag's value that the argument parser accepted but the command cannot use
    /// (`--step 0`): printed, as the parser's own errors are, with the usage line and a pointer
    /// to `--help`.
    #[error("{0}")]
    Flag(String),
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

    /// This error, of a field inside the member `member` of its file (`contact_set` of `eval
    /// --json` output): its field becomes `member.field`.
    pub fn within(self, member: &str) -> Self {
        match self {
            Error::Invalid { path, field, message } => {
                let field = if field == "(top level)" {
                    member.to_string()
                } else {
                    format!("{member}.{field}")
                };
                Error::Invalid { path, field, message }
            }
            e => e,
        }
    }

    /// This error, for a file named by `field` of `path`: it becomes an error of that field, so
    /// the message also says which file refers to the one at fault ("grasp.toml: field `hand`:
    /// hands/x.toml: field `chains[0].name`: …"), which matters when the wrong file was named.
    pub fn referred_from(self, path: &Path, field: impl Into<String>) -> Self {
        Error::invalid(path, field, self.to_string())
    }
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, Error>;

/// Reads a whole UTF-8 text file as [`lines_of`] gives it, mapping the failure to [`Error::Io`].
pub fn read_text(path: &Path) -> Result<String> {
    let text = String::from_utf8(read_bytes(path)?).map_err(|e| {
        let valid = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        let line = 1 + valid.iter().filter(|&&b| b == b'\n').count();
        let column = 1 + valid.iter().rev().take_while(|&&b| b != b'\n').count();
        let message = format!("not UTF-8 text (line {line}, byte {column} of the line)");
        Error::read(path, std::io::Error::new(std::io::ErrorKind::InvalidData, message))
    })?;
    Ok(lines_of(&text))
}

/// Text as `str::lines` should read it: without a leading byte-order mark (some Windows editors
/// write one; it is not part of the first line), and with every line end `\n`, also the lone
/// `\r` of old Mac files (which `lines` would take for one line, the whole file).
pub fn lines_of(text: &str) -> String {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    if text.contains('\r') {
        text.replace("\r\n", "\n").replace('\r', "\n")
    } else {
        text.to_string()
    }
}

/// A line of a file as a message quotes it: trimmed, control characters escaped (a quoted line
/// must not clear the terminal), and cut after [`QUOTED_CHARS`] characters.
pub fn quoted(line: &str) -> String {
    let line = line.trim();
    match line.char_indices().nth(QUOTED_CHARS) {
        Some((cut, _)) => format!("{}…", escape_control(&line[..cut])),
        None => escape_control(line),
    }
}

/// `text` with its control characters (line ends, escape sequences) escaped as `\n`,
/// `\u{1b}`: safe to print on a terminal, or in a comment line of a file.
pub fn escape_control(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// The most characters of a line that a message quotes ([`quoted`]).
pub const QUOTED_CHARS: usize = 80;

/// The largest input file read (1 GiB: a binary STL of some 21 million triangles). A larger one
/// is refused before it is read, where reading it could exhaust the memory and abort.
pub const MAX_FILE_BYTES: u64 = 1 << 30;

/// The contents of the regular file `path`. Anything else (a directory, a FIFO, a device) is an
/// error: reading a FIFO would wait for a writer forever. So is a file over [`MAX_FILE_BYTES`].
pub fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    let meta = std::fs::metadata(path).map_err(|e| Error::read(path, e))?;
    let refuse = |message: String| {
        Error::read(path, std::io::Error::new(std::io::ErrorKind::InvalidInput, message))
    };
    if !meta.is_file() {
        let kind = if meta.is_dir() { "a directory" } else { "not a regular file" };
        return Err(refuse(kind.to_string()));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(refuse(format!(
            "{} bytes; input files are read up to {MAX_FILE_BYTES} bytes (1 GiB)",
            meta.len()
        )));
    }
    std::fs::read(path).map_err(|e| Error::read(path, e))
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
