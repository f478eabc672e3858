//! The error of bad user input, and how a message shows a number.

use std::fmt;

/// A user input that is out of range, with the value and what is allowed.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError(pub String);

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

/// A number as a message shows it: as written when short, else in exponent form (an input of
/// 1e300 is not printed with 300 digits).
pub fn show(v: f64) -> String {
    let plain = v.to_string();
    if plain.len() <= 12 {
        plain
    } else {
        format!("{v:e}")
    }
}

/// Why a command failed; it owns the command's exit code.
#[derive(Debug)]
pub enum Error {
    /// Bad input, refused before anything was written (exit code 2).
    Input(InputError),
    /// A file could not be read or written (exit code 1).
    Io {
        /// The file or directory.
        path: std::path::PathBuf,
        /// What the system said.
        error: std::io::Error,
    },
    /// A packing failed: it did not converge, or a step was refused (exit code 1).
    Run(String),
    /// Stopped by SIGINT or SIGTERM after writing its checkpoint (exit code 130).
    Interrupted(String),
}

impl Error {
    /// The exit code of a command that failed this way.
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Input(_) => 2,
            Error::Io { .. } | Error::Run(_) => 1,
            Error::Interrupted(_) => 130,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Input(e) => e.fmt(f),
            Error::Io { path, error } => write!(f, "{}: {error}", path.display()),
            Error::Run(e) | Error::Interrupted(e) => f.write_str(e),
        }
    }
}

impl std::error::Error for Error {}

impl From<InputError> for Error {
    fn from(e: InputError) -> Self {
        Error::Input(e)
    }
}
