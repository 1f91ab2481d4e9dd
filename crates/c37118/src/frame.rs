//! The parts every frame shares (SYNC, FRAMESIZE, IDCODE, SOC, FRACSEC, CHK), the command and
//! header frames, and [`parse_frame`], which checks a whole frame and reads what it can without
//! a configuration.

use crate::config::Config;
use crate::crc::crc_ccitt;
use crate::error::FrameError;

/// First byte of every frame.
pub const SYNC_BYTE: u8 = 0xAA;
/// SYNC, FRAMESIZE, IDCODE, SOC, FRACSEC: the 14 bytes before a frame's own fields.
pub const PREFIX_LEN: usize = 14;
/// The prefix and the CRC: the shortest frame (a header frame with no text).
pub const MIN_FRAME_LEN: usize = PREFIX_LEN + 2;

/// Bits 6–4 of the SYNC word's second byte (C37.118.2-2011 Table 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameType {
    Data,
    Header,
    Cfg1,
    Cfg2,
    Command,
    Cfg3,
}

impl FrameType {
    fn from_bits(bits: u8) -> Result<Self, FrameError> {
        Ok(match bits {
            0 => FrameType::Data,
            1 => FrameType::Header,
            2 => FrameType::Cfg1,
            3 => FrameType::Cfg2,
            4 => FrameType::Command,
            5 => FrameType::Cfg3,
            found => return Err(FrameError::UnknownType { found }),
        })
    }

    fn bits(self) -> u8 {
        match self {
            FrameType::Data => 0,
            FrameType::Header => 1,
            FrameType::Cfg1 => 2,
            FrameType::Cfg2 => 3,
            FrameType::Command => 4,
            FrameType::Cfg3 => 5,
        }
    }
}

/// The common fields of a frame (FRAMESIZE and CHK are checked, not kept).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Prefix {
    pub frame_type: FrameType,
    /// 1: C37.118-2005, 2: C37.118.2-2011 (both read alike here).
    pub version: u8,
    /// The stream's source (a data frame, configuration, header) or destination (a command).
    pub idcode: u16,
    /// Second of century: seconds since 1970-01-01 00:00 UTC, leap seconds excluded.
    pub soc: u32,
    /// The whole FRACSEC word: time-quality flags in the top byte, the fraction of a second in
    /// units of 1/TIME_BASE in the low 24 bits.
    pub fracsec: u32,
}

impl Prefix {
    /// A 2011 prefix with the given type, stream and time (fraction count, no quality flags).
    pub fn new(frame_type: FrameType, idcode: u16, soc: u32, fraction: u32) -> Self {
        Prefix {
            frame_type,
            version: 2,
            idcode,
            soc,
            fracsec: fraction & 0x00FF_FFFF,
        }
    }

    /// FRACSEC's fraction of a second, in 1/TIME_BASE.
    pub fn fraction(&self) -> u32 {
        self.fracsec & 0x00FF_FFFF
    }

    /// FRACSEC's time-quality byte (leap-second flags and the message time quality code).
    pub fn time_quality(&self) -> u8 {
        (self.fracsec >> 24) as u8
    }

    /// SOC + fraction / TIME_BASE, in seconds. `None` for a TIME_BASE of zero or a fraction that
    /// is not below it (a second or more: not a time stamp).
    pub fn time_s(&self, time_base: u32) -> Option<f64> {
        (time_base > 0 && self.fraction() < time_base)
            .then(|| f64::from(self.soc) + f64::from(self.fraction()) / f64::from(time_base))
    }
}

/// CMD codes of a command frame (C37.118.2-2011 Table 15).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Command {
    TurnOff,
    TurnOn,
    SendHeader,
    SendCfg1,
    SendCfg2,
    SendCfg3,
    /// Followed by the frame's extended data.
    Extended,
    /// Any other code (reserved or user-designated), kept as received.
    Other(u16),
}

impl Command {
    pub fn code(self) -> u16 {
        match self {
            Command::TurnOff => 1,
            Command::TurnOn => 2,
            Command::SendHeader => 3,
            Command::SendCfg1 => 4,
            Command::SendCfg2 => 5,
            Command::SendCfg3 => 6,
            Command::Extended => 8,
            Command::Other(c) => c,
        }
    }

