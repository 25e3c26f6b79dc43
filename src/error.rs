//! Error type shared by every stage.
//!
//! Every failure a user can cause (bad file, invalid solid, infeasible option) is a
//! [`Error`] value with a message that names the file and, where it applies, the line or
//! element at fault. Library code never panics on user data; the CLI prints the error and
//! exits with a non-zero status.

use std::path::{Path, PathBuf};

/// Result alias used throughout the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong, with enough context to fix the input.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The operating system refused a read or write.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A file could not be parsed. `location` is e.g. "line 17" or "byte 1024" or "element 3".
    #[error("{path}: {location}: {message}")]
    Parse {
        path: PathBuf,
        location: String,
        message: String,
    },
    /// The file extension (or content) does not name a format stardec reads or writes.
    #[error("{path}: unsupported format: {message}")]
    Format { path: PathBuf, message: String },
    /// The data parsed but is not a valid solid (open, non-manifold, self-intersecting, ...).
    #[error("{context}invalid {what}: {message}")]
    Invalid {
        /// "path: " or empty.
        context: String,
        /// "surface" or "tet mesh" or similar.
        what: String,
        message: String,
    },
    /// A stage could not produce its result (solver failure, tetrahedralization failure, ...).
    #[error("{stage}: {message}")]
    Stage { stage: String, message: String },
    /// An option or argument is out of range.
    #[error("invalid option: {0}")]
    Option(String),
}

impl Error {
    /// I/O error on `path`.
    pub fn io(path: impl AsRef<Path>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.as_ref().to_path_buf(),
            source,
        }
    }

    /// Parse error at `location` (e.g. `"line 12"`) of `path`.
    pub fn parse(
        path: impl AsRef<Path>,
        location: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Error::Parse {
            path: path.as_ref().to_path_buf(),
            location: location.into(),
            message: message.into(),
        }
    }

    /// Invalid surface/tet mesh (no file context yet; see [`Error::with_path`]).
    pub fn invalid(what: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Invalid {
            context: String::new(),
            what: what.into(),
            message: message.into(),
        }
    }

    /// Failure inside a pipeline stage.
    pub fn stage(stage: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Stage {
            stage: stage.into(),
            message: message.into(),
        }
    }

    /// Attach a file name to an [`Error::Invalid`] that lacks one.
    pub fn with_path(self, path: impl AsRef<Path>) -> Self {
        match self {
            Error::Invalid {
                context,
                what,
                message,
            } if context.is_empty() => Error::Invalid {
                context: format!("{}: ", path.as_ref().display()),
                what,
                message,
            },
            other => other,
        }
    }
}
