//! IEEE C37.118.2-2011 synchrophasor frames: decode and encode configuration (CFG-1, CFG-2),
//! data, command and header frames, check every frame's CRC-CCITT, turn SOC/FRACSEC into
//! seconds, and split a TCP stream into frames ([`Framer`]).
//!
//! The one job of this crate is the frame format; what a client does with a stream (commands,
//! reconnecting, mapping channels) is the caller's. Every malformed input is a typed
//! [`FrameError`], never a panic. CFG-3 is refused with [`FrameError::Unsupported`].
//!
//! ```
//! use c37118::{Command, CommandFrame, Frame, parse_frame};
//! let bytes = CommandFrame::new(7734, Command::SendCfg2, 0, 0).encode()?;
//! let Frame::Command(c) = parse_frame(&bytes)? else { unreachable!() };
//! assert_eq!(c.command, Command::SendCfg2);
//! # Ok::<(), c37118::FrameError>(())
//! ```

mod config;
mod crc;
mod data;
mod error;
mod frame;
mod framer;

pub use config::{
    AnalogChannel, Config, ConfigKind, DigitalWord, Format, PhasorChannel, PhasorKind, PmuConfig,
};
pub use crc::crc_ccitt;
pub use data::{DataFrame, Phasor, PmuData, Stat};
pub use error::FrameError;
pub use frame::{
    Command, CommandFrame, Frame, FrameType, HeaderFrame, MIN_FRAME_LEN, PREFIX_LEN, Prefix,
    RawData, SYNC_BYTE, check_frame, parse_frame,
};
pub use framer::{Framed, Framer};
