//! Splits a TCP byte stream into frames by FRAMESIZE: a read may hold several frames, part of
//! one, or bytes that are not a frame at all.

use crate::crc::crc_ccitt;
use crate::error::FrameError;
use crate::frame::{MIN_FRAME_LEN, SYNC_BYTE};

/// What the framer found next in the stream.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Framed {
    /// One whole frame whose CRC checks (read it with [`parse_frame`](crate::parse_frame)).
    Frame(Vec<u8>),
    /// Bytes dropped: not a frame, or a frame that failed its check (`error` says which).
    Dropped { bytes: usize, error: FrameError },
}

/// A byte buffer fed with whatever the socket gives, emptied frame by frame.
#[derive(Debug, Default, Clone)]
pub struct Framer {
    buf: Vec<u8>,
}

impl Framer {
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends the bytes of one read.
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
    }

    /// Bytes waiting for the rest of their frame.
    pub fn pending(&self) -> usize {
        self.buf.len()
    }

    /// Forgets what is buffered (a new connection).
    pub fn clear(&mut self) {
        self.buf.clear();
    }

    /// The next frame or dropped stretch, or `None` until more bytes arrive.
    ///
    /// Bytes before a SYNC byte are dropped together (one [`FrameError::BadSync`]). A FRAMESIZE
    /// below the shortest frame drops the SYNC byte alone, so the search resumes right after it.
    /// A frame whose CRC fails is dropped whole when another SYNC byte (or the end of the buffer)
    /// follows it, as after a corrupted payload; otherwise its FRAMESIZE is not trusted and only
    /// the SYNC byte goes.
    pub fn next_frame(&mut self) -> Option<Framed> {
        let first = *self.buf.first()?;
        if first != SYNC_BYTE {
            let n = self
                .buf
                .iter()
                .position(|&b| b == SYNC_BYTE)
                .unwrap_or(self.buf.len());
            self.buf.drain(..n);
            return Some(Framed::Dropped {
                bytes: n,
                error: FrameError::BadSync { found: first },
            });
        }
        let size_bytes = self.buf.get(2..4)?;
        let framesize = u16::from_be_bytes([size_bytes[0], size_bytes[1]]);
        let n = usize::from(framesize);
        if n < MIN_FRAME_LEN {
            self.buf.drain(..1);
            return Some(Framed::Dropped {
                bytes: 1,
                error: FrameError::FrameSize {
                    framesize,
                    detail: format!("below the {MIN_FRAME_LEN} bytes of prefix and CRC"),
                },
            });
        }
        let frame = self.buf.get(..n)?;
        let carried = u16::from_be_bytes([frame[n - 2], frame[n - 1]]);
        let computed = crc_ccitt(&frame[..n - 2]);
        if carried == computed {
            return Some(Framed::Frame(self.buf.drain(..n).collect()));
        }
        let next_is_frame = self.buf.get(n).is_none_or(|&b| b == SYNC_BYTE);
        let drop = if next_is_frame { n } else { 1 };
        self.buf.drain(..drop);
        Some(Framed::Dropped {
            bytes: drop,
            error: FrameError::Crc { carried, computed },
        })
    }
}
