//! The crate's error type: everything that can go wrong at the edges (scene files, flags,
//! output). The hot path never fails.

use std::path::PathBuf;

/// An error, displayed as the one line `main` prints.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A problem in a scene file, already located: `file:line:column: key: message`.
    #[error("{0}")]
    Scene(String),
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// An output file could not be written; nothing was left at its path.
    #[error("cannot write {path}: {msg}")]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        msg: String,
    },
    /// A bad command-line value, naming the flag.
    #[error("{0}")]
    Usage(String),
    /// The machine cannot give what the work needs (threads with the stacks a deep tree
    /// needs).
    #[error("{0}")]
    Resources(String),
}

/// Result with the crate's error.
pub type Result<T> = std::result::Result<T, Error>;
