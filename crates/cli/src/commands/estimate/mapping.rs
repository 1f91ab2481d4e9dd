//! From a stream's CFG-2 to the model's report: which value of a data frame is which channel,
//! by name, and in which unit (per unit and radians, as the model learned them).
//!
//! A phasor named `N` in the CFG (or `M` where the mapping file says `N = "M"`) gives the
//! channels `M_mag_pu` and `M_ang_rad`; an analog `N` gives `M`; each PMU's FREQ and DFREQ give
//! `frequency_hz` and `rocof_hz_per_s` (prefixed `pmuK_` for the second PMU on). A C37.118 phasor
//! is an RMS value in volts or amperes; its per-unit base is not in the stream, so the mapping
//! file gives it: `nominal_voltage_v` (the rated phase-to-ground RMS voltage, the datasets'
//! voltage base) and `nominal_current_a` (the base current S_base/(√3·V_ll)). See
//! docs/conventions.md.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context, bail};
use c37118::{Config, DataFrame, PhasorKind};
use serde::Deserialize;

/// The `--map` file.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapFile {
    /// Per-unit base of voltage phasors: rated phase-to-ground RMS voltage, V.
    pub nominal_voltage_v: Option<f64>,
    /// Per-unit base of current phasors: RMS, A.
    pub nominal_current_a: Option<f64>,
    /// The stream's channel name → the model's channel name (phasors: the stem before
    /// `_mag_pu` / `_ang_rad`).
    #[serde(default)]
    pub channels: BTreeMap<String, String>,
}

impl MapFile {
    pub fn load(path: Option<&Path>) -> anyhow::Result<MapFile> {
        let Some(path) = path else {
            return Ok(MapFile::default());
        };
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("reading the mapping file '{}'", path.display()))?;
        let map: MapFile = toml::from_str(&text)
            .with_context(|| format!("reading the mapping file '{}'", path.display()))?;
        for (key, v) in [
            ("nominal_voltage_v", map.nominal_voltage_v),
            ("nominal_current_a", map.nominal_current_a),
        ] {
            if let Some(v) = v
                && !(v.is_finite() && v > 0.0)
            {
                bail!(
                    "mapping file '{}': {key} = {v} must be a positive number",
                    path.display()
                );
            }
        }
        Ok(map)
    }
}

/// Where one report channel comes from in a data frame.
#[derive(Debug, Clone, Copy)]
enum Source {
    Magnitude {
        pmu: usize,
        phasor: usize,
        base: f64,
    },
    Angle {
        pmu: usize,
        phasor: usize,
    },
    Analog {
        pmu: usize,
        analog: usize,
    },
    Frequency {
        pmu: usize,
    },
    Rocof {
        pmu: usize,
    },
}

/// The channels of the stream the model reads, in the stream's order, with their sources.
#[derive(Debug, Clone)]
pub struct StreamMap {
    pub names: Vec<String>,
    sources: Vec<Source>,
}

/// A channel the stream offers before the model is asked: name, source, and for a phasor
/// magnitude which base it needs.
struct Offer {
    name: String,
    source: Source,
    needs: Option<PhasorKind>,
}

fn offers(cfg: &Config, map: &MapFile) -> Vec<Offer> {
    let rename = |n: &str| {
        map.channels
            .get(n)
            .cloned()
            .unwrap_or_else(|| n.to_string())
    };
    let mut out = Vec::new();
    for (k, p) in cfg.pmus.iter().enumerate() {
        let prefix = if k == 0 {
            String::new()
        } else {
            format!("pmu{k}_")
        };
        for (i, ph) in p.phasors.iter().enumerate() {
            let stem = rename(&ph.name);
            let base = match ph.kind {
                PhasorKind::Voltage => map.nominal_voltage_v,
                PhasorKind::Current => map.nominal_current_a,
            };
            out.push(Offer {
                name: format!("{stem}_mag_pu"),
                source: Source::Magnitude {
                    pmu: k,
                    phasor: i,
                    base: base.unwrap_or(f64::NAN),
                },
                needs: base.is_none().then_some(ph.kind),
            });
            out.push(Offer {
                name: format!("{stem}_ang_rad"),
                source: Source::Angle { pmu: k, phasor: i },
                needs: None,
            });
        }
        for (i, a) in p.analogs.iter().enumerate() {
            out.push(Offer {
                name: rename(&a.name),
                source: Source::Analog { pmu: k, analog: i },
                needs: None,
            });
        }
        for (name, source) in [
            ("frequency_hz", Source::Frequency { pmu: k }),
            ("rocof_hz_per_s", Source::Rocof { pmu: k }),
        ] {
            out.push(Offer {
                name: format!("{prefix}{name}"),
                source,
                needs: None,
            });
        }
    }
    out
}

impl StreamMap {
    /// The stream's channels that `model_channels` (the model's report layout) names. A channel
    /// the model reads that the stream lacks is an error listing what the stream has; so is a
    /// phasor magnitude without its per-unit base.
    pub fn new(cfg: &Config, map: &MapFile, model_channels: &[String]) -> anyhow::Result<Self> {
        let offered = offers(cfg, map);
        let mut names = Vec::new();
        let mut sources = Vec::new();
        for o in &offered {
            if !model_channels.contains(&o.name) || names.contains(&o.name) {
                continue;
            }
            if let Some(kind) = o.needs {
                let key = match kind {
                    PhasorKind::Voltage => "nominal_voltage_v",
                    PhasorKind::Current => "nominal_current_a",
                };
                bail!(
                    "the model reads '{}', a {} phasor the stream sends in {}: give its per-unit base as `{key}` in the --map file",
                    o.name,
                    if kind == PhasorKind::Voltage {
                        "voltage"
                    } else {
                        "current"
                    },
                    if kind == PhasorKind::Voltage {
                        "volts"
                    } else {
                        "amperes"
                    },
                );
            }
            names.push(o.name.clone());
            sources.push(o.source);
        }
        if let Some(missing) = model_channels.iter().find(|c| !names.contains(c)) {
            let have: Vec<&str> = offered.iter().map(|o| o.name.as_str()).collect();
            bail!(
                "the stream's CFG-2 has no channel for the model's '{missing}' (the stream gives: {}); map names with [channels] in --map",
                have.join(", ")
            );
        }
        Ok(StreamMap { names, sources })
    }

