//! One function per subcommand. A command returns the process exit code it wants; errors carry
//! their context up to `main`, which prints them.

use std::process::ExitCode;

use crate::cli::{Cli, Command};

mod case;
mod cct;
mod estimate;
mod pmu_compliance;
mod simulate;
mod sweep;

pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Sweep(args) => sweep::run(args),
        Command::Simulate(args) => simulate::run(args),
        Command::Cct(args) => cct::run(args),
        Command::Case(command) => case::run(command),
        Command::Merge(args) => sweep::merge(args),
        Command::PmuCompliance(args) => pmu_compliance::run(args),
        Command::Estimate(args) => estimate::run(args),
    }
}
