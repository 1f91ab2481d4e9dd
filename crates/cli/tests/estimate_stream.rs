//! `rotorgen estimate` against a scripted PMU of our own (a TCP server in this test) that breaks
//! its stream in every way issue 17 lists: a corrupt CRC, bytes that are not a frame, a lost and
//! a late frame, STAT saying data invalid and sync lost, another IDCODE, a CFG-2 change (sent,
//! and unsent: data frames of another layout), and a closed connection. The counts must be exact, the process must stream on to the end, and no
//! faulty frame may give a valid-looking estimate.
//!
//! Reference for the estimates themselves: the same reports pushed offline into `mlp-infer`
//! (bit for bit), the values the stream carries (float32) over the mapping file's bases.

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::process::Command as Process;
use std::time::Duration;

use c37118::{
    Command, Config, ConfigKind, DataFrame, Format, Frame, FrameType, Framed, Framer, Phasor,
    PhasorChannel, PhasorKind, PmuConfig, PmuData, Prefix, Stat, parse_frame,
};
use mlp_infer::{BoundedNets, Estimator, testing};

const ID: u16 = 4711;
const SOC0: u32 = 1_800_000_000;
const RATE: i16 = 50;
const V_BASE: f64 = 1000.0;
const I_BASE: f64 = 100.0;

/// The phasor stems of the test model's layout (`v_a`, …, `i4_c`), in layout order.
fn stems() -> Vec<String> {
    testing::LAYOUT
        .iter()
        .filter_map(|c| c.strip_suffix("_mag_pu"))
        .map(String::from)
        .collect()
}

fn cfg(order: &[String], cfg_count: u16) -> Config {
    let phasors = order
        .iter()
        .map(|s| PhasorChannel {
            name: s.clone(),
            kind: if s.starts_with('v') {
                PhasorKind::Voltage
            } else {
                PhasorKind::Current
            },
            scale: 0,
        })
        .collect();
    Config {
        kind: ConfigKind::Cfg2,
        prefix: Prefix::new(FrameType::Cfg2, ID, SOC0, 0),
        time_base: 1_000_000,
        time_base_flags: 0,
        pmus: vec![PmuConfig {
            station: "TEST PMU".into(),
            idcode: ID,
            format: Format::from_bits(0b1111),
            phasors,
            analogs: vec![],
            digitals: vec![],
            nominal_hz: 50.0,
            cfg_count,
        }],
        data_rate: RATE,
    }
}

/// Report `k`'s phasor (engineering units) for stem `s`.
fn phasor(s: &str, k: u32) -> (f64, f64) {
    let base = if s.starts_with('v') {
        V_BASE
    } else {
        0.5 * I_BASE
    };
    let j = s.len() as f64 + s.as_bytes()[s.len() - 1] as f64;
    let mag = base * (1.0 + 0.02 * ((k as f64) * 0.3 + j).sin());
    let ang = (0.05 * k as f64 + 0.7 * j).sin() * 3.0;
    (mag, ang)
}

fn time(k: u32) -> (u32, u32) {
    let per_s = RATE as u32;
    (SOC0 + k / per_s, (k % per_s) * (1_000_000 / per_s))
}

fn data(cfg: &Config, k: u32, stat: u16, id: u16) -> Vec<u8> {
    let (soc, frac) = time(k);
    let phasors = cfg.pmus[0]
        .phasors
        .iter()
        .map(|c| {
            let (mag, ang_rad) = phasor(&c.name, k);
            Phasor::Polar { mag, ang_rad }
        })
        .collect();
    let d = DataFrame {
        prefix: Prefix::new(FrameType::Data, id, soc, frac),
        pmus: vec![PmuData {
            stat: Stat(stat),
            phasors,
            freq_hz: 50.0,
            dfreq_hz_per_s: 0.0,
            analogs: vec![],
            digitals: vec![],
        }],
    };
    let mut c = cfg.clone();
    c.prefix.idcode = id;
    d.encode(&c).expect("test frame encodes")
}