    /// The report of one data frame, in [`names`](Self::names)' order: magnitudes over their
    /// base, angles in radians (a rectangular phasor's in f64, then each value to f32).
    pub fn report(&self, d: &DataFrame, out: &mut Vec<f32>) {
        out.clear();
        for s in &self.sources {
            // The map and the frame come from the same CFG-2 (decode_data checked the blocks);
            // a value that is not there anyway is NaN, which the estimator refuses by name.
            let phasor = |pmu: usize, i: usize| d.pmus.get(pmu).and_then(|p| p.phasors.get(i));
            let block = |pmu: usize| d.pmus.get(pmu);
            let v = match *s {
                Source::Magnitude {
                    pmu,
                    phasor: i,
                    base,
                } => phasor(pmu, i).map_or(f64::NAN, |p| p.polar().0 / base),
                Source::Angle { pmu, phasor: i } => {
                    phasor(pmu, i).map_or(f64::NAN, |p| p.polar().1)
                }
                Source::Analog { pmu, analog } => block(pmu)
                    .and_then(|p| p.analogs.get(analog).copied())
                    .unwrap_or(f64::NAN),
                Source::Frequency { pmu } => block(pmu).map_or(f64::NAN, |p| p.freq_hz),
                Source::Rocof { pmu } => block(pmu).map_or(f64::NAN, |p| p.dfreq_hz_per_s),
            };
            out.push(v as f32);
        }
    }
}

#[cfg(test)]
mod tests {
    use c37118::{
        Config, ConfigKind, DataFrame, Format, FrameType, Phasor, PhasorChannel, PhasorKind,
        PmuConfig, PmuData, Prefix, Stat,
    };

    use super::*;

    fn cfg() -> Config {
        let ph = |name: &str, kind| PhasorChannel {
            name: name.into(),
            kind,
            scale: 0,
        };
        Config {
            kind: ConfigKind::Cfg2,
            prefix: Prefix::new(FrameType::Cfg2, 1, 0, 0),
            time_base: 1_000_000,
            time_base_flags: 0,
            pmus: vec![PmuConfig {
                station: "S".into(),
                idcode: 1,
                format: Format::from_bits(0b1110),
                phasors: vec![ph("VA", PhasorKind::Voltage), ph("IA", PhasorKind::Current)],
                analogs: vec![],
                digitals: vec![],
                nominal_hz: 60.0,
                cfg_count: 0,
            }],
            data_rate: 60,
        }
    }

    fn model(names: &[&str]) -> Vec<String> {
        names.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn channels_are_renamed_and_converted_to_per_unit_and_radians() {
        let map: MapFile = toml::from_str(
            "nominal_voltage_v = 1000.0\nnominal_current_a = 50.0\n[channels]\nVA = \"v_a\"\n",
        )
        .expect("map");
        let wanted = model(&["frequency_hz", "IA_ang_rad", "v_a_mag_pu", "v_a_ang_rad"]);
        let m = StreamMap::new(&cfg(), &map, &wanted).expect("covers the model");
        // The stream's order, the model's names only.
        assert_eq!(
            m.names,
            ["v_a_mag_pu", "v_a_ang_rad", "IA_ang_rad", "frequency_hz"]
        );
        let d = DataFrame {
            prefix: Prefix::new(FrameType::Data, 1, 0, 0),
            pmus: vec![PmuData {
                stat: Stat(0),
                // Rectangular: 3-4-5 triangle, so |V| = 500 V = 0.5 pu.
                phasors: vec![
                    Phasor::Rect {
                        re: 300.0,
                        im: 400.0,
                    },
                    Phasor::Rect { re: 0.0, im: -2.0 },
                ],
                freq_hz: 59.5,
                dfreq_hz_per_s: 0.0,
                analogs: vec![],
                digitals: vec![],
            }],
        };
        let mut r = Vec::new();
        m.report(&d, &mut r);
        let ang = 400f64.atan2(300.0) as f32;
        assert_eq!(r, [0.5, ang, -std::f32::consts::FRAC_PI_2, 59.5]);
    }

    #[test]
    fn a_magnitude_without_its_base_or_a_missing_channel_is_an_error() {
        let map: MapFile = toml::from_str("nominal_current_a = 50.0\n").expect("map");
        let err = StreamMap::new(&cfg(), &map, &model(&["VA_mag_pu"])).expect_err("no base");
        assert!(err.to_string().contains("`nominal_voltage_v`"), "{err}");
        let err = StreamMap::new(&cfg(), &map, &model(&["VB_ang_rad"])).expect_err("absent");
        let msg = err.to_string();
        assert!(
            msg.contains("'VB_ang_rad'") && msg.contains("VA_ang_rad"),
            "{msg}"
        );
        let bad: Result<MapFile, _> = toml::from_str("nominal_volts = 1.0\n");
        assert!(bad.is_err(), "unknown keys are refused");
    }
}
