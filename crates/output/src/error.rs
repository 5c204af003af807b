//! The error type of every fallible function of this crate.

use std::io;
use std::path::PathBuf;

/// An error writing or reading an output file. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// An I/O operation on a file failed.
    #[error("cannot {action} {}: {source}", path.display())]
    Io {
        /// What was being done, as a verb phrase: "create", "write", "rename into place", ….
        action: &'static str,
        /// The file the operation was about (for temporary files: the target file).
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: io::Error,
    },
    /// The MCAP library failed to write or read a file.
    #[error("MCAP error in {}: {source}", path.display())]
    Mcap {
        /// The MCAP file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: ::mcap::McapError,
    },
    /// A message could not be encoded or decoded as JSON.
    #[error("JSON error in {}: {source}", path.display())]
    Json {
        /// The file being written or read.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: serde_json::Error,
    },
    /// A value cannot be represented in the output (a NaN, or a non-finite number where the
    /// format needs a finite one).
    #[error("{}: {what} is {value}, which cannot be written", path.display())]
    InvalidValue {
        /// The file being written.
        path: PathBuf,
        /// Which value, e.g. "margin of grid point 12".
        what: String,
        /// The offending value.
        value: f64,
    },
    /// The file's content is not what a reader expected, or a request does not fit the
    /// file (e.g. a free-form JSON message on one of the scene topics).
    #[error("{}: {reason}", path.display())]
    Format {
        /// The file being read.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

impl OutputError {
    /// The file the error is about.
    pub fn path(&self) -> &std::path::Path {
        match self {
            OutputError::Io { path, .. }
            | OutputError::Mcap { path, .. }
            | OutputError::Json { path, .. }
            | OutputError::InvalidValue { path, .. }
            | OutputError::Format { path, .. } => path,
        }
    }

    pub(crate) fn io(action: &'static str, path: impl Into<PathBuf>, source: io::Error) -> Self {
        OutputError::Io {
            action,
            path: path.into(),
            source,
        }
    }
}