    pub fn from_code(code: u16) -> Self {
        match code {
            1 => Command::TurnOff,
            2 => Command::TurnOn,
            3 => Command::SendHeader,
            4 => Command::SendCfg1,
            5 => Command::SendCfg2,
            6 => Command::SendCfg3,
            8 => Command::Extended,
            c => Command::Other(c),
        }
    }
}

/// A command frame: CMD and its extended data (usually empty).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CommandFrame {
    pub prefix: Prefix,
    pub command: Command,
    pub extended: Vec<u8>,
}

impl CommandFrame {
    /// A command to stream `idcode`, time-stamped `soc` + `fraction`.
    pub fn new(idcode: u16, command: Command, soc: u32, fraction: u32) -> Self {
        CommandFrame {
            prefix: Prefix::new(FrameType::Command, idcode, soc, fraction),
            command,
            extended: Vec::new(),
        }
    }

    pub fn encode(&self) -> Result<Vec<u8>, FrameError> {
        let mut body = self.command.code().to_be_bytes().to_vec();
        body.extend_from_slice(&self.extended);
        finish(&self.prefix, &body)
    }
}

/// A header frame: free text about the PMU (ASCII in the standard; read as UTF-8, lossily).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HeaderFrame {
    pub prefix: Prefix,
    pub text: String,
}

impl HeaderFrame {
    pub fn encode(&self) -> Result<Vec<u8>, FrameError> {
        finish(&self.prefix, self.text.as_bytes())
    }
}

/// A data frame whose fields are not read yet: that needs the stream's configuration
/// ([`Config::decode_data`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawData {
    pub prefix: Prefix,
    /// The bytes between FRACSEC and CHK.
    pub body: Vec<u8>,
}

/// One checked frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Frame {
    Data(RawData),
    Header(HeaderFrame),
    /// CFG-1 or CFG-2 ([`Config::kind`]).
    Config(Config),
    Command(CommandFrame),
}

impl Frame {
    pub fn prefix(&self) -> &Prefix {
        match self {
            Frame::Data(d) => &d.prefix,
            Frame::Header(h) => &h.prefix,
            Frame::Config(c) => &c.prefix,
            Frame::Command(c) => &c.prefix,
        }
    }
}

/// Checks one whole frame (`bytes` is exactly one frame: SYNC, FRAMESIZE equal to its length, CRC)
/// and reads it. A data frame's fields are left for [`Config::decode_data`].
pub fn parse_frame(bytes: &[u8]) -> Result<Frame, FrameError> {
    let (prefix, body) = check_frame(bytes)?;
    Ok(match prefix.frame_type {
        FrameType::Data => Frame::Data(RawData {
            prefix,
            body: body.to_vec(),
        }),
        FrameType::Header => Frame::Header(HeaderFrame {
            prefix,
            text: String::from_utf8_lossy(body).into_owned(),
        }),
        FrameType::Cfg1 | FrameType::Cfg2 => Frame::Config(Config::decode_body(prefix, body)?),
        FrameType::Cfg3 => {
            return Err(FrameError::Unsupported {
                what: "a CFG-3 configuration frame (ask for CFG-2)",
            });
        }
        FrameType::Command => {
            let mut r = Reader::new(body, "command");
            let command = Command::from_code(r.u16()?);
            CommandFrame {
                prefix,
                command,
                extended: r.rest().to_vec(),
            }
            .into()
        }
    })
}

impl From<CommandFrame> for Frame {
    fn from(c: CommandFrame) -> Self {
        Frame::Command(c)
    }
}

