//! Command-line syntax. Each subcommand's flags live next to its doc comment so `--help` is the
//! reference; `docs/` only explains concepts.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "rotorgen",
    version,
    about = "Simulate power-plant faults in EMT, measure them with a PMU and build rotor-angle datasets",
    long_about = None
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a grid of fault scenarios in parallel and stream the dataset to one MCAP file.
    Sweep(SweepArgs),
    /// Simulate one fault scenario and write its trajectories.
    Simulate(SimulateArgs),
    /// Find the critical clearing time of one condition by bisection.
    Cct(CctArgs),
    /// List the built-in cases or print one as an editable TOML case file.
    #[command(subcommand)]
    Case(CaseCommand),
    /// Join the shards of a sweep (`sweep --shard K/N`) into the file one run would have written.
    Merge(MergeArgs),
    /// Run the IEEE C37.118.1 test signals through a phasor estimator and report compliance.
    PmuCompliance(PmuComplianceArgs),
    /// Estimate rotor angle and speed live from a PMU's IEEE C37.118.2 stream (JSON lines).
    Estimate(EstimateArgs),
}

/// The scenario a run simulates; shared by `simulate` and `cct`.
#[derive(Debug, Args)]
pub struct ScenarioArgs {
    /// A built-in case name (see `rotorgen case list`) or a TOML case file.
    #[arg(long, default_value = "mis-reduced")]
    pub case: String,
    /// Generation level, as named by the case (e.g. 100, 90, 80, 70 for mis-reduced).
    #[arg(long)]
    pub level: Option<String>,
    /// Topology variant, as named by the case (e.g. base).
    #[arg(long)]
    pub topology: Option<String>,
    /// Fault type.
    #[arg(long, value_parser = ["3ph", "1ph", "none"], default_value = "3ph")]
    pub fault: String,
    /// Fault place, as named by the case (e.g. 1 or 2 for mis-reduced).
    #[arg(long)]
    pub place: Option<String>,
    /// How the fault is cleared.
    #[arg(long, value_parser = ["self", "trip", "reclose"], default_value = "self")]
    pub clearing: String,
    /// Simulation step in seconds.
    #[arg(long = "step", default_value_t = 50e-6)]
    pub step_s: f64,
    /// End of the run in seconds.
    #[arg(long = "t-end", default_value_t = 1.5)]
    pub t_end_s: f64,
}

#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Fault duration (the clearing time) in seconds; the fault starts at 0.1 s.
    #[arg(
        long = "duration",
        default_value_t = 0.1,
        allow_negative_numbers = true
    )]
    pub duration_s: f64,
    /// Write trajectories: .csv, .cfg (COMTRADE) or .mcap, chosen by the extension.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print a one-line JSON summary on stdout.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct CctArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Shortest fault duration tried, s (the sweep's `cct_search.min_s`).
    #[arg(long = "min", default_value_t = 0.02)]
    pub min_s: f64,
    /// Longest fault duration tried, s (the sweep's `cct_search.max_s`).
    #[arg(long = "max", default_value_t = 0.60)]
    pub max_s: f64,
    /// Resolution of the search, s (the sweep's `cct_search.tolerance_s`).
    #[arg(long = "tolerance", default_value_t = 0.001)]
    pub tolerance_s: f64,
    /// Print `{"cct_s": …, "unstable_s": …, "status": …, "simulations": …}` on stdout.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Subcommand)]
pub enum CaseCommand {
    /// List the built-in cases.
    List,
    /// Print a built-in case as TOML (redirect it to a file to edit it).
    Show {
        /// The case name.
        name: String,
    },
    /// Import a PSS/E case (RAW v32-v34 + DYR) into a case file; every value says where it came
    /// from and every default is marked (docs/case-format.md, "Importing PSS/E files").
    Import(ImportArgs),
}

