//! Frames against the standard's worked examples, round trips in every format, the framer on
//! split and coalesced reads, and malformed input (truncations, flipped bytes, random bytes).
//!
//! Reference: the example CFG-2 and data frames of IEEE C37.118 (the "Station A", IDCODE 7734
//! frames of C37.118-2005 Annex F, kept in C37.118.2-2011), as published byte for byte in pyPMU's
//! `tests/validate_frames.py` (github.com/iicsys/pypmu); and CRC-16/CCITT-FALSE's check value.

use c37118::{
    AnalogChannel, Command, CommandFrame, Config, ConfigKind, DataFrame, DigitalWord, Format,
    Frame, FrameError, FrameType, Framed, Framer, HeaderFrame, Phasor, PhasorChannel, PhasorKind,
    PmuConfig, PmuData, Prefix, Stat, crc_ccitt, parse_frame,
};

fn hex(s: &str) -> Vec<u8> {
    let s: String = s.split_whitespace().collect();
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).expect("test hex"))
        .collect()
}

const EXAMPLE_CFG2: &str = "aa3101c61e36448527f056071098000f4240000153746174696f6e2041202020202020201e360004000400030001564120
    20202020202020202020202020564220202020202020202020202020205643202020202020202020202020202049312020
    202020202020202020202020414e414c4f4731202020202020202020414e414c4f4732202020202020202020414e414c4f
    4733202020202020202020425245414b4552203120535441545553425245414b4552203220535441545553425245414b45
    52203320535441545553425245414b4552203420535441545553425245414b4552203520535441545553425245414b4552
    203620535441545553425245414b4552203720535441545553425245414b4552203820535441545553425245414b455220
    3920535441545553425245414b4552204120535441545553425245414b4552204220535441545553425245414b45522043
    20535441545553425245414b4552204420535441545553425245414b4552204520535441545553425245414b4552204620
    535441545553425245414b4552204720535441545553000df847000df847000df8470100b2d00000000101000001020000
    010000ffff00000016001ed5d1";
const EXAMPLE_DATA: &str = "aa0100341e3644853600000041b10000392b0000e36ace7ce36a31830444000009c4000042c80000447a0000461c4000
    3c12d43f";

fn example_cfg() -> Config {
    match parse_frame(&hex(EXAMPLE_CFG2)) {
        Ok(Frame::Config(c)) => c,
        other => panic!("the example CFG-2 did not parse: {other:?}"),
    }
}

#[test]
fn the_standards_example_cfg2_decodes_and_encodes_to_the_same_bytes() {
    let bytes = hex(EXAMPLE_CFG2);
    // The CRC it carries is the one the polynomial gives.
    let n = bytes.len();
    assert_eq!(crc_ccitt(&bytes[..n - 2]), 0xD5D1);
    let cfg = example_cfg();
    assert_eq!(cfg.kind, ConfigKind::Cfg2);
    assert_eq!(cfg.prefix.idcode, 7734);
    assert_eq!(cfg.time_base, 1_000_000);
    assert_eq!(cfg.data_rate, 30);
    assert_eq!(cfg.period_s(), Some(1.0 / 30.0));
    assert_eq!(cfg.prefix.time_quality(), 0x56);
    let p = &cfg.pmus[0];
    assert_eq!(p.station, "Station A");
    let names: Vec<_> = p.phasors.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["VA", "VB", "VC", "I1"]);
    assert_eq!(p.phasors[0].scale, 915_527);
    assert_eq!(p.phasors[3].kind, PhasorKind::Current);
    assert_eq!(p.phasors[3].scale, 45_776);
    assert_eq!(p.analogs[2].name, "ANALOG3");
    assert_eq!(p.digitals[0].names[15], "BREAKER G STATUS");
    assert_eq!(p.nominal_hz, 60.0);
    assert_eq!(p.cfg_count, 22);
    assert_eq!(
        p.format,
        Format {
            polar: false,
            phasor_float: false,
            analog_float: true,
            freq_float: false
        }
    );
    assert_eq!(cfg.encode().expect("encodes"), bytes);
}

