//! Data frames (C37.118.2-2011 §6.3, Table 5): each PMU's STAT word and measurements, read with
//! the configuration that describes them, in engineering units (V, A, rad, Hz, Hz/s).

use crate::config::{Config, PmuConfig};
use crate::error::FrameError;
use crate::frame::{FrameType, Prefix, RawData, Reader, finish};

/// A PMU's STAT word (C37.118.2-2011 Table 7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Stat(pub u16);

impl Stat {
    /// Bits 15–14: 0 good data; 1 PMU error, no information about the data; 2 test mode or
    /// absent data inserted (do not use); 3 PMU error (do not use).
    pub fn data_error(self) -> u8 {
        (self.0 >> 14) as u8
    }
    /// Bit 13: the PMU lost its time synchronisation.
    pub fn sync_lost(self) -> bool {
        self.0 & (1 << 13) != 0
    }
    /// Bit 12: data sorted by arrival (not by time stamp).
    pub fn sorted_by_arrival(self) -> bool {
        self.0 & (1 << 12) != 0
    }
    /// Bit 11: a PMU trigger is set.
    pub fn trigger(self) -> bool {
        self.0 & (1 << 11) != 0
    }
    /// Bit 10: the configuration will change within a minute (read CFG-2 again).
    pub fn config_change(self) -> bool {
        self.0 & (1 << 10) != 0
    }
    /// Bit 9: data modified by a post-processing device.
    pub fn data_modified(self) -> bool {
        self.0 & (1 << 9) != 0
    }
    /// Bits 8–6: PMU time quality code.
    pub fn time_quality(self) -> u8 {
        ((self.0 >> 6) & 0x07) as u8
    }
    /// Bits 5–4: time since the PMU's clock unlocked (0: locked or under 10 s).
    pub fn unlocked_time(self) -> u8 {
        ((self.0 >> 4) & 0x03) as u8
    }
    /// Bits 3–0: trigger reason.
    pub fn trigger_reason(self) -> u8 {
        (self.0 & 0x0F) as u8
    }
    /// The measurements may be used: no data error and the clock in sync.
    pub fn usable(self) -> bool {
        self.data_error() == 0 && !self.sync_lost()
    }
}

/// A phasor as the frame carries it, in V or A (integers already scaled by PHUNIT) and radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Phasor {
    Polar { mag: f64, ang_rad: f64 },
    Rect { re: f64, im: f64 },
}

impl Phasor {
    /// Magnitude and angle (rectangular phasors converted in f64).
    pub fn polar(self) -> (f64, f64) {
        match self {
            Phasor::Polar { mag, ang_rad } => (mag, ang_rad),
            Phasor::Rect { re, im } => (re.hypot(im), im.atan2(re)),
        }
    }
}

/// One PMU's block of a data frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PmuData {
    pub stat: Stat,
    pub phasors: Vec<Phasor>,
    /// FREQ as a frequency in Hz (an integer FREQ is mHz from the nominal).
    pub freq_hz: f64,
    /// DFREQ, ROCOF in Hz/s (an integer DFREQ is Hz/s × 100).
    pub dfreq_hz_per_s: f64,
    /// Analogs (integers multiplied by ANUNIT's factor).
    pub analogs: Vec<f64>,
    pub digitals: Vec<u16>,
}

/// A data frame read with its configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct DataFrame {
    pub prefix: Prefix,
    pub pmus: Vec<PmuData>,
}

impl Config {
    /// Reads a data frame's fields with this configuration: its IDCODE must be this stream's and
    /// its length the one the PMU blocks' formats give.
    pub fn decode_data(&self, raw: &RawData) -> Result<DataFrame, FrameError> {
        if raw.prefix.idcode != self.prefix.idcode {
            return Err(FrameError::mismatch(format!(
                "IDCODE {} is not the configuration's {}",
                raw.prefix.idcode, self.prefix.idcode
            )));
        }
        let need = self.data_body_len();
        if raw.body.len() != need {
            return Err(FrameError::mismatch(format!(
                "{} bytes of measurements where the configuration's {} PMU block(s) need {need}",
                raw.body.len(),
                self.pmus.len()
            )));
        }
        let mut r = Reader::new(&raw.body, "data");
        let mut pmus = Vec::with_capacity(self.pmus.len());
        for p in &self.pmus {
            pmus.push(decode_block(&mut r, p)?);
        }
        Ok(DataFrame {
            prefix: raw.prefix,
            pmus,
        })
    }
}

