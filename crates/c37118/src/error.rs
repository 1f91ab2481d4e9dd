//! Everything that can be wrong with a frame, as one typed error.

/// A frame that cannot be read, and why. Every malformed input ends here; nothing panics.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    #[error("bad SYNC: first byte 0x{found:02X}, expected 0xAA")]
    BadSync { found: u8 },
    #[error(
        "unknown frame type {found} in the SYNC word (0 data, 1 header, 2 CFG-1, 3 CFG-2, 4 command, 5 CFG-3)"
    )]
    UnknownType { found: u8 },
    #[error(
        "unsupported version {found} in the SYNC word (1 is C37.118-2005, 2 is C37.118.2-2011)"
    )]
    UnsupportedVersion { found: u8 },
    #[error("short frame: {have} bytes, {need} needed for {what}")]
    Short {
        have: usize,
        need: usize,
        what: &'static str,
    },
    #[error("FRAMESIZE {framesize} inconsistent: {detail}")]
    FrameSize { framesize: u16, detail: String },
    #[error("CRC mismatch: the frame carries 0x{carried:04X}, its bytes give 0x{computed:04X}")]
    Crc { carried: u16, computed: u16 },
    #[error("{what} is not supported")]
    Unsupported { what: &'static str },
    #[error("malformed {frame} frame: {detail}")]
    Malformed { frame: &'static str, detail: String },
    #[error("data frame does not match the configuration: {detail}")]
    ConfigMismatch { detail: String },
    #[error("cannot encode: {detail}")]
    Encode { detail: String },
}

impl FrameError {
    pub(crate) fn malformed(frame: &'static str, detail: impl Into<String>) -> Self {
        FrameError::Malformed {
            frame,
            detail: detail.into(),
        }
    }

    pub(crate) fn mismatch(detail: impl Into<String>) -> Self {
        FrameError::ConfigMismatch {
            detail: detail.into(),
        }
    }
}
