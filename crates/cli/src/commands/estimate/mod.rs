//! `rotorgen estimate`: a C37.118.2 client that feeds a live PMU stream to `mlp-infer` and
//! writes each estimate as a JSON line on stdout.
//!
//! Faults of the stream are counted and reported on stderr, never turned into a valid-looking
//! estimate: a lost or late frame, a CRC error, bytes that are not a frame, a STAT word saying the
//! data are invalid or the clock unsynchronised, a configuration change, a closed or silent
//! connection. After any of them the estimator's history restarts (its lagged inputs would mix
//! reports across the hole) and the first estimate after it says `after_gap`. A dropped
//! connection is retried with back-off, and each new connection reads CFG-2 again. With
//! `--record`, the reports and estimates also go to an MCAP file (`record`).

mod mapping;
mod record;
mod session;

use std::io::Write;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::{Context, anyhow};
use mlp_infer::{BoundedNets, Estimator};

use crate::cli::EstimateArgs;
use mapping::MapFile;
use session::{End, Session};

/// The estimator's capacity: the Python binding's (`crates/py/src/mlp.rs`), so any model
/// `rotorest.export` writes for the experiments loads, and gives the binding's bits.
pub type Core = Estimator<f32, BoundedNets<f32, 8192, 128, 8, 4>, 16>;

/// What went wrong with the stream, and how often: the summary printed at the end.
#[derive(Debug, Default, Clone, serde::Serialize)]
pub struct Counts {
    pub connections: u64,
    pub failed_connects: u64,
    pub disconnects: u64,
    pub stalls: u64,
    pub data_frames: u64,
    pub estimates: u64,
    pub warmup_frames: u64,
    /// Gaps in the time stamps (one or more frames lost) and the frames they miss.
    pub gaps: u64,
    pub frames_missing: u64,
    /// Frames time-stamped at or before the last one (late, duplicated or out of order).
    pub late_frames: u64,
    pub crc_errors: u64,
    /// Stretches of bytes that were not a frame (bad SYNC, impossible FRAMESIZE).
    pub resyncs: u64,
    pub malformed_frames: u64,
    pub foreign_idcode: u64,
    /// Data frames whose layout is not the CFG-2's (CFG-2 is then asked for again).
    pub cfg_mismatches: u64,
    /// A CFG-2 different from the one in use, mid-stream.
    pub cfg_changes: u64,
    pub stat_invalid: u64,
    pub stat_sync_lost: u64,
    pub stat_cfg_change_announced: u64,
    pub bad_time: u64,
    pub nonfinite_reports: u64,
}

pub fn run(args: EstimateArgs) -> anyhow::Result<ExitCode> {
    let model = std::fs::read(&args.model)
        .with_context(|| format!("reading the model '{}'", args.model.display()))?;
    let map = MapFile::load(args.map.as_deref())?;
    let mut est = Core::new_boxed();
    est.load(&model)
        .map_err(|e| anyhow!("loading the model '{}': {e}", args.model.display()))?;
    let model_channels: Vec<String> = est.report_layout().iter().map(String::from).collect();
    let mut recorder = match &args.record {
        Some(path) => Some(record::Recorder::create(path)?),
        None => None,
    };
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    // A second handler (another command in the same process) cannot exist; ignore the error.
    let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));

    let mut counts = Counts::default();
    let mut session = Session {
        args: &args,
        model: &model,
        model_channels: &model_channels,
        map: &map,
        est: &mut est,
        counts: &mut counts,
        stop: &stop,
        first: true,
        recorder: recorder.as_mut(),
        record_failed: false,
    };
    let result = run_sessions(&mut session);
    let record_failed = session.record_failed;
    print_summary(&counts);
    let code = result?;
    match recorder {
        Some(r) if !record_failed => {
            let path = r.finish()?;
            warn(format_args!("recorded to '{}'", path.display()));
        }
        Some(_) => {
            warn(format_args!(
                "the recording failed; its .tmp file is incomplete"
            ));
            return Ok(ExitCode::FAILURE);
        }
        None => {}
    }
    Ok(code)
}

/// Connects, streams, and reconnects with back-off until stopped, done, or given up.
fn run_sessions(s: &mut Session<'_>) -> anyhow::Result<ExitCode> {
    let mut backoff = Duration::from_millis(100);
    let max_backoff = Duration::from_secs_f64(s.args.max_backoff_s.max(0.1));
    let mut failed_in_a_row = 0u32;
    loop {
        match s.stream_once() {
            Ok(End::Done) => return Ok(ExitCode::SUCCESS),
            Ok(End::Closed(why)) => {
                failed_in_a_row = 0;
                backoff = Duration::from_millis(100);
                warn(format_args!("{why}; reconnecting"));
            }
            Err(session::Failure::Fatal(e)) => return Err(e),
            Err(session::Failure::Retry(e)) => {
                failed_in_a_row += 1;
                s.counts.failed_connects += 1;
                warn(format_args!(
                    "{e:#} (attempt {failed_in_a_row}); retrying in {:.1} s",
                    backoff.as_secs_f64()
                ));
                if s.args.give_up_after > 0 && failed_in_a_row >= s.args.give_up_after {
                    warn(format_args!(
                        "giving up after {failed_in_a_row} failed attempts"
                    ));
                    return Ok(ExitCode::FAILURE);
                }
            }
        }
        if sleep_unless_stopped(backoff, s.stop) {
            return Ok(ExitCode::SUCCESS);
        }
        backoff = (backoff * 2).min(max_backoff);
    }
}

/// Sleeps `d` in small steps; true if a stop was asked meanwhile.
fn sleep_unless_stopped(d: Duration, stop: &AtomicBool) -> bool {
    let step = Duration::from_millis(20);
    let mut left = d;
    while !left.is_zero() {
        if stop.load(Ordering::SeqCst) {
            return true;
        }
        let t = left.min(step);
        std::thread::sleep(t);
        left -= t;
    }
    stop.load(Ordering::SeqCst)
}

pub(crate) fn warn(msg: std::fmt::Arguments<'_>) {
    eprintln!("rotorgen estimate: {msg}");
}

fn print_summary(c: &Counts) {
    let line = serde_json::json!({ "summary": c });
    eprintln!("rotorgen estimate: {line}");
    let _ = std::io::stdout().flush();
}
