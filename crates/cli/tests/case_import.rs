//! `rotorgen case import`: a case written atomically, and nothing at `--out` on any error.

use std::path::Path;
use std::process::{Command, Output};

/// The psse crate's crafted case (a generator, its transformer, a line, a second generator).
const RAW: &str = include_str!("../../psse/tests/data/crafted.raw");

const DYR: &str = "\
1 'GENROU' 1 8.0 0.03 0.4 0.05 6.5 0.0 1.8 1.7 0.3 0.55 0.25 0.06 0.0 0.0 /
3 'GENCLS' 1 5.0 0.0 /
1 'HYGOV' 1 0.05 0.3 5.0 0.05 0.5 0.2 1.0 0.0 1.0 1.2 0.5 0.08 /
";

fn import(dir: &Path, extra: &[&str]) -> Output {
    std::fs::write(dir.join("x.raw"), RAW).expect("writes");
    std::fs::write(dir.join("x.dyr"), DYR).expect("writes");
    Command::new(env!("CARGO_BIN_EXE_rotorgen"))
        .current_dir(dir)
        .args(["case", "import", "x.raw", "x.dyr", "--out", "case.toml"])
        .args(extra)
        .output()
        .expect("the rotorgen binary runs")
}

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("rotorgen-import-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

#[test]
fn an_unsupported_model_is_an_error_and_leaves_nothing_at_out() {
    let dir = scratch("error");
    let out = import(&dir, &[]);
    assert!(!out.status.success());
    let msg = String::from_utf8_lossy(&out.stderr);
    assert!(
        msg.contains("x.dyr:3: HYGOV at bus 1 id '1' is not supported by the EMT engine"),
        "{msg}"
    );
    let left: Vec<_> = std::fs::read_dir(&dir)
        .expect("lists")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        !left.iter().any(|n| n.contains("case.toml")),
        "nothing at --out, no temp file: {left:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_dropped_model_is_listed_and_the_case_parses() {
    let dir = scratch("ok");
    let out = import(&dir, &["--drop", "HYGOV", "--name", "crafted"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.join("case.toml")).expect("written");
    assert!(text.contains("#   HYGOV at 1 (line 3)"), "{text}");
    let case = cases::Case::parse(&text, "case.toml").expect("parses");
    assert_eq!(case.case.name, "crafted");
    let _ = std::fs::remove_dir_all(&dir);
}
