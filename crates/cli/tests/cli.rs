//! The `rotorgen` binary as a user meets it: exit codes, messages, and output that other tools
//! can read back.

use std::process::{Command, Output};

fn rotorgen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rotorgen"))
        .args(args)
        .output()
        .expect("the rotorgen binary runs")
}

fn stdout(out: &Output) -> String {
    String::from_utf8(out.stdout.clone()).expect("utf-8 stdout")
}

fn stderr(out: &Output) -> String {
    String::from_utf8(out.stderr.clone()).expect("utf-8 stderr")
}

#[test]
fn help_lists_every_command() {
    let out = rotorgen(&["--help"]);
    assert!(out.status.success());
    for command in [
        "sweep",
        "simulate",
        "cct",
        "case",
        "merge",
        "pmu-compliance",
        "estimate",
    ] {
        assert!(
            stdout(&out).contains(command),
            "--help does not mention {command}"
        );
        let sub = rotorgen(&[command, "--help"]);
        assert!(sub.status.success(), "`rotorgen {command} --help` failed");
    }
}

#[test]
fn case_list_names_both_thesis_systems() {
    let out = rotorgen(&["case", "list"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let listing = stdout(&out);
    assert!(listing.contains("kundur-omib") && listing.contains("mis-reduced"));
}

#[test]
fn case_show_prints_a_file_that_parses_back_to_the_same_case() {
    for name in ["kundur-omib", "mis-reduced", "kundur-two-area"] {
        let out = rotorgen(&["case", "show", name]);
        assert!(out.status.success(), "{}", stderr(&out));
        let shown = cases::Case::parse(&stdout(&out), "shown.toml").expect("shown case parses");
        assert_eq!(shown, cases::builtin::case(name).expect("built-in parses"));
    }
}

#[test]
fn unknown_case_is_an_error_that_lists_the_valid_ones() {
    let out = rotorgen(&["case", "show", "ieee-39"]);
    assert!(!out.status.success());
    let msg = stderr(&out);
    assert!(
        msg.contains("ieee-39") && msg.contains("kundur-omib, mis-reduced"),
        "{msg}"
    );
}

#[test]
fn pmu_compliance_of_the_reference_p_class_estimator_passes_and_says_so() {
    // C37.118.1 Annex C's P-class filter is the standard's own reference design: every P-class
    // line must pass (the pmu crate's tests check the figures; here, the command's contract).
    let out = rotorgen(&["pmu-compliance", "--class", "P", "--estimator", "p-class"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let table = stdout(&out);
    assert!(
        table.contains("ALL PASS") && table.contains("TVE"),
        "{table}"
    );
}

#[test]
fn plain_dft_fails_off_nominal_tve_and_the_exit_code_says_so() {
    // Without frequency tracking a one-cycle DFT leaks at 58-62 Hz: TVE well above 1 %.
    let out = rotorgen(&["pmu-compliance", "--class", "P", "--estimator", "dft"]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let table = stdout(&out);
    let tve_line = table
        .lines()
        .find(|l| l.starts_with("frequency range") && l.contains("TVE"))
        .expect("a frequency-range TVE line");
    assert!(tve_line.trim_end().ends_with("FAIL"), "{tve_line}");
}