/// Waits for command `want` from the client, answering SendCfg2 with `cfg`.
fn serve_until(sock: &mut TcpStream, framer: &mut Framer, cfg: &Config, want: Command) {
    let mut buf = [0u8; 1024];
    loop {
        while let Some(item) = framer.next_frame() {
            let Framed::Frame(b) = item else {
                panic!("client sent a bad frame")
            };
            let Ok(Frame::Command(c)) = parse_frame(&b) else {
                panic!("not a command")
            };
            assert_eq!(c.prefix.idcode, ID);
            if c.command == Command::SendCfg2 {
                sock.write_all(&cfg.encode().expect("cfg"))
                    .expect("send cfg");
            }
            if c.command == want {
                return;
            }
        }
        let n = sock.read(&mut buf).expect("read a command");
        assert!(n > 0, "client closed before {want:?}");
        framer.push(&buf[..n]);
    }
}

fn send(sock: &mut TcpStream, bytes: &[u8]) {
    sock.write_all(bytes).expect("send");
    // Separate writes, as a PMU's frames arrive; the framer must not care either way.
    std::thread::sleep(Duration::from_millis(2));
}

fn pmu(listener: TcpListener) {
    let order = stems();
    let first = cfg(&order, 1);
    let mut reversed = order.clone();
    reversed.reverse();
    let changed = cfg(&reversed, 2);

    let (mut sock, _) = listener.accept().expect("first connection");
    let mut framer = Framer::new();
    serve_until(&mut sock, &mut framer, &first, Command::TurnOn);
    for k in 0..5 {
        send(&mut sock, &data(&first, k, 0, ID));
    }
    let mut corrupt = data(&first, 5, 0, ID);
    corrupt[30] ^= 0x40;
    send(&mut sock, &corrupt); // crc_errors 1; k = 5 lost: gap 1, missing 1
    for k in 6..10 {
        send(&mut sock, &data(&first, k, 0, ID));
    }
    send(&mut sock, &data(&first, 10, 0x8000, ID)); // stat_invalid
    send(&mut sock, &data(&first, 11, 0x2000, ID)); // stat_sync_lost
    for k in 12..15 {
        send(&mut sock, &data(&first, k, 0, ID));
    }
    send(&mut sock, &data(&first, 17, 0, ID)); // gap 2, missing 2 (15 and 16)
    send(&mut sock, b"not a frame"); // resyncs 1
    send(&mut sock, &data(&first, 18, 0, ID + 1)); // foreign_idcode 1
    send(&mut sock, &data(&first, 18, 0, ID));
    send(&mut sock, &data(&first, 18, 0, ID)); // late_frames 1
    send(&mut sock, &changed.encode().expect("cfg")); // cfg_changes 1
    for k in 19..23 {
        send(&mut sock, &data(&changed, k, 0, ID));
    }
    drop(sock); // disconnects 1

    let (mut sock, _) = listener.accept().expect("second connection");
    let mut framer = Framer::new();
    serve_until(&mut sock, &mut framer, &first, Command::TurnOn);
    // The PMU changes its configuration without sending it: a data frame of another length
    // (cfg_mismatches 1), upon which the client asks for CFG-2 again (cfg_changes 2).
    let mut wider = order.clone();
    wider.push("extra".into());
    let wider = cfg(&wider, 3);
    send(&mut sock, &data(&wider, 99, 0, ID));
    serve_until(&mut sock, &mut framer, &wider, Command::SendCfg2);
    for k in 100..105 {
        send(&mut sock, &data(&wider, k, 0, ID));
    }
    // Wait for the client's turn-off (it stops at --max-frames), then close.
    let mut buf = [0u8; 256];
    let _ = sock.set_read_timeout(Some(Duration::from_secs(5)));
    let _ = sock.read(&mut buf);
}

type Core = Estimator<f32, BoundedNets<f32, 8192, 128, 8, 4>, 16>;

/// The reports of frames `ks` as the client must build them, pushed offline.
fn offline(model: &[u8], ks: std::ops::Range<u32>) -> Vec<(f64, f64)> {
    let mut est = Core::new_boxed();
    est.load(model).expect("model loads");
    let mut out = Vec::new();
    for k in ks {
        let report: Vec<f32> = testing::LAYOUT
            .iter()
            .map(|c| {
                let (stem, is_mag) = match c.strip_suffix("_mag_pu") {
                    Some(s) => (s, true),
                    None => (c.trim_end_matches("_ang_rad"), false),
                };
                let (mag, ang) = phasor(stem, k);
                // The stream carries float32; the client divides by the base in f64.
                let base = if stem.starts_with('v') {
                    V_BASE
                } else {
                    I_BASE
                };
                if is_mag {
                    (f64::from(mag as f32) / base) as f32
                } else {
                    ang as f32
                }
            })
            .collect();
        if let Some(e) = est.push(&report).expect("finite") {
            out.push((
                f64::from(e.delta_rad.expect("δ")),
                f64::from(e.omega_pu.expect("ω")),
            ));
        }
    }
    out
}

