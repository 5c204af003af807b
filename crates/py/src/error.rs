//! The one conversion point from the engine's errors to Python exceptions.
//!
//! Every fallible function of the binding returns [`Result`]; `?` turns the engine's errors
//! into an [`Error`] and pyo3 turns that into a Python exception through the single
//! `From<Error> for PyErr` below:
//!
//! | Rust                              | Python                                          |
//! |-----------------------------------|-------------------------------------------------|
//! | `ConfigError`                     | `cablespace.ConfigError` (a `ValueError`) with `.key`, `.line`, `.message`, `.origin` |
//! | bad argument (id, mode, grid, …)  | `ValueError`                                     |
//! | `FeasibilityError::InvalidProblem`, unknown algorithm, bad search options | `ValueError` |
//! | other `FeasibilityError` (solver gave no verdict) | `RuntimeError`                  |
//! | I/O                               | `OSError` (its subclass by errno)               |
//! | a Python exception (callback, Ctrl-C) | itself                                      |

use cablespace_feasibility::FeasibilityError;
use cablespace_model::ConfigError as RustConfigError;
use cablespace_search::search::SearchError;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

pyo3::create_exception!(
    cablespace,
    ConfigError,
    PyValueError,
    "A bad robot config (docs/model.md §8).\n\n\
     Attributes: ``key`` (dotted key path such as ``cables.tension_min``; empty for the \
     whole text), ``line`` (1-based line in the config text, or None), ``message`` (why the \
     value is refused), ``origin`` (file path, ``built-in NAME`` or ``--set``, or None)."
);

/// An error of the binding, converted to a Python exception in one place.
#[derive(Debug)]
pub enum Error {
    /// A config error (names the key).
    Config(RustConfigError),
    /// A bad argument.
    Value(String),
    /// A failure that is no fault of the arguments (a solver without a verdict).
    Runtime(String),
    /// Reading a file.
    Io(std::io::Error),
    /// An exception raised by Python code (a callback, a signal handler).
    Py(PyErr),
}

/// The binding's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// A `ValueError` with this message.
    pub fn value(m: impl Into<String>) -> Error {
        Error::Value(m.into())
    }
}

impl From<RustConfigError> for Error {
    fn from(e: RustConfigError) -> Self {
        Error::Config(e)
    }
}

impl From<FeasibilityError> for Error {
    fn from(e: FeasibilityError) -> Self {
        match e {
            FeasibilityError::InvalidProblem(_) | FeasibilityError::UnknownAlgorithm { .. } => {
                Error::Value(e.to_string())
            }
            other => Error::Runtime(other.to_string()),
        }
    }
}

impl From<SearchError> for Error {
    fn from(e: SearchError) -> Self {
        match e {
            SearchError::Options(m) => Error::Value(m),
            e @ SearchError::Internal(_) => Error::Runtime(e.to_string()),
            e @ SearchError::Tilt { .. } => Error::Runtime(e.to_string()),
            SearchError::Feasibility { id, source } => match Error::from(source) {
                Error::Value(m) => Error::Value(format!("arrangement {id}: {m}")),
                Error::Runtime(m) => Error::Runtime(format!("arrangement {id}: {m}")),
                other => other,
            },
        }
    }
}

impl From<std::io::Error> for Error {
    fn from(e: std::io::Error) -> Self {
        Error::Io(e)
    }
}

impl From<PyErr> for Error {
    fn from(e: PyErr) -> Self {
        Error::Py(e)
    }
}

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        match e {
            Error::Config(c) => Python::attach(|py| config_error(py, &c)),
            Error::Value(m) => PyValueError::new_err(m),
            Error::Runtime(m) => PyRuntimeError::new_err(m),
            Error::Io(io) => io.into(),
            Error::Py(p) => p,
        }
    }
}

/// A `cablespace.ConfigError` carrying the fields of `c` as attributes.
fn config_error(py: Python<'_>, c: &RustConfigError) -> PyErr {
    let err = ConfigError::new_err(c.to_string());
    let value = err.value(py);
    let set = || -> PyResult<()> {
        value.setattr("key", &c.key)?;
        value.setattr("line", c.line)?;
        value.setattr("message", &c.message)?;
        value.setattr("origin", c.origin.as_deref())?;
        Ok(())
    };
    match set() {
        Ok(()) => err,
        Err(e) => e,
    }
}