#[test]
fn the_standards_example_data_frame_decodes_and_encodes_to_the_same_bytes() {
    let cfg = example_cfg();
    let bytes = hex(EXAMPLE_DATA);
    let n = bytes.len();
    assert_eq!(crc_ccitt(&bytes[..n - 2]), 0xD43F);
    let Ok(Frame::Data(raw)) = parse_frame(&bytes) else {
        panic!("not a data frame")
    };
    let d = cfg.decode_data(&raw).expect("matches its CFG-2");
    assert_eq!(d.prefix.soc, 1_149_580_800);
    assert_eq!(d.prefix.fraction(), 16_817);
    let t = d.prefix.time_s(cfg.time_base).expect("a time");
    assert!((t - 1_149_580_800.016_817).abs() < 1e-6, "{t}");
    let m = &d.pmus[0];
    assert_eq!(m.stat, Stat(0));
    assert!(m.stat.usable());
    assert_eq!(
        m.phasors[0],
        Phasor::Rect {
            re: 14635.0 * (915_527.0 * 1e-5),
            im: 0.0
        }
    );
    assert_eq!(
        m.phasors[1],
        Phasor::Rect {
            re: -7318.0 * (915_527.0 * 1e-5),
            im: -12676.0 * (915_527.0 * 1e-5)
        }
    );
    // 2500 mHz above the nominal 60 Hz.
    assert_eq!(m.freq_hz, 62.5);
    assert_eq!(m.dfreq_hz_per_s, 0.0);
    assert_eq!(m.analogs, [100.0, 1000.0, 10000.0]);
    assert_eq!(m.digitals, [0x3C12]);
    assert_eq!(d.encode(&cfg).expect("encodes"), bytes);
}

fn words(prefix: &str) -> Vec<String> {
    (0..16).map(|b| format!("{prefix}{b}")).collect()
}

/// A two-PMU configuration in `format` with every kind of channel.
fn config(format: Format) -> Config {
    let pmu = |station: &str, idcode| PmuConfig {
        station: station.into(),
        idcode,
        format,
        phasors: vec![
            PhasorChannel {
                name: "VA".into(),
                kind: PhasorKind::Voltage,
                scale: 2_000,
            },
            PhasorChannel {
                name: "IA".into(),
                kind: PhasorKind::Current,
                scale: 50,
            },
        ],
        analogs: vec![AnalogChannel {
            name: "P_MW".into(),
            kind: 1,
            scale: -3,
        }],
        digitals: vec![DigitalWord {
            names: words("BRK"),
            normal: 0,
            valid: 0xFFFF,
        }],
        nominal_hz: 50.0,
        cfg_count: 3,
    };
    Config {
        kind: ConfigKind::Cfg2,
        prefix: Prefix::new(FrameType::Cfg2, 17, 1_700_000_000, 250_000),
        time_base: 1_000_000,
        time_base_flags: 0,
        pmus: vec![pmu("PMU one", 1), pmu("PMU two", 2)],
        data_rate: 50,
    }
}

/// Values exactly representable in every format of [`config`] (whole counts of each unit).
fn data(cfg: &Config) -> DataFrame {
    let block = |k: f64| {
        let (re, im) = (0.02 * 1200.0 * k, -0.02 * 700.0);
        PmuData {
            stat: Stat(0x2000),
            phasors: vec![
                if cfg.pmus[0].format.polar {
                    Phasor::Polar {
                        mag: 0.02 * 30000.0,
                        ang_rad: -0.5,
                    }
                } else {
                    Phasor::Rect { re, im }
                },
                Phasor::Rect {
                    re: 0.0005 * 100.0,
                    im: 0.0,
                },
            ],
            freq_hz: 49.875,
            dfreq_hz_per_s: -0.25,
            analogs: vec![-225.0],
            digitals: vec![0x8002],
        }
    };
    DataFrame {
        prefix: Prefix::new(FrameType::Data, 17, 1_700_000_000, 500_000),
        pmus: vec![block(1.0), block(2.0)],
    }
}