fn decode_block(r: &mut Reader<'_>, p: &PmuConfig) -> Result<PmuData, FrameError> {
    let f = p.format;
    let stat = Stat(r.u16()?);
    let mut phasors = Vec::with_capacity(p.phasors.len());
    for c in &p.phasors {
        let ph = match (f.phasor_float, f.polar) {
            (true, true) => {
                let (mag, ang) = (r.f32()?, r.f32()?);
                Phasor::Polar {
                    mag: mag.into(),
                    ang_rad: ang.into(),
                }
            }
            (true, false) => {
                let (re, im) = (r.f32()?, r.f32()?);
                Phasor::Rect {
                    re: re.into(),
                    im: im.into(),
                }
            }
            (false, true) => {
                let (mag, ang) = (r.u16()?, r.i16()?);
                Phasor::Polar {
                    mag: f64::from(mag) * c.units_per_bit(),
                    ang_rad: f64::from(ang) / 1e4,
                }
            }
            (false, false) => {
                let (re, im) = (r.i16()?, r.i16()?);
                Phasor::Rect {
                    re: f64::from(re) * c.units_per_bit(),
                    im: f64::from(im) * c.units_per_bit(),
                }
            }
        };
        phasors.push(ph);
    }
    let (freq_hz, dfreq_hz_per_s) = if f.freq_float {
        (f64::from(r.f32()?), f64::from(r.f32()?))
    } else {
        (
            p.nominal_hz + f64::from(r.i16()?) / 1e3,
            f64::from(r.i16()?) / 1e2,
        )
    };
    let mut analogs = Vec::with_capacity(p.analogs.len());
    for c in &p.analogs {
        analogs.push(if f.analog_float {
            f64::from(r.f32()?)
        } else {
            f64::from(r.i16()?) * f64::from(c.scale)
        });
    }
    let mut digitals = Vec::with_capacity(p.digitals.len());
    for _ in &p.digitals {
        digitals.push(r.u16()?);
    }
    Ok(PmuData {
        stat,
        phasors,
        freq_hz,
        dfreq_hz_per_s,
        analogs,
        digitals,
    })
}

impl DataFrame {
    /// The whole frame, written in `cfg`'s formats (floats rounded to f32, integers rounded to the
    /// nearest count; a value outside an integer field's range is an error).
    pub fn encode(&self, cfg: &Config) -> Result<Vec<u8>, FrameError> {
        if self.pmus.len() != cfg.pmus.len() {
            return Err(enc(format!(
                "{} PMU blocks for a configuration of {}",
                self.pmus.len(),
                cfg.pmus.len()
            )));
        }
        let mut b = Vec::with_capacity(cfg.data_body_len());
        for (d, p) in self.pmus.iter().zip(&cfg.pmus) {
            encode_block(&mut b, d, p)?;
        }
        let mut prefix = self.prefix;
        prefix.frame_type = FrameType::Data;
        finish(&prefix, &b)
    }
}

fn enc(detail: String) -> FrameError {
    FrameError::Encode { detail }
}

fn int16(v: f64, what: &str) -> Result<i16, FrameError> {
    let r = v.round();
    if r.is_finite() && (f64::from(i16::MIN)..=f64::from(i16::MAX)).contains(&r) {
        Ok(r as i16)
    } else {
        Err(enc(format!("{what} {v} does not fit a 16-bit integer")))
    }
}

fn uint16(v: f64, what: &str) -> Result<u16, FrameError> {
    let r = v.round();
    if r.is_finite() && (0.0..=f64::from(u16::MAX)).contains(&r) {
        Ok(r as u16)
    } else {
        Err(enc(format!(
            "{what} {v} does not fit a 16-bit unsigned integer"
        )))
    }
}

fn encode_block(b: &mut Vec<u8>, d: &PmuData, p: &PmuConfig) -> Result<(), FrameError> {
    let f = p.format;
    if d.phasors.len() != p.phasors.len()
        || d.analogs.len() != p.analogs.len()
        || d.digitals.len() != p.digitals.len()
    {
        return Err(enc(format!(
            "PMU '{}': channel counts differ from its configuration",
            p.station
        )));
    }
    b.extend_from_slice(&d.stat.0.to_be_bytes());
    for (ph, c) in d.phasors.iter().zip(&p.phasors) {
        let (x, y) = match (f.polar, *ph) {
            (true, ph) => ph.polar(),
            (false, Phasor::Rect { re, im }) => (re, im),
            (false, Phasor::Polar { mag, ang_rad }) => (mag * ang_rad.cos(), mag * ang_rad.sin()),
        };
        if f.phasor_float {
            b.extend_from_slice(&(x as f32).to_be_bytes());
            b.extend_from_slice(&(y as f32).to_be_bytes());
            continue;
        }
        let unit = c.units_per_bit();
        if f.polar {
            b.extend_from_slice(&uint16(x / unit, "phasor magnitude count")?.to_be_bytes());
            b.extend_from_slice(&int16(y * 1e4, "phasor angle count")?.to_be_bytes());
        } else {
            b.extend_from_slice(&int16(x / unit, "phasor real count")?.to_be_bytes());
            b.extend_from_slice(&int16(y / unit, "phasor imaginary count")?.to_be_bytes());
        }
    }
    if f.freq_float {
        b.extend_from_slice(&(d.freq_hz as f32).to_be_bytes());
        b.extend_from_slice(&(d.dfreq_hz_per_s as f32).to_be_bytes());
    } else {
        let df = (d.freq_hz - p.nominal_hz) * 1e3;
        b.extend_from_slice(&int16(df, "FREQ (mHz from nominal)")?.to_be_bytes());
        b.extend_from_slice(&int16(d.dfreq_hz_per_s * 1e2, "DFREQ")?.to_be_bytes());
    }
    for (v, c) in d.analogs.iter().zip(&p.analogs) {
        if f.analog_float {
            b.extend_from_slice(&(*v as f32).to_be_bytes());
        } else {
            let scale = if c.scale == 0 {
                1.0
            } else {
                f64::from(c.scale)
            };
            b.extend_from_slice(&int16(v / scale, "analog count")?.to_be_bytes());
        }
    }
    for w in &d.digitals {
        b.extend_from_slice(&w.to_be_bytes());
    }
    Ok(())
}
