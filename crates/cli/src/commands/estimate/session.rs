//! One connection to the PMU: commands, CFG-2, then data frames until the stream ends.

use std::io::{ErrorKind, Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, anyhow};
use c37118::{Command, CommandFrame, Config, ConfigKind, Frame, FrameError, Framed, Framer};

use super::mapping::{MapFile, StreamMap};
use super::record::{Recorder, time_ns};
use super::{Core, Counts, warn};
use crate::cli::EstimateArgs;

/// How a connection ended without an error of ours.
pub enum End {
    /// Stopped (Ctrl-C or `--max-frames`).
    Done,
    /// The peer closed it, or went silent: reconnect.
    Closed(String),
}

pub enum Failure {
    /// Worth retrying (no connection, no CFG-2 in time, a CFG the model cannot use after a change).
    Retry(anyhow::Error),
    /// Bad input that retrying cannot fix, found before streaming started.
    Fatal(anyhow::Error),
}

pub struct Session<'a> {
    pub args: &'a EstimateArgs,
    pub model: &'a [u8],
    pub model_channels: &'a [String],
    pub map: &'a MapFile,
    pub est: &'a mut Core,
    pub counts: &'a mut Counts,
    pub stop: &'a AtomicBool,
    /// No stream has started yet: a CFG-2 the model cannot use is then fatal.
    pub first: bool,
    pub recorder: Option<&'a mut Recorder>,
    /// A write to the recording failed: it stopped, and is left incomplete.
    pub record_failed: bool,
}

/// The state of a stream while it runs.
struct Stream {
    cfg: Config,
    map: StreamMap,
    period_s: f64,
    last_time_s: Option<f64>,
    /// The history restarted after a fault: the next estimate says `after_gap`.
    after_gap: bool,
    report: Vec<f32>,
    announced: bool,
}

fn command(sock: &mut TcpStream, idcode: u16, cmd: Command) -> anyhow::Result<()> {
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    let soc = u32::try_from(now.as_secs()).unwrap_or(u32::MAX);
    let frame = CommandFrame::new(idcode, cmd, soc, 0).encode()?;
    sock.write_all(&frame)
        .with_context(|| format!("sending {cmd:?}"))
}

