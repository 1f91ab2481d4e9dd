//! Configuration frames CFG-1 and CFG-2 (C37.118.2-2011 §6.4, Table 8; the two share one layout):
//! what each PMU of a stream sends, in what format, under which names and units.

use crate::error::FrameError;
use crate::frame::{FrameType, Prefix, Reader, finish};

/// Which configuration frame a [`Config`] came from or will be sent as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConfigKind {
    /// What the PMU can send.
    Cfg1,
    /// What the data frames carry now: the one a client decodes data with.
    Cfg2,
}

/// FORMAT of one PMU (C37.118.2-2011 Table 8): bit 0 polar, bit 1 phasors as floats, bit 2
/// analogs as floats, bit 3 FREQ/DFREQ as floats; bits 15–4 unused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Format {
    /// Phasors as magnitude and angle (else real and imaginary).
    pub polar: bool,
    /// Phasors as IEEE floats (else 16-bit integers scaled by PHUNIT).
    pub phasor_float: bool,
    /// Analogs as floats (else 16-bit integers scaled by ANUNIT).
    pub analog_float: bool,
    /// FREQ and DFREQ as floats (else 16-bit integers: mHz from nominal, and Hz/s × 100).
    pub freq_float: bool,
}

impl Format {
    pub fn from_bits(bits: u16) -> Self {
        Format {
            polar: bits & 1 != 0,
            phasor_float: bits & 2 != 0,
            analog_float: bits & 4 != 0,
            freq_float: bits & 8 != 0,
        }
    }

    pub fn bits(self) -> u16 {
        u16::from(self.polar)
            | u16::from(self.phasor_float) << 1
            | u16::from(self.analog_float) << 2
            | u16::from(self.freq_float) << 3
    }
}

/// Whether a phasor is a voltage or a current (PHUNIT's first byte).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PhasorKind {
    Voltage,
    Current,
}

/// One phasor channel: its name and PHUNIT.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PhasorChannel {
    pub name: String,
    pub kind: PhasorKind,
    /// PHUNIT's 24-bit factor: an integer phasor's volts or amperes per bit, in 10⁻⁵ V or A
    /// (ignored for floats, which are in V or A).
    pub scale: u32,
}

impl PhasorChannel {
    /// Volts or amperes per bit of an integer phasor.
    pub fn units_per_bit(&self) -> f64 {
        f64::from(self.scale) * 1e-5
    }
}

/// One analog channel: its name and ANUNIT.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AnalogChannel {
    pub name: String,
    /// ANUNIT's first byte: 0 single point-on-wave, 1 RMS of analog input, 2 peak, others
    /// reserved or user-defined.
    pub kind: u8,
    /// ANUNIT's signed 24-bit factor by which an integer analog is multiplied (floats are used as
    /// sent).
    pub scale: i32,
}

/// One 16-bit digital word: a name per bit (bit 0 first) and DIGUNIT's two masks.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DigitalWord {
    pub names: Vec<String>,
    /// The inputs' normal state.
    pub normal: u16,
    /// Which inputs are valid.
    pub valid: u16,
}

/// One PMU (data source) of a configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct PmuConfig {
    pub station: String,
    pub idcode: u16,
    pub format: Format,
    pub phasors: Vec<PhasorChannel>,
    pub analogs: Vec<AnalogChannel>,
    pub digitals: Vec<DigitalWord>,
    /// FNOM: 50 or 60 Hz.
    pub nominal_hz: f64,
    /// CFGCNT: incremented by the PMU at each change of its configuration.
    pub cfg_count: u16,
}

impl PmuConfig {
    /// Bytes of this PMU's block in a data frame.
    pub fn data_len(&self) -> usize {
        let f = self.format;
        let phasor = if f.phasor_float { 8 } else { 4 };
        let freq = if f.freq_float { 4 } else { 2 };
        let analog = if f.analog_float { 4 } else { 2 };
        2 + phasor * self.phasors.len()
            + 2 * freq
            + analog * self.analogs.len()
            + 2 * self.digitals.len()
    }
}

