//! The one error type of the crate: every message names the file and, where there is one, the
//! line and the field or element.

/// What is wrong with a PSS/E file or with its import, named so a user can fix the file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PsseError {
    /// A problem at one line of a file (a record, a field of it, or the element it defines).
    #[error("{file}:{line}: {message}")]
    At {
        /// The file name as given.
        file: String,
        /// 1-based line of the record (its first line for a record over several lines).
        line: usize,
        /// The problem, naming the record kind and the field or element.
        message: String,
    },
    /// A problem of a whole file (empty, truncated, unknown version).
    #[error("{file}: {message}")]
    File {
        /// The file name as given.
        file: String,
        /// The problem.
        message: String,
    },
    /// The case text the import wrote does not validate (a bug of the import or a limit of the
    /// case format); the message is the case's own error.
    #[error("the imported case does not validate: {0}")]
    Case(#[from] cases::CaseError),
}

impl PsseError {
    pub(crate) fn at(file: &str, line: usize, message: impl Into<String>) -> Self {
        Self::At {
            file: file.to_owned(),
            line,
            message: message.into(),
        }
    }
}
