//! `rotorgen case import`: a case written atomically, and nothing at `--out` on any error.

use std::path::Path;
use std::process::{Command, Output};

const RAW: &str = "\
0, 100.0, 33, 0, 1, 50.0 / crafted
TITLE ONE
TITLE TWO
1,'GEN', 20.0, 3, 1, 1, 1, 1.0, 0.0
2,'HV', 230.0, 1, 1, 1, 1, 1.0, 0.0
3,'GRID', 230.0, 2, 1, 1, 1, 1.0, 0.0
0 / END OF BUS DATA
2,'1',1,1,1, 300.0, 50.0, 0.0, 0.0, 0.0, 0.0, 1, 1
0 / END OF LOAD DATA
0 / END OF FIXED SHUNT DATA
1,'1', 500.0, 0.0, 900.0, -900.0, 1.02, 0, 900.0, 0.0, 0.25, 0.0, 0.0, 1.0, 1
3,'1', 200.0, 0.0, 900.0, -900.0, 1.0, 0, 900.0, 0.0, 0.25, 0.0, 0.0, 1.0, 1
0 / END OF GENERATOR DATA
2, 3,'1', 0.005, 0.05, 0.08
0 / END OF BRANCH DATA
1, 2, 0,'1',1,1,1, 0.0, 0.0, 2,'T1', 1
0.001, 0.012, 100.0
1.0, 0.0, 0.0
1.0, 0.0
0 / END OF TRANSFORMER DATA
Q
";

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