/// A CFG-1 or CFG-2 frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    pub kind: ConfigKind,
    pub prefix: Prefix,
    /// TIME_BASE: FRACSEC counts per second (24 bits; the top byte's flags are kept apart).
    pub time_base: u32,
    /// TIME_BASE's top byte (reserved flags, zero in 2011).
    pub time_base_flags: u8,
    pub pmus: Vec<PmuConfig>,
    /// DATA_RATE: frames per second if positive, seconds per frame if negative.
    pub data_rate: i16,
}

impl Config {
    /// Seconds between data frames, from DATA_RATE; `None` for a rate of zero.
    pub fn period_s(&self) -> Option<f64> {
        match self.data_rate {
            0 => None,
            r if r > 0 => Some(1.0 / f64::from(r)),
            r => Some(-f64::from(r)),
        }
    }

    /// Bytes between FRACSEC and CHK in a data frame of this configuration.
    pub fn data_body_len(&self) -> usize {
        self.pmus.iter().map(PmuConfig::data_len).sum()
    }

    pub(crate) fn decode_body(prefix: Prefix, body: &[u8]) -> Result<Config, FrameError> {
        let kind = match prefix.frame_type {
            FrameType::Cfg1 => ConfigKind::Cfg1,
            _ => ConfigKind::Cfg2,
        };
        let frame = "configuration";
        let mut r = Reader::new(body, frame);
        let tb = r.u32()?;
        let (time_base_flags, time_base) = ((tb >> 24) as u8, tb & 0x00FF_FFFF);
        if time_base == 0 {
            return Err(FrameError::malformed(frame, "TIME_BASE is zero"));
        }
        let num_pmu = r.u16()?;
        if num_pmu == 0 {
            return Err(FrameError::malformed(frame, "NUM_PMU is zero"));
        }
        let mut pmus = Vec::new();
        for k in 0..num_pmu {
            pmus.push(decode_pmu(&mut r, k)?);
        }
        let data_rate = r.i16()?;
        if r.remaining() != 0 {
            return Err(FrameError::malformed(
                frame,
                format!(
                    "{} bytes after DATA_RATE (the PMU blocks do not fill the frame)",
                    r.remaining()
                ),
            ));
        }
        Ok(Config {
            kind,
            prefix,
            time_base,
            time_base_flags,
            pmus,
            data_rate,
        })
    }

    /// The whole frame (as CFG-1 or CFG-2 per [`kind`](Self::kind)).
    pub fn encode(&self) -> Result<Vec<u8>, FrameError> {
        let mut prefix = self.prefix;
        prefix.frame_type = match self.kind {
            ConfigKind::Cfg1 => FrameType::Cfg1,
            ConfigKind::Cfg2 => FrameType::Cfg2,
        };
        let mut b = Vec::new();
        let tb = (u32::from(self.time_base_flags) << 24) | (self.time_base & 0x00FF_FFFF);
        b.extend_from_slice(&tb.to_be_bytes());
        let n = u16::try_from(self.pmus.len()).map_err(|_| encode_err("more than 65535 PMUs"))?;
        b.extend_from_slice(&n.to_be_bytes());
        for p in &self.pmus {
            encode_pmu(&mut b, p)?;
        }
        b.extend_from_slice(&self.data_rate.to_be_bytes());
        finish(&prefix, &b)
    }
}

fn encode_err(detail: impl Into<String>) -> FrameError {
    FrameError::Encode {
        detail: detail.into(),
    }
}

