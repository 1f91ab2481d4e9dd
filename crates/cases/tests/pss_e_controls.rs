//! The PSS/E control kinds `exdc2`, `sexs` (exciters), `tgov1` and `ieeeg1` (governors): they parse,
//! write back to an equal case, and bad values get an error naming the set, the key and the
//! line. Reference: the keys and ranges of docs/case-format.md, which follow the PSS/E Model
//! Library's constants (EXDC2, SEXS, TGOV1) and the DYR values of ANDES 2.0.0's
//! `kundur/kundur_full.dyr` (`EXDC2 0.02 20 0.02 1 1 5.2 -4.16 1 0.83 0.0754 1.246 0 0 0 1 1`,
//! `TGOV1 0.05 0.49 33 0.4 2.1 7 0`).

use cases::{Case, Exciter, Governor};

mod doc_example;

use doc_example::{edit, error, example, line_of};

const SCRX: &str = "kind = \"scrx\"
ta_s = 1.0
tb_s = 10.0
k_pu = 200.0
te_s = 0.05
e_min_pu = 0.0
e_max_pu = 5.0
bus_fed = true
";

const EXDC2: &str = "kind = \"exdc2\"
tr_s = 0.02
ka_pu = 20.0
ta_s = 0.02
tb_s = 1.0
tc_s = 1.0
vr_max_pu = 5.2
vr_min_pu = -4.16
ke_pu = 1.0
te_s = 0.83
kf_pu = 0.0754
tf1_s = 1.246
e1_pu = 0.0
se_e1_pu = 0.0
e2_pu = 1.0
se_e2_pu = 1.0
";

const SEXS: &str = "kind = \"sexs\"
ta_s = 1.0
tb_s = 10.0
k_pu = 100.0
te_s = 0.05
e_min_pu = 0.0
e_max_pu = 4.0
";

const TGOV1: &str = "
[governor.steam]
kind = \"tgov1\"
r_pu = 0.05
t1_s = 0.49
v_max_pu = 33.0
v_min_pu = 0.4
t2_s = 2.1
t3_s = 7.0
dt_pu = 0.0
";

const IEEEG1: &str = "
[governor.steam]
kind = \"ieeeg1\"
k_pu = 20.0
t1_s = 0.5
t2_s = 0.1
t3_s = 0.1
uo_pu_s = 0.5
uc_pu_s = -1.0
p_max_pu = 1.0
p_min_pu = 0.0
t4_s = 0.3
k1_pu = 0.3
k2_pu = 0.0
t5_s = 7.0
k3_pu = 0.0
k4_pu = 0.7
t6_s = 0.6
k5_pu = 0.0
k6_pu = 0.0
t7_s = 0.4
k7_pu = 0.0
k8_pu = 0.0
";

/// The documented example with `exciter` as its `[exciter.avr]` and a TGOV1 on G1.
fn with_controls(exciter: &str) -> String {
    let text = edit(&example(), SCRX, exciter);
    let text = edit(&text, "\n[[machine]]", &format!("{TGOV1}\n[[machine]]"));
    edit(
        &text,
        "exciter = \"avr\"\n",
        "exciter = \"avr\"\ngovernor = \"steam\"\n",
    )
}

#[test]
fn exdc2_sexs_and_tgov1_parse_and_round_trip() {
    for exciter in [EXDC2, SEXS] {
        let case = Case::parse(&with_controls(exciter), "my.toml").expect("parses");
        let again = Case::parse(&case.to_toml(), "again.toml").expect("its TOML parses");
        assert_eq!(case, again);
        match &case.exciter["avr"] {
            Exciter::Exdc2(x) => {
                assert_eq!((x.ka_pu, x.vr_min_pu, x.tf1_s), (20.0, -4.16, 1.246));
                assert_eq!((x.e2_pu, x.se_e2_pu), (1.0, 1.0));
            }
            Exciter::Sexs(x) => assert_eq!((x.ta_s, x.tb_s, x.k_pu), (1.0, 10.0, 100.0)),
            other => panic!("unexpected exciter {other:?}"),
        }
        let Governor::Tgov1(t) = &case.governor["steam"] else {
            panic!("a TGOV1");
        };
        assert_eq!((t.r_pu, t.v_max_pu, t.t3_s), (0.05, 33.0, 7.0));
    }
}

/// The error of `exciter` (and the TGOV1) with `from` replaced by `to`, and the line of the
/// key `at` in the edited text.
fn broken(exciter: &str, from: &str, to: &str, at: &str) -> (String, usize) {
    let text = edit(&with_controls(exciter), from, to);
    (error(&text), line_of(&text, at))
}

