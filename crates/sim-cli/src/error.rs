//! The one error type of the host library. Every variant carries its context: the file,
//! the key path inside it, and the reason. The binary maps variants to exit codes in one
//! place ([`Error::exit_code`]).
use std::path::{Path, PathBuf};

/// Result with the library's error.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong in the host library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A configuration file is malformed or holds a value out of range.
    #[error("{}: {key}: {reason}", file.display())]
    Config {
        /// The file.
        file: PathBuf,
        /// Dotted key path inside the file (empty when the file as a whole is at fault).
        key: String,
        /// What is wrong.
        reason: String,
    },
    /// A data file (reference trajectory, table) could not be parsed.
    #[error("{}:{line}: {reason}", file.display())]
    Data {
        /// The file.
        file: PathBuf,
        /// 1-based line number (0 when not known).
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// A run could not be completed (divergence, integrator failure).
    #[error("{0}")]
    Run(String),
    /// An MCAP run log could not be written, or a file is not an MCAP log.
    #[error("{}: MCAP log: {reason}", path.display())]
    Log {
        /// The log file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

impl Error {
    /// A configuration error.
    pub fn config(file: &Path, key: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Config {
            file: file.to_path_buf(),
            key: key.into(),
            reason: reason.into(),
        }
    }

    /// An I/O error on `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    /// An MCAP log error on `path`.
    pub fn log(path: &Path, reason: impl Into<String>) -> Self {
        Self::Log {
            path: path.to_path_buf(),
            reason: reason.into(),
        }
    }

    /// The process exit code for this error: 2 for bad input, 1 for everything else.
    pub fn exit_code(&self) -> i32 {
        match self {
            Self::Config { .. } | Self::Data { .. } => 2,
            Self::Io { .. } | Self::Run(_) | Self::Log { .. } => 1,
        }
    }
}
