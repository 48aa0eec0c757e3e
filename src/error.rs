//! The crate's error type.

use std::fmt;
use std::sync::Arc;

/// Everything that can go wrong in metapf; every variant names the field,
/// file or value at fault.
///
/// Non-exhaustive: a later version may add variants, so a `match` outside
/// this crate needs a `_` arm. [`std::error::Error::source`] gives the
/// lower-level error of a [`Error::File`] when there is one (an I/O error,
/// say, to tell a missing file by its [`std::io::ErrorKind`]).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// A configuration value is out of range or inconsistent.
    InvalidConfig {
        /// Which field (dotted path, e.g. `strategies[1].f`).
        field: String,
        /// What is wrong and what was expected.
        reason: String,
    },
    /// Input data (an observation, a control) is not usable.
    InvalidInput {
        /// What input (e.g. `observation at step 3`).
        what: String,
        /// What is wrong.
        reason: String,
    },
    /// The filter's state became unusable: particle weights that cannot be
    /// normalised (all `-inf` or NaN), or a covariance that is no longer
    /// symmetric positive definite ([`crate::slam::estimators::spd`]).
    Degenerate {
        /// At which step.
        step: usize,
        /// Details.
        reason: String,
    },
    /// A file could not be read or parsed.
    File {
        /// The path.
        path: String,
        /// Where in the file (line, variable), if known, and what was
        /// expected; includes the text of `source` when there is one.
        reason: String,
        /// The lower-level error, if any (see [`Error::file_caused`]).
        source: Option<Cause>,
    },
}

/// The lower-level error behind an [`Error::File`] (an I/O, CSV or parser
/// error), returned by [`std::error::Error::source`]. Shared, so [`Error`]
/// stays `Clone`; two are equal when their messages are.
#[derive(Clone)]
pub struct Cause(Arc<dyn std::error::Error + Send + Sync>);

impl Cause {
    /// The wrapped error.
    pub fn get(&self) -> &(dyn std::error::Error + Send + Sync + 'static) {
        &*self.0
    }
}

impl fmt::Debug for Cause {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(&self.0, f)
    }
}

impl PartialEq for Cause {
    fn eq(&self, other: &Self) -> bool {
        self.0.to_string() == other.0.to_string()
    }
}

impl Error {
    /// Shorthand for [`Error::InvalidConfig`].
    pub fn config(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::InvalidConfig {
            field: field.into(),
            reason: reason.into(),
        }
    }
    /// Shorthand for [`Error::InvalidInput`].
    pub fn input(what: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::InvalidInput {
            what: what.into(),
            reason: reason.into(),
        }
    }
    /// Shorthand for [`Error::File`] with no lower-level error.
    pub fn file(path: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::File {
            path: path.into(),
            reason: reason.into(),
            source: None,
        }
    }
    /// An [`Error::File`] caused by `err`: the reason is `what: err` (or
    /// `err` alone when `what` is empty) and `err` is kept as the source.
    ///
    /// ```
    /// use std::error::Error as _;
    /// let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
    /// let e = metapf::Error::file_caused("map.csv", "cannot open", io);
    /// assert_eq!(e.to_string(), "map.csv: cannot open: no such file");
    /// let kind = e.source().and_then(|s| s.downcast_ref::<std::io::Error>()).map(|io| io.kind());
    /// assert_eq!(kind, Some(std::io::ErrorKind::NotFound));
    /// ```
    pub fn file_caused(
        path: impl Into<String>,
        what: &str,
        err: impl std::error::Error + Send + Sync + 'static,
    ) -> Self {
        let reason = if what.is_empty() {
            err.to_string()
        } else {
            format!("{what}: {err}")
        };
        Error::File {
            path: path.into(),
            reason,
            source: Some(Cause(Arc::new(err))),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidConfig { field, reason } => {
                write!(f, "invalid config `{field}`: {reason}")
            }
            Error::InvalidInput { what, reason } => write!(f, "invalid input ({what}): {reason}"),
            Error::Degenerate { step, reason } => {
                write!(f, "degenerate at step {step}: {reason}")
            }
            Error::File { path, reason, .. } => write!(f, "{path}: {reason}"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::File {
                source: Some(c), ..
            } => Some(c.get()),
            _ => None,
        }
    }
}

/// `Result` with [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