/// SYNC, FRAMESIZE and CRC of a whole frame; its prefix and the bytes between FRACSEC and CHK.
pub fn check_frame(bytes: &[u8]) -> Result<(Prefix, &[u8]), FrameError> {
    let first = *bytes.first().ok_or(FrameError::Short {
        have: 0,
        need: MIN_FRAME_LEN,
        what: "a frame",
    })?;
    if first != SYNC_BYTE {
        return Err(FrameError::BadSync { found: first });
    }
    if bytes.len() < 4 {
        return Err(FrameError::Short {
            have: bytes.len(),
            need: 4,
            what: "SYNC and FRAMESIZE",
        });
    }
    let framesize = u16::from_be_bytes([bytes[2], bytes[3]]);
    if usize::from(framesize) < MIN_FRAME_LEN {
        return Err(FrameError::FrameSize {
            framesize,
            detail: format!("below the {MIN_FRAME_LEN} bytes of prefix and CRC"),
        });
    }
    if bytes.len() < usize::from(framesize) {
        return Err(FrameError::Short {
            have: bytes.len(),
            need: usize::from(framesize),
            what: "the frame FRAMESIZE announces",
        });
    }
    if bytes.len() > usize::from(framesize) {
        return Err(FrameError::FrameSize {
            framesize,
            detail: format!("{} bytes given for one frame", bytes.len()),
        });
    }
    let (content, chk) = bytes.split_at(bytes.len() - 2);
    let carried = u16::from_be_bytes([chk[0], chk[1]]);
    let computed = crc_ccitt(content);
    if carried != computed {
        return Err(FrameError::Crc { carried, computed });
    }
    let frame_type = FrameType::from_bits((bytes[1] >> 4) & 0x07)?;
    let version = bytes[1] & 0x0F;
    if bytes[1] & 0x80 != 0 || !(1..=2).contains(&version) {
        return Err(FrameError::UnsupportedVersion { found: version });
    }
    let mut r = Reader::new(&content[4..], "prefix");
    let prefix = Prefix {
        frame_type,
        version,
        idcode: r.u16()?,
        soc: r.u32()?,
        fracsec: r.u32()?,
    };
    Ok((prefix, &content[PREFIX_LEN..]))
}

/// The whole frame: the prefix, `body`, and the CRC, with FRAMESIZE filled in.
pub(crate) fn finish(prefix: &Prefix, body: &[u8]) -> Result<Vec<u8>, FrameError> {
    let len = MIN_FRAME_LEN + body.len();
    let framesize = u16::try_from(len).map_err(|_| FrameError::Encode {
        detail: format!("a frame of {len} bytes exceeds FRAMESIZE's 65535"),
    })?;
    let mut out = Vec::with_capacity(len);
    out.push(SYNC_BYTE);
    out.push((prefix.frame_type.bits() << 4) | (prefix.version & 0x0F));
    out.extend_from_slice(&framesize.to_be_bytes());
    out.extend_from_slice(&prefix.idcode.to_be_bytes());
    out.extend_from_slice(&prefix.soc.to_be_bytes());
    out.extend_from_slice(&prefix.fracsec.to_be_bytes());
    out.extend_from_slice(body);
    let crc = crc_ccitt(&out);
    out.extend_from_slice(&crc.to_be_bytes());
    Ok(out)
}

/// Big-endian reads that run out with an error naming the frame, never a panic.
pub(crate) struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
    frame: &'static str,
}

impl<'a> Reader<'a> {
    pub(crate) fn new(bytes: &'a [u8], frame: &'static str) -> Self {
        Reader {
            bytes,
            at: 0,
            frame,
        }
    }

    pub(crate) fn take<const N: usize>(&mut self, what: &str) -> Result<[u8; N], FrameError> {
        let got = self
            .bytes
            .get(self.at..self.at + N)
            .and_then(|s| <[u8; N]>::try_from(s).ok())
            .ok_or_else(|| {
                FrameError::malformed(
                    self.frame,
                    format!(
                        "ends at byte {} of its body, inside {what} ({N} bytes needed)",
                        self.bytes.len()
                    ),
                )
            })?;
        self.at += N;
        Ok(got)
    }

    pub(crate) fn u16(&mut self) -> Result<u16, FrameError> {
        self.take::<2>("a 16-bit field").map(u16::from_be_bytes)
    }

    pub(crate) fn i16(&mut self) -> Result<i16, FrameError> {
        self.take::<2>("a 16-bit field").map(i16::from_be_bytes)
    }

    pub(crate) fn u32(&mut self) -> Result<u32, FrameError> {
        self.take::<4>("a 32-bit field").map(u32::from_be_bytes)
    }

    pub(crate) fn f32(&mut self) -> Result<f32, FrameError> {
        self.take::<4>("a float field").map(f32::from_be_bytes)
    }

    /// A 16-byte name, trailing spaces and NULs trimmed.
    pub(crate) fn name(&mut self) -> Result<String, FrameError> {
        let raw = self.take::<16>("a 16-character name")?;
        let text = String::from_utf8_lossy(&raw);
        Ok(text.trim_end_matches([' ', '\0']).to_string())
    }

    pub(crate) fn rest(&mut self) -> &'a [u8] {
        let r = self.bytes.get(self.at..).unwrap_or(&[]);
        self.at = self.bytes.len();
        r
    }

    pub(crate) fn remaining(&self) -> usize {
        self.bytes.len().saturating_sub(self.at)
    }
}