impl Session<'_> {
    fn connect(&mut self) -> Result<TcpStream, Failure> {
        let retry = |e: anyhow::Error| Failure::Retry(e);
        let addr = self
            .args
            .connect
            .to_socket_addrs()
            .with_context(|| format!("resolving '{}'", self.args.connect))
            .map_err(Failure::Fatal)?
            .next()
            .ok_or_else(|| {
                Failure::Fatal(anyhow!("'{}' resolves to nothing", self.args.connect))
            })?;
        let sock = TcpStream::connect_timeout(&addr, Duration::from_secs(3))
            .with_context(|| format!("connecting to {addr}"))
            .map_err(retry)?;
        sock.set_nodelay(true).ok();
        sock.set_read_timeout(Some(Duration::from_millis(100)))
            .context("setting a read timeout")
            .map_err(retry)?;
        self.counts.connections += 1;
        Ok(sock)
    }

    /// Reads frames until a CFG-2 from our IDCODE arrives (data frames before it are dropped).
    /// Asks again every second: a PMU may lose a command that arrived in one read with the one
    /// before it (pyPMU's does).
    fn read_cfg2(&mut self, sock: &mut TcpStream, framer: &mut Framer) -> Result<Config, Failure> {
        let deadline = Instant::now() + Duration::from_secs_f64(self.args.stall_timeout_s);
        let mut asked = Instant::now();
        let mut buf = [0u8; 4096];
        loop {
            if asked.elapsed() > Duration::from_secs(1) {
                command(sock, self.args.idcode, Command::SendCfg2).map_err(Failure::Retry)?;
                asked = Instant::now();
            }
            while let Some(item) = framer.next_frame() {
                let Framed::Frame(bytes) = item else { continue };
                match c37118::parse_frame(&bytes) {
                    Ok(Frame::Config(cfg)) if cfg.kind == ConfigKind::Cfg2 => {
                        if cfg.prefix.idcode != self.args.idcode {
                            let e = anyhow!(
                                "the PMU answered with the CFG-2 of IDCODE {}, not {}",
                                cfg.prefix.idcode,
                                self.args.idcode
                            );
                            return Err(if self.first {
                                Failure::Fatal(e)
                            } else {
                                Failure::Retry(e)
                            });
                        }
                        return Ok(cfg);
                    }
                    Err(e @ FrameError::Unsupported { .. }) => {
                        return Err(Failure::Retry(anyhow!("{e}")));
                    }
                    _ => {}
                }
            }
            if Instant::now() > deadline {
                return Err(Failure::Retry(anyhow!(
                    "no CFG-2 within {} s of asking",
                    self.args.stall_timeout_s
                )));
            }
            match sock.read(&mut buf) {
                Ok(0) => {
                    return Err(Failure::Retry(anyhow!(
                        "the PMU closed the connection before its CFG-2"
                    )));
                }
                Ok(n) => framer.push(&buf[..n]),
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
                Err(e) => return Err(Failure::Retry(anyhow!("reading: {e}"))),
            }
        }
    }

    /// Maps `cfg` to the model and loads the model for that stream (its history starts empty).
    fn start(&mut self, cfg: Config) -> anyhow::Result<Stream> {
        let map = StreamMap::new(&cfg, self.map, self.model_channels)?;
        self.est
            .load_for_stream(self.model, map.names.iter().map(String::as_str))
            .map_err(|e| anyhow!("loading the model for the stream: {e}"))?;
        let period_s = cfg
            .period_s()
            .ok_or_else(|| anyhow!("the CFG-2's DATA_RATE is zero"))?;
        Ok(Stream {
            cfg,
            map,
            period_s,
            last_time_s: None,
            after_gap: false,
            report: Vec::new(),
            announced: false,
        })
    }

    /// One connection: turn off, ask CFG-2, map it, turn on, stream.
    pub fn stream_once(&mut self) -> Result<End, Failure> {
        let mut sock = self.connect()?;
        let id = self.args.idcode;
        let mut framer = Framer::new();
        command(&mut sock, id, Command::TurnOff).map_err(Failure::Retry)?;
        // Apart, so that a PMU reading one frame per read sees both.
        std::thread::sleep(Duration::from_millis(50));
        command(&mut sock, id, Command::SendCfg2).map_err(Failure::Retry)?;
        let cfg = self.read_cfg2(&mut sock, &mut framer)?;
        let mut stream = match self.start(cfg) {
            Ok(s) => s,
            Err(e) if self.first => return Err(Failure::Fatal(e)),
            Err(e) => return Err(Failure::Retry(e)),
        };
        // A new connection after another: reports were lost in between.
        stream.after_gap = !self.first;
        self.first = false;
        command(&mut sock, id, Command::TurnOn).map_err(Failure::Retry)?;
        let end = self.pump(&mut sock, &mut framer, &mut stream);
        // Best effort: the peer may be gone already.
        let _ = command(&mut sock, id, Command::TurnOff);
        end
    }

    fn pump(
        &mut self,
        sock: &mut TcpStream,
        framer: &mut Framer,
        st: &mut Stream,
    ) -> Result<End, Failure> {
        let mut buf = [0u8; 8192];
        let mut last_byte = Instant::now();
        let stall = Duration::from_secs_f64(self.args.stall_timeout_s);
        let mut out = std::io::stdout().lock();
        loop {
            if self.stop.load(Ordering::SeqCst) || self.frames_done() {
                return Ok(End::Done);
            }
            match sock.read(&mut buf) {
                Ok(0) => {
                    self.counts.disconnects += 1;
                    return Ok(End::Closed("the PMU closed the connection".into()));
                }
                Ok(n) => {
                    last_byte = Instant::now();
                    framer.push(&buf[..n]);
                }
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                    if last_byte.elapsed() > stall {
                        self.counts.stalls += 1;
                        return Ok(End::Closed(format!(
                            "no byte for {} s",
                            self.args.stall_timeout_s
                        )));
                    }
                }
                Err(e) => {
                    self.counts.disconnects += 1;
                    return Ok(End::Closed(format!("reading failed: {e}")));
                }
            }
            while let Some(item) = framer.next_frame() {
                match self.on_item(item, sock, st, &mut out) {
                    Ok(()) => {}
                    Err(e) if e.is::<StdoutFailed>() => return Err(Failure::Fatal(e)),
                    Err(e) => return Err(Failure::Retry(e)),
                }
                if self.frames_done() {
                    return Ok(End::Done);
                }
            }
        }
    }

    fn frames_done(&self) -> bool {
        self.args.max_frames > 0 && self.counts.data_frames >= self.args.max_frames
    }

    /// Restarts the estimator's history after a fault; the next estimate says `after_gap`.
    fn hole(&mut self, st: &mut Stream) {
        self.est.reset();
        st.after_gap = true;
    }

    fn on_item(
        &mut self,
        item: Framed,
        sock: &mut TcpStream,
        st: &mut Stream,
        out: &mut impl Write,
    ) -> anyhow::Result<()> {
        let bytes = match item {
            Framed::Frame(b) => b,
            Framed::Dropped { bytes, error } => {
                match error {
                    FrameError::Crc { .. } => self.counts.crc_errors += 1,
                    _ => self.counts.resyncs += 1,
                }
                warn(format_args!("dropped {bytes} bytes: {error}"));
                return Ok(());
            }
        };
        let raw = match c37118::parse_frame(&bytes) {
            Ok(Frame::Data(raw)) => raw,
            Ok(Frame::Config(cfg)) if cfg.kind == ConfigKind::Cfg2 => return self.on_cfg(cfg, st),
            Ok(_) => return Ok(()),
            Err(e) => {
                self.counts.malformed_frames += 1;
                warn(format_args!("frame skipped: {e}"));
                return Ok(());
            }
        };
        if raw.prefix.idcode != st.cfg.prefix.idcode {
            self.counts.foreign_idcode += 1;
            warn(format_args!(
                "data frame of IDCODE {} skipped",
                raw.prefix.idcode
            ));
            return Ok(());
        }
        self.counts.data_frames += 1;
        let data = match st.cfg.decode_data(&raw) {
            Ok(d) => d,
            Err(e) => {
                self.counts.cfg_mismatches += 1;
                warn(format_args!("{e}; asking for CFG-2 again"));
                self.hole(st);
                command(sock, self.args.idcode, Command::SendCfg2)?;
                return Ok(());
            }
        };
        self.on_data(st, &data, out)
    }

    /// A CFG-2 mid-stream: the same one again changes nothing; another is mapped anew (a CFG
    /// the model cannot use ends the connection, to be retried).
    fn on_cfg(&mut self, cfg: Config, st: &mut Stream) -> anyhow::Result<()> {
        let same = cfg.pmus == st.cfg.pmus
            && cfg.time_base == st.cfg.time_base
            && cfg.data_rate == st.cfg.data_rate;
        if same || cfg.prefix.idcode != self.args.idcode {
            return Ok(());
        }
        self.counts.cfg_changes += 1;
        warn(format_args!(
            "the CFG-2 changed mid-stream; mapping it again"
        ));
        *st = self.start(cfg).context("the new CFG-2")?;
        st.after_gap = true;
        Ok(())
    }
}