fn decode_pmu(r: &mut Reader<'_>, k: u16) -> Result<PmuConfig, FrameError> {
    let station = r.name()?;
    let idcode = r.u16()?;
    let format_bits = r.u16()?;
    if format_bits & 0xFFF0 != 0 {
        return Err(FrameError::malformed(
            "configuration",
            format!("PMU {k} ('{station}'): FORMAT 0x{format_bits:04X} sets reserved bits"),
        ));
    }
    let format = Format::from_bits(format_bits);
    let (phnmr, annmr, dgnmr) = (r.u16()?, r.u16()?, r.u16()?);
    let mut names = Vec::new();
    for _ in 0..usize::from(phnmr) + usize::from(annmr) + 16 * usize::from(dgnmr) {
        names.push(r.name()?);
    }
    let mut names = names.into_iter();
    let ph_names: Vec<String> = names.by_ref().take(phnmr.into()).collect();
    let an_names: Vec<String> = names.by_ref().take(annmr.into()).collect();
    let dg_names: Vec<String> = names.collect();
    let mut phasors = Vec::new();
    for (i, name) in ph_names.into_iter().enumerate() {
        let u = r.u32()?;
        let kind = match u >> 24 {
            0 => PhasorKind::Voltage,
            1 => PhasorKind::Current,
            other => {
                return Err(FrameError::malformed(
                    "configuration",
                    format!(
                        "PMU {k} phasor {i} ('{name}'): PHUNIT type {other} is neither 0 (voltage) nor 1 (current)"
                    ),
                ));
            }
        };
        phasors.push(PhasorChannel {
            name,
            kind,
            scale: u & 0x00FF_FFFF,
        });
    }
    let mut analogs = Vec::new();
    for name in an_names {
        let u = r.u32()?;
        // Sign-extend the low 24 bits.
        let scale = ((u << 8) as i32) >> 8;
        analogs.push(AnalogChannel {
            name,
            kind: (u >> 24) as u8,
            scale,
        });
    }
    let mut digitals = Vec::new();
    for chunk in dg_names.chunks(16) {
        let (normal, valid) = (r.u16()?, r.u16()?);
        digitals.push(DigitalWord {
            names: chunk.to_vec(),
            normal,
            valid,
        });
    }
    let fnom = r.u16()?;
    let cfg_count = r.u16()?;
    Ok(PmuConfig {
        station,
        idcode,
        format,
        phasors,
        analogs,
        digitals,
        nominal_hz: if fnom & 1 != 0 { 50.0 } else { 60.0 },
        cfg_count,
    })
}

fn put_name(b: &mut Vec<u8>, name: &str) -> Result<(), FrameError> {
    if name.len() > 16 || !name.is_ascii() {
        return Err(encode_err(format!(
            "name '{name}' is not at most 16 ASCII characters"
        )));
    }
    b.extend_from_slice(name.as_bytes());
    b.resize(b.len() + 16 - name.len(), b' ');
    Ok(())
}

fn count(n: usize, what: &str) -> Result<[u8; 2], FrameError> {
    u16::try_from(n)
        .map(u16::to_be_bytes)
        .map_err(|_| encode_err(format!("more than 65535 {what}")))
}

fn encode_pmu(b: &mut Vec<u8>, p: &PmuConfig) -> Result<(), FrameError> {
    put_name(b, &p.station)?;
    b.extend_from_slice(&p.idcode.to_be_bytes());
    b.extend_from_slice(&p.format.bits().to_be_bytes());
    b.extend_from_slice(&count(p.phasors.len(), "phasors")?);
    b.extend_from_slice(&count(p.analogs.len(), "analogs")?);
    b.extend_from_slice(&count(p.digitals.len(), "digital words")?);
    for c in &p.phasors {
        put_name(b, &c.name)?;
    }
    for c in &p.analogs {
        put_name(b, &c.name)?;
    }
    for w in &p.digitals {
        if w.names.len() != 16 {
            return Err(encode_err("a digital word needs 16 names"));
        }
        for n in &w.names {
            put_name(b, n)?;
        }
    }
    for c in &p.phasors {
        if c.scale > 0x00FF_FFFF {
            return Err(encode_err(format!(
                "PHUNIT of '{}' exceeds 24 bits",
                c.name
            )));
        }
        let kind = match c.kind {
            PhasorKind::Voltage => 0u32,
            PhasorKind::Current => 1,
        };
        b.extend_from_slice(&((kind << 24) | c.scale).to_be_bytes());
    }
    for c in &p.analogs {
        if !(-(1 << 23)..(1 << 23)).contains(&c.scale) {
            return Err(encode_err(format!(
                "ANUNIT of '{}' exceeds 24 bits",
                c.name
            )));
        }
        let u = (u32::from(c.kind) << 24) | (c.scale as u32 & 0x00FF_FFFF);
        b.extend_from_slice(&u.to_be_bytes());
    }
    for w in &p.digitals {
        b.extend_from_slice(&w.normal.to_be_bytes());
        b.extend_from_slice(&w.valid.to_be_bytes());
    }
    let fnom: u16 = if p.nominal_hz == 50.0 { 1 } else { 0 };
    b.extend_from_slice(&fnom.to_be_bytes());
    b.extend_from_slice(&p.cfg_count.to_be_bytes());
    Ok(())
}
