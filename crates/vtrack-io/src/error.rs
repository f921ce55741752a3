//! The errors of reading and writing vtrack's files.

use std::fmt;
use std::path::PathBuf;
use vtrack_core::ConfigError;

/// What went wrong with a file or an argument.
#[derive(Debug)]
pub enum Error {
    /// Arguments that do not fit together (a file and a preset, an unknown preset).
    Usage(String),
    /// A file or folder that cannot be read.
    Read { path: PathBuf, message: String },
    /// A file or folder that cannot be written.
    Write { path: PathBuf, message: String },
    /// A configuration file that is not valid TOML: the parser's located message.
    Syntax { path: PathBuf, message: String },
    /// A CSV side file with a bad row: the file, line and column, and the field that named it.
    Csv {
        path: PathBuf,
        line: u64,
        column: Option<String>,
        field: String,
        message: String,
    },
    /// A configuration whose fields are invalid.
    Config(ConfigError),
    /// A file of a run folder that is not what vtrack writes (damaged, or another tool's).
    Format { path: PathBuf, message: String },
    /// A folder that holds no finished run (no summary.json).
    NotARun { path: PathBuf },
}

impl Error {
    /// Whether the error is in what the user asked to compute (a configuration or its side
    /// files), as opposed to the files and arguments around it.
    pub fn is_invalid_input(&self) -> bool {
        matches!(
            self,
            Error::Syntax { .. } | Error::Csv { .. } | Error::Config(_)
        )
    }

    pub(crate) fn read(path: impl Into<PathBuf>, e: impl fmt::Display) -> Error {
        Error::Read {
            path: path.into(),
            message: e.to_string(),
        }
    }

    pub(crate) fn write(path: impl Into<PathBuf>, e: impl fmt::Display) -> Error {
        Error::Write {
            path: path.into(),
            message: e.to_string(),
        }
    }

    pub(crate) fn format(path: impl Into<PathBuf>, e: impl fmt::Display) -> Error {
        Error::Format {
            path: path.into(),
            message: e.to_string(),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Usage(m) => write!(f, "{m}"),
            Error::Read { path, message } => write!(f, "cannot read {}: {message}", path.display()),
            Error::Write { path, message } => {
                write!(f, "cannot write {}: {message}", path.display())
            }
            Error::Syntax { path, message } => {
                write!(
                    f,
                    "{}: not valid TOML: {}",
                    path.display(),
                    message.trim_end()
                )
            }
            Error::Csv {
                path,
                line,
                column,
                field,
                message,
            } => {
                write!(f, "{field}: {}:{line}", path.display())?;
                if let Some(c) = column {
                    write!(f, ", column {c}")?;
                }
                write!(f, ": {message}")
            }
            Error::Config(e) => write!(f, "{e}"),
            Error::Format { path, message } => write!(f, "{}: {message}", path.display()),
            Error::NotARun { path } => write!(
                f,
                "{} is not a finished vtrack run: it has no summary.json",
                path.display()
            ),
        }
    }
}

impl std::error::Error for Error {}

impl From<ConfigError> for Error {
    fn from(e: ConfigError) -> Self {
        Error::Config(e)
    }
}
