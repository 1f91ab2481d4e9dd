//! A positive-sequence phasor load flow of the built-in cases, used to (1) check that their
//! data reproduce the published steady states and (2) make the first estimates of the
//! calibration knobs of `mis-reduced` (docs/test-systems.md). It is an estimate, not the
//! simulator: the EMT engine's own steady state is checked by
//! `crates/study/tests/thesis_cases.rs`.
//!
//! The solver is verified against Kundur's Example 13.1/13.2 (a textbook value, not our
//! code) and against emt-core's Newton-Raphson (`emt_core::loadflow`) on the same network for
//! every built-in case, level and topology, then applied to `mis-reduced` against Tables 5.9
//! and 5.10 of the thesis.

// Helpers outside #[test] functions: a failed unwrap is a failed test; index loops mirror the
// matrix algebra.
#![allow(clippy::unwrap_used, clippy::needless_range_loop)]

use std::f64::consts::PI;
use std::ops::{Add, Div, Mul, Neg, Sub};

use cases::{BusType, Case, LoadModel, builtin};
use emt_core::loadflow;

#[derive(Debug, Clone, Copy, PartialEq)]
struct C {
    re: f64,
    im: f64,
}

const fn c(re: f64, im: f64) -> C {
    C { re, im }
}

impl C {
    fn polar(r: f64, deg: f64) -> C {
        let t = deg.to_radians();
        c(r * t.cos(), r * t.sin())
    }
    fn conj(self) -> C {
        c(self.re, -self.im)
    }
    fn abs(self) -> f64 {
        self.re.hypot(self.im)
    }
    fn arg_deg(self) -> f64 {
        self.im.atan2(self.re).to_degrees()
    }
}
impl Add for C {
    type Output = C;
    fn add(self, o: C) -> C {
        c(self.re + o.re, self.im + o.im)
    }
}
impl Sub for C {
    type Output = C;
    fn sub(self, o: C) -> C {
        c(self.re - o.re, self.im - o.im)
    }
}
impl Mul for C {
    type Output = C;
    fn mul(self, o: C) -> C {
        c(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }
}
impl Div for C {
    type Output = C;
    fn div(self, o: C) -> C {
        let d = o.re * o.re + o.im * o.im;
        c(
            (self.re * o.re + self.im * o.im) / d,
            (self.im * o.re - self.re * o.im) / d,
        )
    }
}
impl Neg for C {
    type Output = C;
    fn neg(self) -> C {
        c(-self.re, -self.im)
    }
}
impl Mul<f64> for C {
    type Output = C;
    fn mul(self, k: f64) -> C {
        c(self.re * k, self.im * k)
    }
}

/// Solved operating point, everything in pu on the system base.
struct Solution {
    names: Vec<String>,
    v: Vec<C>,
    /// Net injection of every bus (generation less constant-power loads).
    s_inj: Vec<C>,
    /// Shunt admittance of the impedance loads at each bus.
    y_load: Vec<C>,
}

impl Solution {
    fn bus(&self, name: &str) -> usize {
        self.names.iter().position(|n| n == name).unwrap()
    }
}

/// The case's positive-sequence network at one level and topology, pu on the system base.
struct PhasorNetwork {
    names: Vec<String>,
    /// Bus admittance matrix: lines, transformers (with their clock-hour shift) and the
    /// impedance loads.
    y: Vec<Vec<C>>,
    /// Shunt admittance of the impedance loads at each bus (also inside `y`).
    y_load: Vec<C>,
    /// Specified net injection: the level's machine powers less the constant-power loads.
    s_spec: Vec<C>,
}

/// Lines and transformers, with the topology's impedance scaling, into the bus admittance
/// matrix.
fn branch_admittance(case: &Case, topology: &str, idx: &impl Fn(&str) -> usize) -> Vec<Vec<C>> {
    let s_base = case.case.s_base_mva;
    let topo = case.topology(topology).unwrap();
    let n = case.bus.len();
    let mut y = vec![vec![c(0.0, 0.0); n]; n];
    for line in &case.line {
        let k = topo.z_scale.get(&line.name).copied().unwrap_or(1.0);
        let ys = c(1.0, 0.0) / (c(line.r_pu, line.x_pu) * k);
        let (i, j) = (idx(&line.from_bus), idx(&line.to_bus));
        let half = c(0.0, line.b_pu / 2.0);
        y[i][i] = y[i][i] + ys + half;
        y[j][j] = y[j][j] + ys + half;
        y[i][j] = y[i][j] - ys;
        y[j][i] = y[j][i] - ys;
    }
    for t in &case.transformer {
        let k = topo.z_scale.get(&t.name).copied().unwrap_or(1.0);
        let z_sys = c(t.r_pu.unwrap_or(0.0), t.x_pu) * (s_base / t.s_mva) * k;
        let ys = c(1.0, 0.0) / z_sys;
        // The LV side lags by clock x 30°: V_lv = V_hv·e^{-jφ} through an ideal shifter.
        let shift = C::polar(1.0, t.vector_group.lv_lag_deg());
        let (h, l) = (idx(&t.hv_bus), idx(&t.lv_bus));
        y[h][h] = y[h][h] + ys;
        y[l][l] = y[l][l] + ys;
        y[h][l] = y[h][l] - ys * shift;
        y[l][h] = y[l][h] - ys * shift.conj();
    }
    y
}

/// The level's loads (impedance loads as shunt admittances, the rest as constant power) and
/// machine powers: `(y_load, s_spec)`.
fn loads_and_generation(
    case: &Case,
    level: &str,
    idx: &impl Fn(&str) -> usize,
) -> (Vec<C>, Vec<C>) {
    let s_base = case.case.s_base_mva;
    let level = case.level(level).unwrap();
    let n = case.bus.len();
    let mut y_load = vec![c(0.0, 0.0); n];
    let mut s_spec = vec![c(0.0, 0.0); n];
    for load in &case.load {
        let i = idx(&load.bus);
        let p = level
            .load_p_mw
            .get(&load.name)
            .copied()
            .unwrap_or(load.p_mw)
            / s_base;
        let q = level
            .load_q_mvar
            .get(&load.name)
            .copied()
            .unwrap_or(load.q_mvar)
            / s_base;
        match load.model() {
            LoadModel::Impedance => {
                // p_mw, q_mvar are drawn at the rated voltage (series reactance included).
                let v_rated_pu = load.v_ll_kv.unwrap_or(case.bus[i].v_ll_kv) / case.bus[i].v_ll_kv;
                y_load[i] = y_load[i] + c(p, -q) * (1.0 / (v_rated_pu * v_rated_pu));
            }
            LoadModel::Power => s_spec[i] = s_spec[i] - c(p, q),
        }
    }
    for m in &case.machine {
        if let Some(p) = level.p_mw.get(&m.name) {
            s_spec[idx(&m.bus)] = s_spec[idx(&m.bus)] + c(p / s_base, 0.0);
        }
    }
    (y_load, s_spec)
}

fn phasor_network(case: &Case, level: &str, topology: &str) -> PhasorNetwork {
    let names: Vec<String> = case.bus.iter().map(|b| b.name.clone()).collect();
    let idx = |name: &str| names.iter().position(|b| b == name).unwrap();
    let mut y = branch_admittance(case, topology, &idx);
    let (y_load, s_spec) = loads_and_generation(case, level, &idx);
    for (i, yl) in y_load.iter().enumerate() {
        y[i][i] = y[i][i] + *yl;
    }
    PhasorNetwork {
        names,
        y,
        y_load,
        s_spec,
    }
}

/// Complex power injected at bus `i` by the voltages `vm∠va`: `V_i·conj(Σ_j Y_ij·V_j)`.
fn injection(y: &[Vec<C>], vm: &[f64], va: &[f64], i: usize) -> C {
    let vi = C::polar(vm[i], va[i].to_degrees());
    let mut current = c(0.0, 0.0);
    for j in 0..vm.len() {
        current = current + y[i][j] * C::polar(vm[j], va[j].to_degrees());
    }
    vi * current.conj()
}

/// Newton-Raphson on the polar mismatch equations with a finite-difference Jacobian: small
/// systems only, but independent of everything else in the repository. Starts from the
/// case's voltages (1 pu, 0° where not given); converged when every mismatch is below
/// 1e-10 pu.
fn solve(case: &Case, level: &str, topology: &str) -> Solution {
    let net = phasor_network(case, level, topology);
    let n = case.bus.len();
    let mut vm: Vec<f64> = case.bus.iter().map(|b| b.v_pu.unwrap_or(1.0)).collect();
    let mut va: Vec<f64> = case
        .bus
        .iter()
        .map(|b| b.angle_deg.unwrap_or(0.0).to_radians())
        .collect();
    let theta_vars: Vec<usize> = (0..n)
        .filter(|&i| case.bus[i].bus_type != BusType::Slack)
        .collect();
    let v_vars: Vec<usize> = (0..n)
        .filter(|&i| case.bus[i].bus_type == BusType::Pq)
        .collect();
    let mismatch = |vm: &[f64], va: &[f64]| -> Vec<f64> {
        let p = theta_vars
            .iter()
            .map(|&i| injection(&net.y, vm, va, i).re - net.s_spec[i].re);
        let q = v_vars
            .iter()
            .map(|&i| injection(&net.y, vm, va, i).im - net.s_spec[i].im);
        p.chain(q).collect()
    };
    let unknowns = theta_vars.len() + v_vars.len();
    for _ in 0..30 {
        let f = mismatch(&vm, &va);
        if f.iter().all(|x| x.abs() < 1e-10) {
            let v = (0..n)
                .map(|i| C::polar(vm[i], va[i].to_degrees()))
                .collect();
            let s_inj = (0..n).map(|i| injection(&net.y, &vm, &va, i)).collect();
            return Solution {
                names: net.names,
                v,
                s_inj,
                y_load: net.y_load,
            };
        }
        let mut jac = vec![vec![0.0; unknowns + 1]; unknowns];
        let h = 1e-7;
        for k in 0..unknowns {
            let (mut vm2, mut va2) = (vm.clone(), va.clone());
            if k < theta_vars.len() {
                va2[theta_vars[k]] += h;
            } else {
                vm2[v_vars[k - theta_vars.len()]] += h;
            }
            let f2 = mismatch(&vm2, &va2);
            for r in 0..unknowns {
                jac[r][k] = (f2[r] - f[r]) / h;
            }
        }
        for r in 0..unknowns {
            jac[r][unknowns] = -f[r];
        }
        let dx = gauss(jac);
        for k in 0..unknowns {
            if k < theta_vars.len() {
                va[theta_vars[k]] += dx[k];
            } else {
                vm[v_vars[k - theta_vars.len()]] += dx[k];
            }
        }
    }
    panic!("load flow did not converge");
}

fn gauss(mut a: Vec<Vec<f64>>) -> Vec<f64> {
    let n = a.len();
    for col in 0..n {
        let pivot = (col..n)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap();
        a.swap(col, pivot);
        for row in col + 1..n {
            let k = a[row][col] / a[col][col];
            for j in col..=n {
                a[row][j] -= k * a[col][j];
            }
        }
    }
    let mut x = vec![0.0; n];
    for row in (0..n).rev() {
        let s: f64 = (row + 1..n).map(|j| a[row][j] * x[j]).sum();
        x[row] = (a[row][n] - s) / a[row][row];
    }
    x
}

/// Machine output on the system base and its q-axis EMF angle (the rotor angle) in degrees.
fn machine_state(case: &Case, sol: &Solution, machine: &str) -> (C, f64) {
    let m = case.machine(machine).unwrap();
    let data = case.machine_data_of(m).unwrap();
    let i = sol.bus(&m.bus);
    let on_bus = case.machine.iter().filter(|o| o.bus == m.bus).count() as f64;
    // The impedance loads are inside the admittance matrix: the injection is the generation.
    let s_sys = sol.s_inj[i] * (1.0 / on_bus);
    let current_machine_pu = (s_sys / sol.v[i]).conj() * (case.case.s_base_mva / data.s_mva);
    let e_q = sol.v[i] + c(data.ra_pu, data.xq_pu) * current_machine_pu;
    (s_sys, e_q.arg_deg())
}

/// Power arriving at `at_bus` through a line (into the bus), pu on the system base.
fn line_flow_into(case: &Case, sol: &Solution, line: &str, at_bus: &str) -> C {
    let l = case.line.iter().find(|l| l.name == line).unwrap();
    let (here, there) = if l.to_bus == at_bus {
        (&l.to_bus, &l.from_bus)
    } else {
        (&l.from_bus, &l.to_bus)
    };
    let (vh, vt) = (sol.v[sol.bus(here)], sol.v[sol.bus(there)]);
    let ys = c(1.0, 0.0) / c(l.r_pu, l.x_pu);
    let leaving = ys * (vh - vt) + c(0.0, l.b_pu / 2.0) * vh;
    -(vh * leaving.conj())
}

#[test]
fn mis_reduced_line_flows_at_bus_2048_are_near_fig_5_6() {
    // Fig. 5.6 of the thesis shows 375.6 MW and 354.1 MW on the two lines at BUS 2048 (729.7 MW
    // together); our topology puts TL1 and TL2 there. Tolerance 5 % on the sum: the figure's
    // operating point is not stated, and the split between the lines follows their impedances.
    let case = builtin::case("mis-reduced").unwrap();
    let sol = solve(&case, "100", "base");
    let tl1 = line_flow_into(&case, &sol, "TL1", "B2048") * case.case.s_base_mva;
    let tl2 = line_flow_into(&case, &sol, "TL2", "B2048") * case.case.s_base_mva;
    let tl3 = line_flow_into(&case, &sol, "TL3", "B2989") * case.case.s_base_mva;
    println!(
        "at BUS 2048: TL1 {:.1} MW {:.1} Mvar, TL2 {:.1} MW {:.1} Mvar (Fig. 5.6: 375.6 / 203.2 and 354.1 / -50.9); at BUS 2989: TL3 {:.1} MW",
        tl1.re, tl1.im, tl2.re, tl2.im, tl3.re
    );
    assert!((tl1.re + tl2.re - 729.7).abs() < 0.05 * 729.7);
}

#[test]
fn kundur_example_13_2_operating_point_is_reproduced() {
    // Kundur, Power System Stability and Control, Examples 13.1-13.2: P = 0.9, Et = 1.0 and
    // EB = 0.90081 give Q = 0.436 pu, Et at 28.34° and E' = 1.1626 at 41.77° (X'd = 0.3)
    // relative to EB. Our YNd1 transformer puts the machine side 30° behind: subtract 30°.
    // Tolerance: the book rounds to 3-4 digits.
    let mut case = builtin::case("kundur-omib").unwrap();
    case.level[0].p_mw.insert("G".into(), 0.9 * 2220.0);
    let sol = solve(&case, "1100", "base");
    let (s, _) = machine_state(&case, &sol, "G");
    let vt = sol.v[sol.bus("GEN")];
    assert!((s.re - 0.9).abs() < 1e-9);
    assert!((s.im - 0.436).abs() < 2e-3, "Q = {}", s.im);
    assert!(
        (vt.arg_deg() - (28.34 - 30.0)).abs() < 0.02,
        "angle Et = {}",
        vt.arg_deg()
    );
    let e_prime = vt + c(0.0, 0.3) * (s / vt).conj();
    assert!(
        (e_prime.abs() - 1.1626).abs() < 1e-3,
        "|E'| = {}",
        e_prime.abs()
    );
    assert!(
        (e_prime.arg_deg() - (41.77 - 30.0)).abs() < 0.02,
        "angle E' = {}",
        e_prime.arg_deg()
    );
}

#[test]
fn kundur_levels_have_a_load_flow_and_the_1100_mw_level_holds_its_equal_area_cct() {
    // Classical model, equal-area criterion (Kundur §13.1): fault at the HT end of L2, L2
    // tripped. The thesis reports 0.292 s for its (unstated) level with the detailed model and
    // AVR; the classical estimate at 1100 MW lies below it, at 0.2703 s. Regression band
    // ±2 ms around that value: the estimate is a closed form of the load flow (no time
    // step), so it moves only when the case data or the formula change; 2 ms is about what a
    // 1.5 % change of the unit's power would move it by (tc ∝ Pm^-1/2 at fixed angles).
    let case = builtin::case("kundur-omib").unwrap();
    for level in &case.level {
        let sol = solve(&case, &level.name, "base");
        let (s, delta) = machine_state(&case, &sol, "G");
        println!(
            "kundur {:>5} MW: Q = {:.3} pu, delta = {:.2} deg",
            level.name, s.im, delta
        );
    }
    let sol = solve(&case, "1100", "base");
    let (s, _) = machine_state(&case, &sol, "G");
    let vt = sol.v[sol.bus("GEN")];
    let e_prime = vt + c(0.0, 0.3) * (s / vt).conj();
    let eb = sol.v[sol.bus("INF")].abs();
    let pm = s.re;
    let x_pre = 0.3 + 0.15 + 0.5 * 0.93 / 1.43;
    let x_post = 0.3 + 0.15 + 0.5;
    let (p_pre, p_post) = (e_prime.abs() * eb / x_pre, e_prime.abs() * eb / x_post);
    let d0 = (pm / p_pre).asin();
    let dmax = std::f64::consts::PI - (pm / p_post).asin();
    let dc = ((pm * (dmax - d0) + p_post * dmax.cos()) / p_post).acos();
    let tc = (4.0 * 3.5 * (dc - d0) / (2.0 * std::f64::consts::PI * 60.0 * pm)).sqrt();
    println!("kundur 1100 MW classical EAC CCT = {tc:.5} s (thesis 0.292 s)");
    assert!((tc - 0.2703).abs() < 0.002, "{tc}");
}

#[test]
fn mis_reduced_reproduces_tables_5_9_and_5_10() {
    // Del Angel (2007) Table 5.9 (generation, local load) and Table 5.10 (U1 rotor angle).
    // Tolerances: SM1 within 20 MW (0.1 %, the spread of Table 5.9's own balance over the
    // levels); local load within 0.5 MW (its printed precision is 0.1 MW); the rotor angle within
    // 1°, the tolerance, here with the phasor model and the q-axis EMF angle.
    let case = builtin::case("mis-reduced").unwrap();
    let s_base = case.case.s_base_mva;
    for level in &case.level {
        let sol = solve(&case, &level.name, "base");
        let (s_sm1, _) = machine_state(&case, &sol, "SM1");
        let (s_u1, delta_u1) = machine_state(&case, &sol, "U1");
        let (s_sm2, _) = machine_state(&case, &sol, "SM2");
        let b2003 = sol.bus("B2003");
        let load_mw = sol.v[b2003].abs().powi(2) * sol.y_load[b2003].re * s_base;
        let u1_pu = 1.0 / case.machine_data["mis-unit"].s_mva;
        println!(
            "level {:>3}: SM1 {:.1} MW (table {:.1}), SM2 {:.1}, U1 {:.2} MW {:.2} Mvar \
             ({:.3} pu), delta U1 {:.2} deg (table {:.2}), local load {:.2} MW (table {:.1}), \
             V2000 {:.4}, V2003 {:.4}, V2989 angle {:.2}",
            level.name,
            s_sm1.re * s_base,
            level.expected_p_mw["SM1"],
            s_sm2.re * s_base,
            s_u1.re * s_base,
            s_u1.im * s_base,
            s_u1.abs() * s_base * u1_pu,
            delta_u1,
            level.expected_delta_deg["U1"],
            load_mw,
            level.expected_load_p_mw["LocalLoad"],
            sol.v[sol.bus("B2000")].abs(),
            sol.v[b2003].abs(),
            sol.v[sol.bus("B2989")].arg_deg(),
        );
        assert!((s_sm1.re * s_base - level.expected_p_mw["SM1"]).abs() < 20.0);
        assert!((load_mw - level.expected_load_p_mw["LocalLoad"]).abs() < 0.5);
        assert!((delta_u1 - level.expected_delta_deg["U1"]).abs() < 1.0);
    }
}

/// Steady gate opening of the non-elastic hydro turbine (Kundur §9.1.3, eqs. 9.21-9.23 with the
/// no-load flow of the IEEE 1992 working-group model): Pm = At·h·(q − q_nl), q = g·√h,
/// h = h0 − fp·q², At = 1/(g_rated − q_nl), Pm in pu of the turbine rating.
fn steady_gate(h: &cases::Hydro, pm_pu: f64) -> f64 {
    let at = 1.0 / (h.gate_rated_pu - h.flow_no_load_pu);
    let power = |g: f64| {
        let head = h.head_initial_pu / (1.0 + h.head_loss_pu * g * g);
        at * head * (g * head.sqrt() - h.flow_no_load_pu)
    };
    let (mut lo, mut hi) = (h.flow_no_load_pu, 2.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if power(mid) < pm_pu {
            lo = mid
        } else {
            hi = mid
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn mis_reduced_governors_start_inside_their_gate_limits() {
    // Table 5.5 gives Gmax = 0.8945 < rated gate 1.0; the machine bases are chosen so that
    // every governed machine's initial gate lies in [Gmin, Gmax] at every level, and the plant
    // units' gate at 100 % lands just under Gmax (the reading that Gmax is that initial gate).
    let case = builtin::case("mis-reduced").unwrap();
    let s_base = case.case.s_base_mva;
    for level in &case.level {
        let sol = solve(&case, &level.name, "base");
        for m in &case.machine {
            let Some(gov) = &m.governor else { continue };
            let cases::Governor::Hydro(h) = &case.governor[gov] else {
                panic!("mis-reduced's governors are hydro governors");
            };
            let data = case.machine_data_of(m).unwrap();
            let (s, _) = machine_state(&case, &sol, &m.name);
            let i_pu = s.abs() / sol.v[sol.bus(&m.bus)].abs() * s_base / data.s_mva;
            let pm_mw = s.re * s_base + data.ra_pu * i_pu * i_pu * data.s_mva;
            let gate = steady_gate(h, pm_mw / h.p_rated_mw.unwrap_or(data.s_mva));
            println!(
                "level {:>3} {:>3}: Pm {:.1} MW, gate {:.4}",
                level.name, m.name, pm_mw, gate
            );
            assert!(
                gate > h.gate_min_pu && gate < h.gate_max_pu,
                "{} at {}: {gate}",
                m.name,
                level.name
            );
            if m.name == "U1" && level.name == "100" {
                assert!(h.gate_max_pu - gate < 0.005, "{gate}");
            }
        }
    }
}

#[test]
fn mis_reduced_equal_area_cct_of_the_base_case_holds_below_the_thesis_value() {
    // Equal-area criterion (Kundur §13.1.3) for a bolted self-clearing fault at BUS 2000: the
    // plant's electrical power is zero during the fault and the network is unchanged after it,
    // so cos δc = (π − 2δ0)·sin δ0 − cos δ0 and tc = sqrt(4H(δc − δ0)/(ω0·Pm)). Classical units
    // (E' behind X'd) against BUS 2048 as an infinite bus; Pmax = P0 / sin δ0. The thesis's
    // detailed model with its fast exciter gives 0.30 s (Table 5.11); the classical estimate,
    // without AVR and governor support, lies a little below it: 0.2532 s at the 210 MVA unit
    // base of docs/test-systems.md, whose EMT bisection gave 0.305 s (fault removed at the
    // instant; 0.299 s at current zero, the default now). Regression band ±2 ms
    // around that value, for the reason given in the Kundur test above.
    let case = builtin::case("mis-reduced").unwrap();
    let sol = solve(&case, "100", "base");
    let data = &case.machine_data["mis-unit"];
    let (s, _) = machine_state(&case, &sol, "U1");
    let vt = sol.v[sol.bus("U1")];
    let i_machine = (s / vt).conj() * (case.case.s_base_mva / data.s_mva);
    let e_prime = vt + c(0.0, data.xd_p_pu) * i_machine;
    let d0 = (e_prime.arg_deg() - sol.v[sol.bus("B2048")].arg_deg() + 30.0).to_radians();
    let pm = s.re * case.case.s_base_mva / data.s_mva;
    let dc = ((std::f64::consts::PI - 2.0 * d0) * d0.sin() - d0.cos()).acos();
    let tc = (4.0 * data.h_s * (dc - d0) / (2.0 * std::f64::consts::PI * 60.0 * pm)).sqrt();
    println!(
        "mis-reduced 100 % base place 1 self-clearing: delta0 {:.1} deg, classical EAC CCT {tc:.5} s",
        d0.to_degrees()
    );
    assert!((tc - 0.2532).abs() < 0.002, "{tc}");
}

#[test]
fn mis_reduced_load_flow_converges_for_every_level_and_topology() {
    // The −5 % / +10 % variants of TL1 and TL2 move U1's angle by a fraction of a degree: they
    // change the operating point, not its character. Convergence of Newton's method to 1e-10 pu
    // is the check; the printout shows the spread.
    let case = builtin::case("mis-reduced").unwrap();
    for level in &case.level {
        for topology in &case.topology {
            let sol = solve(&case, &level.name, &topology.name);
            let (_, delta) = machine_state(&case, &sol, "U1");
            println!(
                "level {:>3} topology {:>6}: delta U1 {delta:.2} deg",
                level.name, topology.name
            );
            assert!(delta.is_finite());
        }
    }
}

/// The same network as emt-core's load-flow input: lines and transformers as π branches
/// (the transformer's clock-hour lag as the phase shift of its HV `from` end, MATPOWER's
/// convention), the impedance loads as bus shunts, the constant-power loads and the level's
/// machine powers as the buses' specified powers.
fn emt_core_case(case: &Case, level: &str, topology: &str) -> loadflow::LoadFlowCase {
    let s_base = case.case.s_base_mva;
    let lvl = case.level(level).unwrap();
    let topo = case.topology(topology).unwrap();
    let idx = |name: &str| case.bus.iter().position(|b| b.name == name).unwrap();
    let mut p_gen = vec![0.0; case.bus.len()];
    for m in &case.machine {
        if let Some(p) = lvl.p_mw.get(&m.name) {
            p_gen[idx(&m.bus)] += p / s_base;
        }
    }
    let mut buses: Vec<loadflow::Bus> = case
        .bus
        .iter()
        .zip(&p_gen)
        .map(|(b, &p)| {
            let v_pu = b.v_pu.unwrap_or(1.0);
            let kind = match b.bus_type {
                BusType::Slack => loadflow::BusKind::Slack {
                    v_pu,
                    angle_rad: b.angle_deg.unwrap_or(0.0).to_radians(),
                },
                BusType::Pv => loadflow::BusKind::Pv { p_gen_pu: p, v_pu },
                BusType::Pq => loadflow::BusKind::Pq,
            };
            let mut bus = loadflow::Bus::new(&b.name, kind);
            if b.bus_type == BusType::Pq {
                // A machine at a PQ bus is a negative load.
                bus.p_load_pu = -p;
            }
            bus
        })
        .collect();
    let (y_load, s_spec) = loads_and_generation(case, level, &idx);
    for (k, bus) in buses.iter_mut().enumerate() {
        bus.g_shunt_pu = y_load[k].re;
        bus.b_shunt_pu = y_load[k].im;
        // The constant-power loads: what `loads_and_generation` took off the generation.
        let power_load = c(p_gen[k], 0.0) - s_spec[k];
        bus.p_load_pu += power_load.re;
        bus.q_load_pu += power_load.im;
    }
    let z_scale = |name: &str| topo.z_scale.get(name).copied().unwrap_or(1.0);
    let lines = case.line.iter().map(|l| {
        let k = z_scale(&l.name);
        loadflow::Branch::line(
            &l.name,
            idx(&l.from_bus),
            idx(&l.to_bus),
            l.r_pu * k,
            l.x_pu * k,
            l.b_pu,
        )
    });
    let transformers = case.transformer.iter().map(|t| {
        let k = z_scale(&t.name) * s_base / t.s_mva;
        loadflow::Branch {
            name: t.name.clone(),
            from: idx(&t.hv_bus),
            to: idx(&t.lv_bus),
            r_pu: t.r_pu.unwrap_or(0.0) * k,
            x_pu: t.x_pu * k,
            b_pu: 0.0,
            tap: 1.0,
            shift_rad: t.vector_group.lv_lag_deg().to_radians(),
        }
    });
    loadflow::LoadFlowCase {
        s_base_mva: s_base,
        buses,
        branches: lines.chain(transformers).collect(),
    }
}

#[test]
fn load_flow_matches_emt_core_newton_raphson_for_every_case_level_and_topology() {
    // Two Newton-Raphson solvers on the same network: this file's (finite-difference
    // Jacobian, its own elimination) and emt-core's (analytic Jacobian, faer LU), each
    // stopped once every mismatch is below 1e-10 pu. Each solution is then within
    // ‖J⁻¹‖·1e-10 of the exact one, and ‖J⁻¹‖ (the driving-point impedances, a few pu at
    // most here) keeps the voltages within 1e-9 pu and 1e-9 rad of each other. The
    // specified injections agree to 2e-10 pu by the stopping rule; the free ones (the
    // slack's, the PV buses' Q) follow from the voltages, and 1e-9 pu covers them (seen:
    // at most 6e-12 pu, 3e-12 rad and 1e-10 pu over every case, level and topology).
    const V_TOL_PU: f64 = 1e-9;
    const ANGLE_TOL_RAD: f64 = 1e-9;
    const S_TOL_PU: f64 = 1e-9;
    let mut compared = 0;
    for name in builtin::names() {
        let case = builtin::case(name).unwrap();
        for level in &case.level {
            for topology in &case.topology {
                let ours = solve(&case, &level.name, &topology.name);
                let lf = emt_core_case(&case, &level.name, &topology.name);
                let theirs = loadflow::solve(&lf, &loadflow::LoadFlowOptions::default()).unwrap();
                let (mut dv, mut da, mut ds) = (0.0f64, 0.0f64, 0.0f64);
                for k in 0..case.bus.len() {
                    dv = dv.max((ours.v[k].abs() - theirs.v_pu[k]).abs());
                    let d_rad = ours.v[k].arg_deg().to_radians() - theirs.angle_rad[k];
                    // emt-core's angles are not wrapped; this file's come from atan2.
                    da = da.max(((d_rad + PI).rem_euclid(2.0 * PI) - PI).abs());
                    let s = c(theirs.p_inj_pu[k], theirs.q_inj_pu[k]);
                    ds = ds.max((ours.s_inj[k] - s).abs());
                }
                println!(
                    "{name} level {} topology {}: |ΔV| {dv:.1e} pu, |Δθ| {da:.1e} rad, \
                     |ΔS| {ds:.1e} pu",
                    level.name, topology.name
                );
                assert!(dv < V_TOL_PU && da < ANGLE_TOL_RAD && ds < S_TOL_PU);
                compared += 1;
            }
        }
    }
    assert!(
        compared > 2,
        "every built-in case has levels and topologies"
    );
}