impl Session<'_> {
    /// One data frame that matches the CFG-2: its time against the last, its STAT words, then
    /// the estimator. Writes one JSON line unless the estimator is still warming up.
    fn on_data(
        &mut self,
        st: &mut Stream,
        d: &c37118::DataFrame,
        out: &mut impl Write,
    ) -> anyhow::Result<()> {
        let Some(t) = d.prefix.time_s(st.cfg.time_base) else {
            self.counts.bad_time += 1;
            warn(format_args!(
                "data frame with FRACSEC {} not below TIME_BASE {}: skipped",
                d.prefix.fraction(),
                st.cfg.time_base
            ));
            self.hole(st);
            return Ok(());
        };
        if let Some(last) = st.last_time_s {
            let steps = (t - last) / st.period_s;
            if steps < 0.5 {
                self.counts.late_frames += 1;
                warn(format_args!(
                    "frame at {t:.6} s is not after the last one ({last:.6} s): skipped"
                ));
                return Ok(());
            }
            if steps > 1.5 {
                let missing = (steps.round() as u64).saturating_sub(1).max(1);
                self.counts.gaps += 1;
                self.counts.frames_missing += missing;
                warn(format_args!(
                    "{missing} frame(s) missing before {t:.6} s; the history restarts"
                ));
                self.hole(st);
            }
        }
        st.last_time_s = Some(t);
        let announced = d.pmus.iter().any(|p| p.stat.config_change());
        if announced && !st.announced {
            self.counts.stat_cfg_change_announced += 1;
            warn(format_args!("STAT announces a configuration change"));
        }
        st.announced = announced;
        let (soc, frac) = (d.prefix.soc, d.prefix.fraction());
        let t_ns = time_ns(soc, frac, st.cfg.time_base);
        st.map.report(d, &mut st.report);
        if let Some(r) = self.recorder.as_deref_mut() {
            let stat: Vec<u16> = d.pmus.iter().map(|p| p.stat.0).collect();
            let result = r.phasors(t_ns, soc, frac, &stat, &st.map.names, &st.report);
            self.recorded(result);
        }
        let invalid = if d.pmus.iter().any(|p| p.stat.data_error() != 0) {
            self.counts.stat_invalid += 1;
            Some("stat_data_invalid")
        } else if d.pmus.iter().any(|p| p.stat.sync_lost()) {
            self.counts.stat_sync_lost += 1;
            Some("stat_sync_lost")
        } else {
            None
        };
        if let Some(reason) = invalid {
            warn(format_args!(
                "frame at {t:.6} s: {reason}; no estimate, the history restarts"
            ));
            self.hole(st);
            return self.emit(out, t_ns, &invalid_line(t, soc, frac, reason));
        }
        match self.est.push(&st.report) {
            Ok(None) => {
                self.counts.warmup_frames += 1;
                Ok(())
            }
            Ok(Some(e)) => {
                self.counts.estimates += 1;
                let after_gap = e.after_gap || st.after_gap;
                st.after_gap = false;
                let f = |v: Option<f32>| v.map(f64::from);
                let line = serde_json::json!({
                    "time_s": t, "soc": soc, "fracsec": frac, "valid": true, "after_gap": after_gap,
                    "delta_rad": f(e.delta_rad), "omega_pu": f(e.omega_pu),
                    "delta_next_rad": f(e.delta_next_rad), "omega_next_pu": f(e.omega_next_pu),
                    "sin_cos_norm": f(e.sin_cos_norm),
                });
                self.emit(out, t_ns, &line)
            }
            Err(e) => {
                self.counts.nonfinite_reports += 1;
                warn(format_args!("frame at {t:.6} s: {e}; no estimate"));
                st.after_gap = true;
                self.emit(out, t_ns, &invalid_line(t, soc, frac, "nonfinite_input"))
            }
        }
    }
}

