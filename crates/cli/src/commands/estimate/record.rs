//! `--record F.mcap`: the received phasors (the report each data frame gave, in the model's units)
//! and the estimates (the stdout lines) as JSON messages in one MCAP file, time-stamped from
//! SOC/FRACSEC. The file is written as `F.mcap.tmp` and renamed only once it is finished, so a
//! run that dies leaves no file that looks complete.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use anyhow::Context;
use mcap::records::MessageHeader;

pub const PHASORS_TOPIC: &str = "/phasors";
pub const ESTIMATE_TOPIC: &str = "/estimate";

pub struct Recorder {
    writer: mcap::Writer<BufWriter<File>>,
    tmp: PathBuf,
    path: PathBuf,
    phasors: u16,
    estimates: u16,
    sequence: u32,
}

impl Recorder {
    pub fn create(path: &Path) -> anyhow::Result<Recorder> {
        let mut name = path
            .file_name()
            .map(|n| n.to_os_string())
            .unwrap_or_default();
        name.push(".tmp");
        let tmp = path.with_file_name(name);
        let file = File::create(&tmp).with_context(|| format!("creating '{}'", tmp.display()))?;
        let what = || format!("writing '{}'", tmp.display());
        let mut writer = mcap::WriteOptions::new()
            .profile("rotorest-live")
            .create(BufWriter::new(file))
            .with_context(what)?;
        let meta = BTreeMap::new();
        let phasors = writer
            .add_channel(0, PHASORS_TOPIC, "json", &meta)
            .with_context(what)?;
        let estimates = writer
            .add_channel(0, ESTIMATE_TOPIC, "json", &meta)
            .with_context(what)?;
        Ok(Recorder {
            writer,
            tmp,
            path: path.to_path_buf(),
            phasors,
            estimates,
            sequence: 0,
        })
    }

    fn write(
        &mut self,
        channel_id: u16,
        time_ns: u64,
        v: &serde_json::Value,
    ) -> anyhow::Result<()> {
        let header = MessageHeader {
            channel_id,
            sequence: self.sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        self.sequence = self.sequence.wrapping_add(1);
        let bytes = serde_json::to_vec(v)?;
        self.writer
            .write_to_known_channel(&header, &bytes)
            .with_context(|| format!("writing '{}'", self.tmp.display()))
    }

    /// One data frame's report: its time, STAT words, and each channel's value by name.
    pub fn phasors(
        &mut self,
        time_ns: u64,
        soc: u32,
        fracsec: u32,
        stat: &[u16],
        names: &[String],
        values: &[f32],
    ) -> anyhow::Result<()> {
        let channels: serde_json::Map<String, serde_json::Value> = names
            .iter()
            .zip(values)
            .map(|(n, v)| (n.clone(), serde_json::json!(f64::from(*v))))
            .collect();
        let v = serde_json::json!({ "soc": soc, "fracsec": fracsec, "stat": stat, "channels": channels });
        self.write(self.phasors, time_ns, &v)
    }

    /// One stdout line.
    pub fn estimate(&mut self, time_ns: u64, line: &serde_json::Value) -> anyhow::Result<()> {
        self.write(self.estimates, time_ns, line)
    }

    /// Finishes the file and gives it its name.
    pub fn finish(mut self) -> anyhow::Result<PathBuf> {
        let what = format!("finishing '{}'", self.tmp.display());
        self.writer.finish().context(what.clone())?;
        let file = self
            .writer
            .into_inner()
            .into_inner()
            .map_err(|e| e.into_error())
            .context(what.clone())?;
        file.sync_all().context(what)?;
        std::fs::rename(&self.tmp, &self.path).with_context(|| {
            format!(
                "renaming '{}' to '{}'",
                self.tmp.display(),
                self.path.display()
            )
        })?;
        Ok(self.path)
    }
}

/// SOC + fraction / TIME_BASE in nanoseconds (exact for any TIME_BASE dividing 10⁹).
pub fn time_ns(soc: u32, fraction: u32, time_base: u32) -> u64 {
    u64::from(soc) * 1_000_000_000
        + u64::from(fraction) * 1_000_000_000 / u64::from(time_base.max(1))
}
