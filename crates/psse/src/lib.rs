//! PSS/E files read into typed records, and their import into a rotorest case.
//!
//! [`raw::parse`] reads a power-flow RAW file (versions 32, 33, 34), [`dyr::parse`] a dynamic
//! data DYR file; every error names the file, the line and the field or element. [`import`]
//! turns the two into the text of a case file (`docs/case-format.md`), every value commented
//! with where it came from and every value PSS/E lacks marked `DEFAULT:` with its reason,
//! validated by `cases::Case::parse` before it is returned.
//!
//! ```
//! let raw = psse::raw::parse("0, 100.0, 33, 0, 0, 50.0 / case\nT1\nT2\nQ\n", "tiny.raw")?;
//! assert_eq!((raw.version, raw.f_hz), (33, 50.0));
//! # Ok::<(), psse::PsseError>(())
//! ```

pub mod dyr;
mod error;
pub mod import;
pub mod raw;
mod record;

pub use error::PsseError;