impl Session<'_> {
    /// One stdout line, and the same in the recording.
    fn emit(
        &mut self,
        out: &mut impl Write,
        t_ns: u64,
        line: &serde_json::Value,
    ) -> anyhow::Result<()> {
        if let Some(r) = self.recorder.as_deref_mut() {
            let result = r.estimate(t_ns, line);
            self.recorded(result);
        }
        write_line(out, line)
    }

    /// A failed write stops the recording (the stream goes on) and leaves it incomplete.
    fn recorded(&mut self, result: anyhow::Result<()>) {
        if let Err(e) = result {
            warn(format_args!("{e:#}; recording stopped"));
            self.recorder = None;
            self.record_failed = true;
        }
    }
}

fn invalid_line(t: f64, soc: u32, frac: u32, reason: &str) -> serde_json::Value {
    serde_json::json!({
        "time_s": t, "soc": soc, "fracsec": frac, "valid": false, "reason": reason,
        "delta_rad": null, "omega_pu": null,
    })
}

/// Stdout is gone (a closed pipe): nothing can read the estimates, so the run ends.
#[derive(Debug, thiserror::Error)]
#[error("writing to stdout: {0}")]
struct StdoutFailed(std::io::Error);

/// One line, flushed at once: a relay reads estimates as they come.
fn write_line(out: &mut impl Write, v: &serde_json::Value) -> anyhow::Result<()> {
    writeln!(out, "{v}")
        .and_then(|()| out.flush())
        .map_err(|e| StdoutFailed(e).into())
}
