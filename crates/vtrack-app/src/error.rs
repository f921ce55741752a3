//! The one error of the workflows: what went wrong, which option or field it is about (its
//! value and what is allowed), and of which kind, so that each front end reports it its own
//! way — the CLI as an exit code and a message naming `--flag`, Python as an exception
//! naming `keyword`.

use std::fmt;
use vtrack_core::config::FieldError;

/// What kind of failure, which decides the CLI's exit code and Python's exception class.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Arguments that do not fit together, a file or folder that cannot be read or written
    /// (exit code 1; Python `ValueError` / `OSError`).
    Usage,
    /// An input value, a configuration or a file's content outside what is allowed (exit 2;
    /// Python `ConfigError`).
    Invalid,
    /// A run that diverged (exit 3; Python `DivergedError`).
    Diverged,
    /// Stopped by a signal before the results were complete (exit 130; Python
    /// `KeyboardInterrupt`).
    Interrupted,
}

impl Kind {
    /// The CLI's exit code.
    pub fn exit_code(self) -> u8 {
        match self {
            Kind::Usage => 1,
            Kind::Invalid => 2,
            Kind::Diverged => 3,
            Kind::Interrupted => 130,
        }
    }
}

/// An option outside its range: its name (snake_case, as Python spells it; the CLI shows
/// `--name-with-dashes`), the value given and what is allowed, with the unit.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BadOption {
    pub name: String,
    pub value: String,
    pub allowed: String,
    /// The CLI writes `--name value` (as typed) instead of `--name = value`.
    pub as_typed: bool,
}

/// How a front end spells an option's name in a message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Spelling {
    /// `--radius-m`
    Flag,
    /// `radius_m`
    Keyword,
}

impl Spelling {
    /// The option `name` (snake_case) as this front end writes it.
    pub fn name(self, name: &str) -> String {
        match self {
            Spelling::Flag => format!("--{}", name.replace('_', "-")),
            Spelling::Keyword => name.to_string(),
        }
    }
}

/// A value as an error shows it: numbers as the configuration's messages write them
/// (`1e-308`, not three hundred zeros).
pub struct Shown(pub String);

impl From<f64> for Shown {
    fn from(v: f64) -> Self {
        Shown(vtrack_core::config::fields::fmt_num(v))
    }
}

impl From<usize> for Shown {
    fn from(v: usize) -> Self {
        Shown(v.to_string())
    }
}

impl From<&str> for Shown {
    fn from(v: &str) -> Self {
        Shown(v.to_string())
    }
}

impl From<String> for Shown {
    fn from(v: String) -> Self {
        Shown(v)
    }
}

/// A workflow's failure.
#[derive(Clone, Debug)]
pub struct Error {
    pub kind: Kind,
    /// The option at fault, when one is.
    pub option: Option<Box<BadOption>>,
    /// Why (with an option: what follows its range; without: the whole message).
    pub reason: String,
    /// The fields of an invalid configuration, each with its path, value, range and unit.
    pub fields: Vec<FieldError>,
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    fn new(kind: Kind, reason: impl Into<String>) -> Self {
        Error {
            kind,
            option: None,
            reason: reason.into(),
            fields: Vec::new(),
        }
    }

    /// Arguments that do not fit, or a file that cannot be read or written.
    pub fn usage(reason: impl Into<String>) -> Self {
        Self::new(Kind::Usage, reason)
    }

    /// Input that is not allowed (a value, a file's content).
    pub fn invalid(reason: impl Into<String>) -> Self {
        Self::new(Kind::Invalid, reason)
    }

    /// Stopped by a signal; nothing (or only what is said) was written.
    pub fn interrupted(reason: impl Into<String>) -> Self {
        Self::new(Kind::Interrupted, reason)
    }

    /// The option `name` (snake_case) = `value` outside `allowed` (range and unit).
    pub fn option(name: &str, value: impl Into<Shown>, allowed: impl Into<String>) -> Self {
        Error {
            kind: Kind::Invalid,
            option: Some(Box::new(BadOption {
                name: name.to_string(),
                value: value.into().0,
                allowed: allowed.into(),
                as_typed: false,
            })),
            reason: String::new(),
            fields: Vec::new(),
        }
    }

    /// The same option error, shown by the CLI as typed (`--jobs 0`).
    pub fn as_typed(mut self) -> Self {
        if let Some(o) = &mut self.option {
            o.as_typed = true;
        }
        self
    }

    /// The same error with `reason` after the option's range.
    pub fn because(mut self, reason: impl Into<String>) -> Self {
        self.reason = reason.into();
        self
    }

    /// The same error of another kind.
    pub fn with_kind(mut self, kind: Kind) -> Self {
        self.kind = kind;
        self
    }

    /// A file that cannot be read.
    pub fn read(path: &std::path::Path, e: impl fmt::Display) -> Self {
        Self::usage(format!("cannot read {}: {e}", path.display()))
    }

    /// A folder that cannot be made.
    pub fn create(path: &std::path::Path, e: impl fmt::Display) -> Self {
        Self::usage(format!("cannot create {}: {e}", path.display()))
    }

    /// The message with option names spelled as the front end writes them.
    pub fn message(&self, spelling: Spelling) -> String {
        match &self.option {
            None => self.reason.clone(),
            Some(o) => {
                let sep = if o.as_typed && spelling == Spelling::Flag {
                    " "
                } else {
                    " = "
                };
                let mut m = format!(
                    "{}{sep}{}: allowed {}",
                    spelling.name(&o.name),
                    o.value,
                    o.allowed
                );
                if !self.reason.is_empty() {
                    m.push_str(" (");
                    m.push_str(&self.reason);
                    m.push(')');
                }
                m
            }
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message(Spelling::Flag))
    }
}

impl std::error::Error for Error {}

impl From<vtrack_io::Error> for Error {
    fn from(e: vtrack_io::Error) -> Self {
        let kind = if e.is_invalid_input() {
            Kind::Invalid
        } else {
            Kind::Usage
        };
        let fields = match &e {
            vtrack_io::Error::Config(c) => c.0.clone(),
            _ => Vec::new(),
        };
        Error {
            kind,
            option: None,
            reason: e.to_string(),
            fields,
        }
    }
}

impl From<vtrack_core::ConfigError> for Error {
    fn from(e: vtrack_core::ConfigError) -> Self {
        Error {
            kind: Kind::Invalid,
            option: None,
            reason: e.to_string(),
            fields: e.0,
        }
    }
}

impl From<vtrack_core::RunError> for Error {
    fn from(e: vtrack_core::RunError) -> Self {
        let kind = match e {
            vtrack_core::RunError::Build(_) => Kind::Invalid,
            _ => Kind::Diverged,
        };
        Self::new(kind, e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_option_is_named_as_each_front_end_spells_it() {
        let e = Error::option("radius_m", 0.1, "0.2–1.0 m");
        assert_eq!(e.to_string(), "--radius-m = 0.1: allowed 0.2–1.0 m");
        assert_eq!(
            e.message(Spelling::Keyword),
            "radius_m = 0.1: allowed 0.2–1.0 m"
        );
        assert_eq!(e.kind.exit_code(), 2);
        let e = e.because("the wheel radius");
        assert!(e.to_string().ends_with("(the wheel radius)"));
    }
}