/// The thesis model (mlp-infer's test weights) written to `dir`: its path and its bytes.
fn thesis_model_in(dir: &std::path::Path) -> (std::path::PathBuf, Vec<u8>) {
    let mut buf = vec![0u8; 1 << 16];
    let n = testing::write_thesis_model(&mut buf).expect("model fits");
    buf.truncate(n);
    let model = dir.join("model.safetensors");
    std::fs::write(&model, &buf).expect("write model");
    (model, buf)
}

#[test]
fn a_broken_stream_is_counted_and_never_gives_a_valid_looking_estimate() {
    let dir = std::env::temp_dir().join(format!("rotorgen-estimate-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let (model, model_bytes) = thesis_model_in(&dir);
    let map = dir.join("map.toml");
    std::fs::write(
        &map,
        format!("nominal_voltage_v = {V_BASE}\nnominal_current_a = {I_BASE}\n"),
    )
    .expect("write map");

    let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
    let addr = listener.local_addr().expect("addr");
    let server = std::thread::spawn(move || pmu(listener));
    let out = Process::new(env!("CARGO_BIN_EXE_rotorgen"))
        .args(["estimate", "--model"])
        .arg(&model)
        .args([
            "--connect",
            &addr.to_string(),
            "--idcode",
            &ID.to_string(),
            "--map",
        ])
        .arg(&map)
        .args([
            "--max-frames",
            "27",
            "--stall-timeout",
            "10",
            "--give-up-after",
            "20",
        ])
        .arg("--record")
        .arg(dir.join("live.mcap"))
        .output()
        .expect("rotorgen runs");
    server.join().expect("the test PMU ran its script");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "rotorgen failed:\n{stderr}");

    let summary = stderr
        .lines()
        .find_map(|l| l.strip_prefix("rotorgen estimate: {\"summary\""))
        .map(|rest| format!("{{\"summary\"{rest}"))
        .unwrap_or_else(|| panic!("no summary in:\n{stderr}"));
    let s: serde_json::Value = serde_json::from_str(&summary).expect("summary is JSON");
    let c = &s["summary"];
    let expect = [
        ("connections", 2),
        ("disconnects", 1),
        ("crc_errors", 1),
        ("resyncs", 1),
        ("gaps", 2),
        ("frames_missing", 3),
        ("late_frames", 1),
        ("foreign_idcode", 1),
        ("cfg_changes", 2),
        ("stat_invalid", 1),
        ("stat_sync_lost", 1),
        // 5 + 4 + 2 + 3 + 1 + 2 (k = 18 twice) + 4 on the first connection, 1 + 5 on the second.
        ("data_frames", 27),
        ("cfg_mismatches", 1),
        ("malformed_frames", 0),
    ];
    for (key, want) in expect {
        assert_eq!(c[key], want, "{key} in {c}\n{stderr}");
    }

    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("each stdout line is JSON"))
        .collect();
    let at = |k: u32| {
        let (soc, frac) = time(k);
        lines
            .iter()
            .filter(move |l| l["soc"] == soc && l["fracsec"] == frac)
    };
    // Frames that were lost, corrupt or invalid give no valid estimate.
    for k in [5, 15, 16] {
        assert_eq!(at(k).count(), 0, "frame {k} was never received intact");
    }
    for k in [10, 11] {
        let l: Vec<_> = at(k).collect();
        assert_eq!(l.len(), 1, "frame {k}");
        assert_eq!(l[0]["valid"], false);
        assert!(l[0]["delta_rad"].is_null() && l[0]["omega_pu"].is_null());
    }
    // Every valid line has finite numbers; the first after each restart says after_gap.
    for l in lines.iter().filter(|l| l["valid"] == true) {
        assert!(l["delta_rad"].as_f64().is_some_and(f64::is_finite), "{l}");
    }
    // A CFG change and a reconnection restart the history too.
    let firsts = [
        (2, false),
        (8, true),
        (14, true),
        (21, true),
        (22, false),
        (102, true),
        (104, false),
    ];
    for (k, gap) in firsts {
        let l: Vec<_> = at(k).collect();
        assert_eq!(l.len(), 1, "one estimate at frame {k}");
        assert_eq!(l[0]["after_gap"], gap, "frame {k}: {}", l[0]);
    }
    // After the CFG change the stream is mapped by name: k = 21 needs k = 19..21 in the new order.
    assert_eq!(at(21).count(), 1);
    // The estimates are mlp-infer's on the same reports, bit for bit in f32 (the estimator's
    // type; serde_json's default float parser may miss the f64 printed by one f64 ulp, which the
    // f32 rounding removes).
    let f32_of = |l: &serde_json::Value, key: &str| l[key].as_f64().map(|v| v as f32);
    let want = offline(&model_bytes, 0..5);
    for (k, (d, w)) in (2..5).zip(want) {
        let l = at(k).next().expect("estimate");
        assert_eq!(f32_of(l, "delta_rad"), Some(d as f32), "δ at frame {k}");
        assert_eq!(f32_of(l, "omega_pu"), Some(w as f32), "ω at frame {k}");
    }
    // The recording: every frame that reached the STAT check (all but the late one), and the
    // stdout lines, read back with the mcap crate's reader.
    let rec = std::fs::read(dir.join("live.mcap")).expect("the recording is there");
    assert!(!dir.join("live.mcap.tmp").exists());
    let mut topics = std::collections::BTreeMap::<String, usize>::new();
    for m in mcap::MessageStream::new(&rec).expect("an MCAP file") {
        *topics
            .entry(m.expect("a message").channel.topic.clone())
            .or_default() += 1;
    }
    assert_eq!(topics.get("/phasors"), Some(&25), "{topics:?}");
    assert_eq!(topics.get("/estimate"), Some(&lines.len()), "{topics:?}");
    let after_change = offline(&model_bytes, 19..22);
    let l = at(21).next().expect("estimate");
    assert_eq!(f32_of(l, "delta_rad"), Some(after_change[0].0 as f32));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_cfg_that_does_not_cover_the_model_is_an_error_before_streaming() {
    let dir = std::env::temp_dir().join(format!("rotorgen-estimate-cover-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let (model, _) = thesis_model_in(&dir);
    let map = dir.join("map.toml");
    std::fs::write(
        &map,
        "nominal_voltage_v = 1000.0\nnominal_current_a = 100.0\n",
    )
    .expect("map");
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
    let addr = listener.local_addr().expect("addr");
    let server = std::thread::spawn(move || {
        let mut partial = stems();
        partial.pop();
        let (mut sock, _) = listener.accept().expect("connection");
        let mut framer = Framer::new();
        let c = cfg(&partial, 1);
        // The client gives up after the CFG-2: it never turns the stream on.
        let mut b = [0u8; 256];
        let _ = sock.set_read_timeout(Some(Duration::from_secs(5)));
        loop {
            let Ok(n) = sock.read(&mut b) else { return };
            if n == 0 {
                return;
            }
            framer.push(&b[..n]);
            while let Some(Framed::Frame(f)) = framer.next_frame() {
                if let Ok(Frame::Command(cmd)) = parse_frame(&f) {
                    assert_ne!(cmd.command, Command::TurnOn, "streaming started");
                    if cmd.command == Command::SendCfg2 {
                        sock.write_all(&c.encode().expect("cfg")).expect("send");
                    }
                }
            }
        }
    });
    let out = Process::new(env!("CARGO_BIN_EXE_rotorgen"))
        .args(["estimate", "--model"])
        .arg(&model)
        .args([
            "--connect",
            &addr.to_string(),
            "--idcode",
            &ID.to_string(),
            "--map",
        ])
        .arg(&map)
        .output()
        .expect("rotorgen runs");
    server.join().expect("server");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("no channel for the model's 'i4_c_mag_pu'"),
        "{stderr}"
    );
    assert!(out.stdout.is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}