#[test]
fn every_format_round_trips() {
    for bits in 0..16 {
        let cfg = config(Format::from_bits(bits));
        let bytes = cfg.encode().expect("cfg encodes");
        let Ok(Frame::Config(back)) = parse_frame(&bytes) else {
            panic!("format {bits}: CFG-2 did not parse")
        };
        assert_eq!(back, cfg, "format {bits}");
        let d = data(&cfg);
        let raw = d.encode(&cfg).expect("data encodes");
        assert_eq!(raw.len(), 16 + cfg.data_body_len());
        let Ok(Frame::Data(raw)) = parse_frame(&raw) else {
            panic!("format {bits}: data did not parse")
        };
        let got = cfg.decode_data(&raw).expect("matches");
        for (g, w) in got.pmus.iter().zip(&d.pmus) {
            assert_eq!(g.stat, w.stat);
            assert!(g.stat.sync_lost() && !g.stat.usable());
            assert_eq!(g.freq_hz, w.freq_hz, "format {bits}");
            assert_eq!(g.dfreq_hz_per_s, w.dfreq_hz_per_s, "format {bits}");
            assert_eq!(g.analogs, w.analogs, "format {bits}");
            assert_eq!(g.digitals, w.digitals);
            for (a, b) in g.phasors.iter().zip(&w.phasors) {
                let ((am, aa), (bm, ba)) = (a.polar(), b.polar());
                // Integer polar angles are 1e-4 rad counts; rectangular ones go through cos/sin.
                assert!(
                    (am - bm).abs() <= 1e-9 * bm.max(1.0),
                    "format {bits}: {a:?} {b:?}"
                );
                assert!((aa - ba).abs() <= 1e-6, "format {bits}: {a:?} {b:?}");
            }
        }
        assert_eq!(got.prefix.time_s(cfg.time_base), Some(1_700_000_000.5));
    }
}

#[test]
fn command_and_header_frames_round_trip() {
    for cmd in [
        Command::TurnOff,
        Command::TurnOn,
        Command::SendHeader,
        Command::SendCfg1,
        Command::SendCfg2,
        Command::SendCfg3,
        Command::Other(0x1234),
    ] {
        let f = CommandFrame::new(7734, cmd, 1, 2);
        let bytes = f.encode().expect("encodes");
        assert_eq!(bytes.len(), 18);
        assert_eq!(parse_frame(&bytes), Ok(Frame::Command(f)));
    }
    let h = HeaderFrame {
        prefix: Prefix::new(FrameType::Header, 9, 5, 6),
        text: "PMU at BUS 2000".into(),
    };
    assert_eq!(
        parse_frame(&h.encode().expect("encodes")),
        Ok(Frame::Header(h))
    );
}

#[test]
fn typed_errors_name_the_problem() {
    let good = hex(EXAMPLE_DATA);
    let mut bad = good.clone();
    bad[0] = 0xAB;
    assert_eq!(parse_frame(&bad), Err(FrameError::BadSync { found: 0xAB }));
    let mut bad = good.clone();
    bad[20] ^= 0x01;
    assert_eq!(
        parse_frame(&bad),
        Err(FrameError::Crc {
            carried: 0xD43F,
            computed: crc_ccitt(&bad[..bad.len() - 2])
        })
    );
    let msg = parse_frame(&bad).expect_err("crc").to_string();
    assert!(msg.contains("0xD43F"), "{msg}");
    assert!(matches!(
        parse_frame(&good[..30]),
        Err(FrameError::Short { need: 52, .. })
    ));
    let mut long = good.clone();
    long.push(0);
    assert!(matches!(
        parse_frame(&long),
        Err(FrameError::FrameSize { .. })
    ));
    // CFG-3 is refused with its own error.
    let cfg3 = c37118::HeaderFrame {
        prefix: Prefix::new(FrameType::Cfg3, 1, 0, 0),
        text: String::new(),
    }
    .encode()
    .expect("encodes");
    assert!(matches!(
        parse_frame(&cfg3),
        Err(FrameError::Unsupported { .. })
    ));
    // A data frame of another length than its CFG-2 gives, or of another stream.
    let cfg = example_cfg();
    let other = config(Format::from_bits(15));
    let d = data(&other).encode(&other).expect("encodes");
    let Ok(Frame::Data(raw)) = parse_frame(&d) else {
        panic!()
    };
    let err = cfg.decode_data(&raw).expect_err("another stream");
    assert!(err.to_string().contains("IDCODE 17"), "{err}");
    let mut raw2 = raw.clone();
    raw2.prefix.idcode = 7734;
    let err = cfg.decode_data(&raw2).expect_err("another layout");
    assert!(matches!(err, FrameError::ConfigMismatch { .. }), "{err}");
}