#[derive(Debug, Args)]
pub struct ImportArgs {
    /// The power-flow RAW file.
    pub raw: PathBuf,
    /// The dynamic data DYR file.
    pub dyr: PathBuf,
    /// The case file to write (nothing is written on any error).
    #[arg(long)]
    pub out: PathBuf,
    /// DYR models to leave out, e.g. EXDC2,TGOV1 (listed in the file's header).
    #[arg(long, value_delimiter = ',')]
    pub drop: Vec<String>,
    /// Machines of the plant, e.g. G1,G2 (default: the first in-service generator).
    #[arg(long, value_delimiter = ',')]
    pub plant: Vec<String>,
    /// The PMU's voltage bus (default: the HV side of the plant's step-up transformer).
    #[arg(long)]
    pub pmu_bus: Option<String>,
    /// The case name (default: the RAW file's stem).
    #[arg(long)]
    pub name: Option<String>,
}

#[derive(Debug, Args)]
pub struct SweepArgs {
    /// A TOML sweep file; without it, the thesis grid on mis-reduced (2880 scenarios).
    #[arg(long)]
    pub grid: Option<PathBuf>,
    /// Output MCAP file.
    #[arg(long, default_value = "dataset.mcap")]
    pub out: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Print the plan (conditions, CCTs, clearing times, counts) and run nothing else.
    #[arg(long)]
    pub dry_run: bool,
    /// Finish an interrupted sweep into the same output file.
    #[arg(long)]
    pub resume: bool,
    /// Run only the K-th of N disjoint parts, written as K/N (1-based).
    #[arg(long)]
    pub shard: Option<String>,
    /// Run every scenario from t = 0 instead of forking a condition's scenarios from one
    /// fault-on run (the same file, slower: for benchmarks and for checking the forks).
    #[arg(long)]
    pub no_fork: bool,
}

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The shard files, in any order.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// The merged MCAP file.
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Debug, Args)]
pub struct PmuComplianceArgs {
    /// Performance class whose limits apply.
    #[arg(long, value_parser = ["P", "M"], default_value = "P")]
    pub class: String,
    /// The estimator under test.
    #[arg(long, value_parser = ["dft", "dft-tracking", "p-class", "m-class"], default_value = "p-class")]
    pub estimator: String,
    /// Sampling rate of the test signals in Hz (the EMT step of 50 µs is 20 kHz).
    #[arg(long = "fs", default_value_t = 20_000.0)]
    pub fs_hz: f64,
    /// Nominal frequency in Hz.
    #[arg(long = "f0", default_value_t = 60.0)]
    pub f0_hz: f64,
}

/// `rotorgen estimate`: a C37.118.2 client over TCP. It sends turn off, send CFG-2, turn on;
/// maps the CFG-2's channels to the model's report layout by name; and writes one JSON line per
/// estimate on stdout (`valid: false` lines for frames whose STAT says their data are invalid or
/// unsynchronised). Faults of the stream are reported on stderr and counted in a final summary;
/// a closed or silent connection is retried with back-off.
#[derive(Debug, Args)]
pub struct EstimateArgs {
    /// The exported model (`rotorest.export`, docs/model-format.md).
    #[arg(long)]
    pub model: PathBuf,
    /// The PMU or PDC, HOST:PORT.
    #[arg(long)]
    pub connect: String,
    /// The stream's IDCODE (the commands' destination; its CFG-2 must carry it).
    #[arg(long)]
    pub idcode: u16,
    /// A TOML file: `nominal_voltage_v` and `nominal_current_a` (the per-unit bases: rated
    /// phase-to-ground RMS voltage, base RMS current), and `[channels]` renaming the stream's
    /// channels to the model's (`"VA" = "v_a"` gives `v_a_mag_pu`, `v_a_ang_rad`).
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// Also write the received phasors (`/phasors`: each data frame's report, in the model's
    /// units) and the estimates (`/estimate`: the stdout lines) as JSON messages to this MCAP
    /// file, time-stamped from SOC/FRACSEC; written as `F.tmp` and renamed when finished.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Stop after this many data frames (0: run until Ctrl-C).
    #[arg(long, default_value_t = 0)]
    pub max_frames: u64,
    /// Give up after this many failed connection attempts in a row (0: never).
    #[arg(long, default_value_t = 0)]
    pub give_up_after: u32,
    /// Seconds without a byte before the connection counts as stalled and is made again.
    #[arg(long = "stall-timeout", default_value_t = 5.0)]
    pub stall_timeout_s: f64,
    /// Longest wait between reconnection attempts, seconds (the back-off doubles from 0.1 s).
    #[arg(long = "max-backoff", default_value_t = 5.0)]
    pub max_backoff_s: f64,
}
