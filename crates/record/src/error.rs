//! The crate's error type.

use std::path::{Path, PathBuf};

/// Result alias for this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Errors of the record crate. Every variant that concerns a file names it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An operating-system I/O error on a named file or directory.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// An I/O error on a caller-supplied writer (no path known).
    #[error("write failed: {0}")]
    Stream(#[from] std::io::Error),
    /// The MCAP library reported an error while writing.
    #[error("{}: MCAP write failed: {source}", path.display())]
    McapWrite {
        path: PathBuf,
        #[source]
        source: ::mcap::McapError,
    },
    /// The file is not a readable MCAP file (bad magic, truncated, bad CRC, ...).
    #[error("{}: not a valid MCAP file: {reason}", path.display())]
    NotMcap { path: PathBuf, reason: String },
    /// The MCAP file has no channel with the requested topic.
    #[error("{}: no topic `{topic}` (topics in the file: {available})", path.display())]
    UnknownTopic {
        path: PathBuf,
        topic: String,
        available: String,
    },
    /// A JSON (de)serialisation failure.
    #[error("JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// A checkpoint file that is not a paradyn checkpoint, has another version, or is corrupt.
    #[error("{}: bad checkpoint: {reason}", path.display())]
    Checkpoint { path: PathBuf, reason: String },
    /// A plotting backend failure.
    #[error("{}: plot failed: {reason}", path.display())]
    Plot { path: PathBuf, reason: String },
    /// The caller passed data that cannot be written (mismatched lengths, bad names, ...).
    #[error("invalid input: {0}")]
    InvalidInput(String),
    /// The recorder was already finished; nothing more can be written.
    #[error("{}: MCAP recorder already finished", path.display())]
    Finished { path: PathBuf },
}

impl Error {
    /// True for errors caused by what the user handed in (a missing or foreign input file, an
    /// unknown topic, a bad checkpoint, invalid data), which the binary maps to exit code 2;
    /// false for failures while writing outputs.
    pub fn is_bad_input(&self) -> bool {
        match self {
            Error::NotMcap { .. }
            | Error::UnknownTopic { .. }
            | Error::Checkpoint { .. }
            | Error::InvalidInput(_) => true,
            Error::Io { source, .. } => matches!(
                source.kind(),
                std::io::ErrorKind::NotFound
                    | std::io::ErrorKind::PermissionDenied
                    | std::io::ErrorKind::AlreadyExists
                    | std::io::ErrorKind::IsADirectory
                    | std::io::ErrorKind::NotADirectory
            ),
            _ => false,
        }
    }

    /// True when the reader of a caller-supplied stream went away (`| head`): not a failure
    /// of the command.
    pub fn is_broken_pipe(&self) -> bool {
        matches!(self, Error::Stream(e) if e.kind() == std::io::ErrorKind::BrokenPipe)
    }

    /// Wraps an I/O error with the path it concerns.
    pub(crate) fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
        move |source| Error::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}