#[test]
fn the_framer_splits_coalesced_and_partial_reads() {
    let cfg = example_cfg();
    let stream: Vec<u8> = [hex(EXAMPLE_CFG2), hex(EXAMPLE_DATA), hex(EXAMPLE_DATA)].concat();
    for chunk in [1, 3, 7, 52, 100, stream.len()] {
        let mut f = Framer::new();
        let mut frames = Vec::new();
        for piece in stream.chunks(chunk) {
            f.push(piece);
            while let Some(x) = f.next_frame() {
                frames.push(x);
            }
        }
        assert_eq!(f.pending(), 0);
        assert_eq!(frames.len(), 3, "chunks of {chunk}");
        assert_eq!(frames[1], Framed::Frame(hex(EXAMPLE_DATA)));
        let Framed::Frame(bytes) = &frames[2] else {
            panic!()
        };
        let Ok(Frame::Data(raw)) = parse_frame(bytes) else {
            panic!()
        };
        cfg.decode_data(&raw).expect("decodes");
    }
}

#[test]
fn the_framer_resynchronises_after_garbage_and_corrupt_frames() {
    let data = hex(EXAMPLE_DATA);
    let mut corrupt = data.clone();
    corrupt[25] ^= 0xFF;
    let stream: Vec<u8> = [
        b"xyz".to_vec(),
        data.clone(),
        corrupt,
        vec![0xAA, 0x01, 0x00, 0x03],
        data.clone(),
    ]
    .concat();
    let mut f = Framer::new();
    f.push(&stream);
    let mut out = Vec::new();
    while let Some(x) = f.next_frame() {
        out.push(x);
    }
    let kinds: Vec<_> = out
        .iter()
        .map(|x| match x {
            Framed::Frame(_) => "frame",
            Framed::Dropped {
                error: FrameError::BadSync { .. },
                ..
            } => "sync",
            Framed::Dropped {
                error: FrameError::Crc { .. },
                ..
            } => "crc",
            Framed::Dropped {
                error: FrameError::FrameSize { .. },
                ..
            } => "size",
            Framed::Dropped { .. } => "other",
        })
        .collect();
    assert_eq!(kinds, ["sync", "frame", "crc", "size", "sync", "frame"]);
}

/// SplitMix64: reproducible bytes for the fuzz loops (no statistical claim needed).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
}

/// Parses `bytes` every way a client would; must return, never panic.
fn swallow(bytes: &[u8], cfg: &Config) {
    if let Ok(Frame::Data(raw)) = parse_frame(bytes) {
        let _ = cfg.decode_data(&raw);
    }
    let mut f = Framer::new();
    f.push(bytes);
    while let Some(x) = f.next_frame() {
        if let Framed::Frame(b) = x {
            let _ = parse_frame(&b);
        }
    }
}

#[test]
fn truncations_and_random_corruptions_are_errors_not_panics() {
    let cfg = example_cfg();
    let valid = [
        hex(EXAMPLE_CFG2),
        hex(EXAMPLE_DATA),
        CommandFrame::new(1, Command::TurnOn, 0, 0)
            .encode()
            .expect("encodes"),
    ];
    for frame in &valid {
        for cut in 0..frame.len() {
            assert!(parse_frame(&frame[..cut]).is_err(), "cut at {cut}");
            swallow(&frame[..cut], &cfg);
        }
    }
    let mut rng = Rng(37118);
    for _ in 0..20_000 {
        let base = &valid[(rng.next() % 3) as usize];
        let mut b = base.clone();
        for _ in 0..=rng.next() % 4 {
            let i = (rng.next() as usize) % b.len();
            b[i] = rng.next() as u8;
        }
        // Fix the CRC half the time, so the corruption reaches the field readers.
        if rng.next().is_multiple_of(2) {
            let n = b.len();
            let crc = crc_ccitt(&b[..n - 2]);
            b[n - 2..].copy_from_slice(&crc.to_be_bytes());
        }
        swallow(&b, &cfg);
    }
    for len in 0..300 {
        let b: Vec<u8> = (0..len).map(|_| rng.next() as u8).collect();
        swallow(&b, &cfg);
        let mut framed = vec![0xAA, 0x31];
        framed.extend_from_slice(&((len + 16) as u16).to_be_bytes());
        framed.extend_from_slice(&[0; 10]);
        framed.extend_from_slice(&b);
        let crc = crc_ccitt(&framed);
        framed.extend_from_slice(&crc.to_be_bytes());
        // A CFG-2 of random fields with a good CRC: an error (or, rarely, a config), no panic.
        let _ = parse_frame(&framed);
    }
}
