//! Errors of the sweep, each naming the file or the item involved.

use std::path::{Path, PathBuf};

use crate::grid::GridError;
use crate::record::RecordError;

/// Why a sweep, a merge or a dataset read could not go on.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The grid is unusable.
    #[error(transparent)]
    Grid(#[from] GridError),
    /// The runner rejected the grid (unknown level, place, …).
    #[error("sweep grid rejected by the simulator: {0}")]
    Runner(String),
    /// Reading or writing a file failed (full disk, unwritable path, …).
    #[error("{action} '{}': {source}", path.display())]
    Io {
        /// What was being done.
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A journal exists but resume was not asked for.
    #[error("journal '{}' exists from an interrupted sweep: resume it, or delete it to start over", path.display())]
    JournalExists {
        /// The journal.
        path: PathBuf,
    },
    /// The journal was written by a different grid or shard.
    #[error("journal '{}' belongs to a different sweep (grid or shard differs): {detail}", path.display())]
    JournalMismatch {
        /// The journal.
        path: PathBuf,
        /// What differs.
        detail: String,
    },
    /// The sweep was stopped (cancel flag); the completed scenarios are in the journal.
    #[error("sweep interrupted after {done} of {total} scenarios; completed work is kept in '{}' and a resume finishes it", journal.display())]
    Interrupted {
        /// The journal.
        journal: PathBuf,
        /// Scenarios completed.
        done: usize,
        /// Scenarios in this sweep.
        total: usize,
    },
    /// A stored scenario record is malformed, or the runner produced an unstorable one.
    #[error("{}: {source}", path.display())]
    Record {
        /// The file.
        path: PathBuf,
        /// Why.
        source: RecordError,
    },
    /// The MCAP container could not be written or read.
    #[error("MCAP file '{}': {}", path.display(), with_causes(source))]
    Mcap {
        /// The file.
        path: PathBuf,
        /// Why.
        source: mcap::McapError,
    },
    /// A file is not a rotorest dataset, or parts that do not fit together.
    #[error("'{}': {message}", path.display())]
    Dataset {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

impl SweepError {
    pub(crate) fn io(
        action: &'static str,
        path: &Path,
    ) -> impl FnOnce(std::io::Error) -> SweepError {
        let path = path.to_path_buf();
        move |source| SweepError::Io {
            action,
            path,
            source,
        }
    }

    pub(crate) fn dataset(path: &Path, message: impl Into<String>) -> SweepError {
        SweepError::Dataset {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }
}

/// `error: cause: cause…`: the mcap crate's I/O errors say only "I/O error from writing"; the
/// cause (e.g. "No space left on device") is what a user needs.
fn with_causes(error: &dyn std::error::Error) -> String {
    let mut text = error.to_string();
    let mut source = error.source();
    while let Some(cause) = source {
        let cause_text = cause.to_string();
        if !text.ends_with(&cause_text) {
            text.push_str(": ");
            text.push_str(&cause_text);
        }
        source = cause.source();
    }
    text
}
