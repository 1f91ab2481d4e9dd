//! Allocation-free MLP inference of a power plant's rotor angle δ and speed ω from PMU reports,
//! for protection software (relays, wide-area controllers).
//!
//! Loads the `rotorest-mlp` safetensors file that `rotorest.export` writes
//! (`docs/model-format.md`), checks it against layer sizes fixed at compile time, and then turns
//! each PMU report into an [`Estimate`] without allocating or panicking: the nets' inputs are
//! gathered from a ring of the last `D` reports, scaled to [−1, 1], run through dense tanh layers,
//! scaled back, and δ is recovered as atan2(sin δ, cos δ), unwrapped across reports.
//!
//! Inputs are the 30 polar quantities of a report ([`COLUMNS`]) or their rectangular parts
//! ([`RECT_COLUMNS`]: `…_re_pu` = mag·cos ang, `…_im_pu` = mag·sin ang), at any lag, mixed freely.
//! The caller always pushes the polar report; a model that reads rectangular columns has them
//! derived once per report and kept in the history beside the polar values.
//!
//! `#![no_std]`; `f32` (default) or `f64`. A C ABI is in [`capi`] (header
//! `include/rotorest_mlp.h`).
//!
//! ```
//! use mlp_infer::{Estimator, Mlp2, COLUMN_COUNT};
//!
//! // The thesis's Table 5.19/5.20 model: 60-10-10 nets for sin δ, cos δ and ω,
//! // inputs at t and t-2, so 3 reports of history.
//! type Net = Mlp2<f32, 60, 10, 10, 1>;
//! type Thesis = Estimator<f32, (Net, Net, Net), 3>;
//!
//! # let mut buf = [0u8; 1 << 15];
//! # let n = mlp_infer::testing::write_thesis_model(&mut buf).expect("buffer large enough");
//! # let bytes = &buf[..n];
//! let mut est = Thesis::from_safetensors(bytes)?; // e.g. include_bytes!("model.safetensors")
//! let report = [0.5_f32; COLUMN_COUNT]; // one PMU report, columns in COLUMNS order
//! assert_eq!(est.push(&report)?, None); // needs t-2 first
//! assert_eq!(est.push(&report)?, None);
//! let e = est.push(&report)?.expect("three reports are enough");
//! assert!(e.delta_rad.is_some() && e.omega_pu.is_some());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![no_std]
// Errors carry the names of what is wrong in fixed buffers (no heap), so `LoadError` is ~200
// bytes; it is returned only while loading, never on the per-report path.
#![allow(clippy::result_large_err)]

#[cfg(test)]
extern crate std;

pub mod capi;
mod columns;
mod error;
mod estimator;
pub mod header;
pub mod kernels;
mod load;
mod net;
mod nets;
mod real;
mod short_str;
mod simd;
#[doc(hidden)]
pub mod testing;
mod trig;

pub use columns::{
    COLUMN_COUNT, COLUMNS, MAX_LAG, OutputId, Quantity, RECT_COLUMNS, ROW_WIDTH, Report, Tap,
    parse_input, parse_output,
};
pub use error::{LoadError, PushError};
pub use estimator::{Estimate, Estimator, FORMAT_NAME, FORMAT_VERSION};
pub use net::{BoundedNet, Dense, FixedNet, Layers, Mlp1, Mlp2, Net};
pub use nets::{BoundedNets, NetSet};
pub use real::{Real, tanh_f32};
pub use short_str::{Name, ShortStr, Widths};
