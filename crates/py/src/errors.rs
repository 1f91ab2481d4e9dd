//! Rust errors as Python exceptions, with the Rust message unchanged: an I/O failure becomes the
//! matching `OSError` subclass (`FileNotFoundError` for a missing file), a file that is not a
//! usable dataset becomes `DatasetError` (a `ValueError`), everything else `ValueError`.

use std::io::ErrorKind;

use pyo3::create_exception;
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyPermissionError, PyValueError};
use pyo3::prelude::*;
use sweep::SweepError;

create_exception!(
    _rotorest,
    DatasetError,
    PyValueError,
    "A file that is not a readable rotorest dataset (corrupt MCAP, not a sweep, unknown schema \
     version, inconsistent tables); the message is the Rust reader's."
);

/// An I/O error as the `OSError` subclass Python would raise for it, keeping `message`.
pub fn os_error(kind: ErrorKind, message: String) -> PyErr {
    match kind {
        ErrorKind::NotFound => PyFileNotFoundError::new_err(message),
        ErrorKind::PermissionDenied => PyPermissionError::new_err(message),
        _ => PyOSError::new_err(message),
    }
}

/// A sweep or dataset error: I/O as `OSError`, the rest as `DatasetError` when reading a
/// dataset (`reading`) and `ValueError` otherwise.
pub fn sweep_error(err: &SweepError, reading: bool) -> PyErr {
    let message = err.to_string();
    match err {
        SweepError::Io { source, .. } => os_error(source.kind(), message),
        _ if reading => DatasetError::new_err(message),
        _ => PyValueError::new_err(message),
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("DatasetError", m.py().get_type::<DatasetError>())?;
    Ok(())
}