#[test]
fn bad_values_name_the_set_the_key_and_the_line() {
    for (exciter, from, to, at, says) in [
        (
            EXDC2,
            "ka_pu = 20.0",
            "ka_pu = -20.0",
            "ka_pu",
            "[exciter.avr] ka_pu must be positive, got -20",
        ),
        (
            EXDC2,
            "te_s = 0.83",
            "te_s = 0.0",
            "te_s",
            "[exciter.avr] te_s must be positive, got 0",
        ),
        (
            EXDC2,
            "tr_s = 0.02",
            "tr_s = -0.02",
            "tr_s",
            "[exciter.avr] tr_s must be zero or positive",
        ),
        (
            EXDC2,
            "vr_min_pu = -4.16",
            "vr_min_pu = 6.0",
            "vr_min_pu",
            "[exciter.avr]: vr_min_pu 6 must be below vr_max_pu 5.2",
        ),
        (
            EXDC2,
            "tb_s = 1.0",
            "tb_s = 0.0",
            "tc_s",
            "[exciter.avr]: tc_s = 1 needs tb_s > 0 (a lead without a lag)",
        ),
        (
            EXDC2,
            "e1_pu = 0.0\nse_e1_pu = 0.0",
            "e1_pu = 3.0\nse_e1_pu = 0.5",
            "se_e2_pu",
            "must be distinct with SE increasing with E",
        ),
        (
            SEXS,
            "k_pu = 100.0",
            "k_pu = 0.0",
            "k_pu",
            "[exciter.avr] k_pu must be positive, got 0",
        ),
        (
            SEXS,
            "e_min_pu = 0.0",
            "e_min_pu = 4.0",
            "e_min_pu",
            "[exciter.avr]: e_min_pu 4 must be below e_max_pu 4",
        ),
        (
            SEXS,
            "t3_s = 7.0",
            "t3_s = 0.0",
            "t3_s",
            "[governor.steam] t3_s must be positive, got 0",
        ),
        (
            SEXS,
            "r_pu = 0.05",
            "r_pu = -0.05",
            "r_pu = -",
            "[governor.steam] r_pu must be positive",
        ),
        (
            SEXS,
            "v_min_pu = 0.4",
            "v_min_pu = 40.0",
            "v_min_pu",
            "[governor.steam]: v_min_pu 40 must be below v_max_pu 33",
        ),
        (
            SEXS,
            "dt_pu = 0.0",
            "dt_pu = -1.0",
            "dt_pu",
            "[governor.steam] dt_pu must be zero or positive",
        ),
    ] {
        let (msg, line) = broken(exciter, from, to, at);
        assert!(msg.contains(says), "{to}: {msg}");
        assert!(msg.contains(&format!("line {line}:")), "{to}: {msg}");
    }
}

#[test]
fn ieeeg1_parses_round_trips_and_names_bad_values() {
    let text = edit(&with_controls(SEXS), TGOV1, IEEEG1);
    let case = Case::parse(&text, "my.toml").expect("parses");
    assert_eq!(
        case,
        Case::parse(&case.to_toml(), "again.toml").expect("its TOML parses")
    );
    let Governor::Ieeeg1(g) = &case.governor["steam"] else {
        panic!("an IEEEG1");
    };
    assert_eq!((g.k_pu, g.uc_pu_s, g.k4_pu, g.t7_s), (20.0, -1.0, 0.7, 0.4));
    for (from, to, at, says) in [
        (
            "uc_pu_s = -1.0",
            "uc_pu_s = 1.0",
            "uc_pu_s",
            "[governor.steam]: uc_pu_s must be negative, got 1",
        ),
        (
            "uo_pu_s = 0.5",
            "uo_pu_s = 0.0",
            "uo_pu_s",
            "[governor.steam] uo_pu_s must be positive, got 0",
        ),
        (
            "t1_s = 0.5",
            "t1_s = 0.0",
            "t2_s",
            "[governor.steam]: t2_s = 0.1 needs t1_s > 0",
        ),
        (
            "k4_pu = 0.7",
            "k4_pu = -0.7",
            "k4_pu",
            "[governor.steam] k4_pu must be zero or positive",
        ),
        (
            "p_min_pu = 0.0",
            "p_min_pu = 2.0",
            "p_min_pu",
            "[governor.steam]: p_min_pu 2 must be below p_max_pu 1",
        ),
    ] {
        let broken = edit(&text, from, to);
        let msg = error(&broken);
        assert!(msg.contains(says), "{to}: {msg}");
        assert!(
            msg.contains(&format!("line {}:", line_of(&broken, at))),
            "{to}: {msg}"
        );
    }
}

#[test]
fn unknown_missing_and_misspelt_keys_are_named() {
    // PSS/E's unused `Switch` constant has no key.
    let (msg, line) = broken(
        EXDC2,
        "tf1_s = 1.246",
        "tf1_s = 1.246\nswitch = 0",
        "switch",
    );
    assert!(
        msg.contains("unknown key 'switch' in [exciter.avr]") && msg.contains("'tf1_s'"),
        "{msg}"
    );
    assert!(msg.contains(&format!("line {line}:")), "{msg}");
    let text = edit(&with_controls(EXDC2), "kf_pu = 0.0754\n", "");
    assert!(
        error(&text).contains("missing key 'kf_pu' in [exciter.avr]"),
        "{}",
        error(&text)
    );
    let text = edit(&with_controls(SEXS), "kind = \"tgov1\"", "kind = \"tgov2\"");
    let msg = error(&text);
    assert!(msg.contains("tgov2") && msg.contains("tgov1"), "{msg}");
}
