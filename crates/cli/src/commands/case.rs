//! `rotorgen case list|show|import`: the built-in cases as editable TOML, and PSS/E files
//! imported into a case file.

use std::io::Write;
use std::process::ExitCode;

use anyhow::Context;

use crate::cli::{CaseCommand, ImportArgs};

pub fn run(command: CaseCommand) -> anyhow::Result<ExitCode> {
    let mut out = std::io::stdout().lock();
    match command {
        CaseCommand::List => {
            for name in cases::builtin::names() {
                let case = cases::builtin::case(name)?;
                let about = case.case.description.as_deref().unwrap_or("");
                // The first line of the description is the summary.
                let summary = about.lines().next().unwrap_or("");
                writeln!(out, "{name:<16} {summary}")?;
            }
        }
        CaseCommand::Show { name } => {
            // Validate the name through the same path as every other command, so the error
            // lists the valid names.
            cases::builtin::case(&name)?;
            let text = cases::builtin::source(&name)
                .with_context(|| format!("built-in case '{name}' has no source"))?;
            out.write_all(text.as_bytes())?;
        }
        CaseCommand::Import(args) => import(&args)?,
    }
    out.flush()?;
    Ok(ExitCode::SUCCESS)
}

/// Reads both files, imports them (validated by `cases::Case::parse`) and writes the case
/// atomically: a temporary file beside `--out`, then a rename, so nothing is at `--out` on any
/// error.
fn import(args: &ImportArgs) -> anyhow::Result<()> {
    let read = |p: &std::path::Path| {
        std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))
    };
    let raw_name = args.raw.display().to_string();
    let dyr_name = args.dyr.display().to_string();
    let drop: Vec<String> = args
        .drop
        .iter()
        .map(|d| d.trim().to_ascii_uppercase())
        .collect();
    let raw = psse::raw::parse(&read(&args.raw)?, &raw_name)?;
    let dyr = psse::dyr::parse(&read(&args.dyr)?, &dyr_name, &drop)?;
    let options = psse::import::Options {
        name: args.name.clone(),
        plant: args.plant.clone(),
        pmu_bus: args.pmu_bus.clone(),
        dropped_models: drop,
    };
    let text = psse::import::import(&raw, &dyr, &options)?;
    let dir = args
        .out
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    let file = args
        .out
        .file_name()
        .with_context(|| format!("--out {} names no file", args.out.display()))?;
    let tmp = dir.join(format!(".{}.tmp", file.to_string_lossy()));
    std::fs::write(&tmp, text.as_bytes())
        .with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, &args.out).with_context(|| {
        let _ = std::fs::remove_file(&tmp);
        format!("cannot move {} to {}", tmp.display(), args.out.display())
    })?;
    eprintln!("wrote {}", args.out.display());
    Ok(())
}
