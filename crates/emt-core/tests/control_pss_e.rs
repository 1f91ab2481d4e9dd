//! PSS/E EXDC2 (IEEE DC2A), SEXS, TGOV1 and IEEEG1: linear parts against closed forms and an
//! independent integration of the block diagram, limits where they must act, and the
//! steady state. References: IEEE Std 421.5-2005 §5.2 (DC2A: regulator limits ∝ VT,
//! TE·dEFD/dt = VR − (KE + SE)·EFD), the PSS/E Model Library block diagrams of EXDC2, SEXS
//! TGOV1 and IEEEG1 (IEEE Committee Report 1973, single shaft); data from ANDES 2.0.0's `kundur/kundur_full.dyr` where named.

use emt_core::control::{
    Exdc2, Exdc2Params, Ieeeg1, Ieeeg1Params, SaturationCurve, Sexs, SexsParams, Tgov1, Tgov1Params,
};

const H: f64 = 50e-6;

/// Step response of `1/((1 + s·a)(1 + s·b))`, a ≠ b.
fn two_lags(a: f64, b: f64, t: f64) -> f64 {
    1.0 - (a * (-t / a).exp() - b * (-t / b).exp()) / (a - b)
}

/// Step response of `(1 + s·tn)/((1 + s·a)(1 + s·b))`, a ≠ b (partial fractions).
fn lead_two_lags(tn: f64, a: f64, b: f64, t: f64) -> f64 {
    1.0 - (a - tn) / (a - b) * (-t / a).exp() - (b - tn) / (b - a) * (-t / b).exp()
}

#[test]
fn exdc2_vref_step_matches_the_two_lag_closed_form() {
    // KF = 0, lead–lag bypassed, SE = 0, limits inactive: ΔEFD/ΔVREF = KA/((1 + sTA)(KE + sTE))
    // = (KA/KE)/((1 + sTA)(1 + s·TE/KE)). Reference: that closed form. The discrete response
    // (trapezoidal, 50 µs) is compared at t − h/2 (the step lands between samples); the
    // remaining error is O((h/TA)²) of the swing, well under 1e-5 of it.
    let p = Exdc2Params {
        kf: 0.0,
        tb_s: 0.0,
        tc_s: 0.0,
        ke: 0.5,
        ..Exdc2Params::kundur_two_area().unwrap()
    };
    let mut x = Exdc2::new(p.clone(), H).unwrap();
    let (efd0, vt) = (1.8, 1.0);
    x.init(efd0, vt).unwrap();
    let dv = 1e-3;
    x.set_v_ref_pu(x.v_ref_pu() + dv);
    let gain = p.ka / p.ke * dv;
    let mut worst = 0.0_f64;
    for k in 1..=100_000 {
        let t = k as f64 * H - H / 2.0;
        let e = x.step(vt) - efd0;
        worst = worst.max((e - gain * two_lags(p.ta_s, p.te_s / p.ke, t)).abs());
    }
    println!("worst {worst:.2e} of {:.2e}", gain);
    assert!(worst < 1e-5 * gain, "worst {worst:e} of {gain:e}");
}

/// The EXDC2 block diagram's linear ODEs (SE = 0, no limits) integrated by classical RK4 at
/// `h`, driven by a terminal-voltage step to `vt` at t = 0: an independent implementation of
/// the same diagram (states: VC, lead–lag lag state, VR, EFD, washout state).
fn exdc2_rk4(p: &Exdc2Params, efd0: f64, vt0: f64, vt: f64, t_end: f64, h: f64) -> Vec<f64> {
    let vr0 = p.ke * efd0;
    let vref = vt0 + vr0 / p.ka;
    let x0 = vr0 / p.ka;
    let f = |s: [f64; 5]| -> [f64; 5] {
        let [vc, ll, vr, efd, wf] = s;
        let vf = p.kf / p.tf1_s * (efd - wf);
        let e = vref - vc - vf;
        let y = p.tc_s / p.tb_s * e + (1.0 - p.tc_s / p.tb_s) * ll;
        [
            (vt - vc) / p.tr_s,
            (e - ll) / p.tb_s,
            (p.ka * y - vr) / p.ta_s,
            (vr - p.ke * efd) / p.te_s,
            (efd - wf) / p.tf1_s,
        ]
    };
    let mut s = [vt0, x0, vr0, efd0, efd0];
    let n = (t_end / h).round() as usize;
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let k1 = f(s);
        let k2 = f(std::array::from_fn(|i| s[i] + 0.5 * h * k1[i]));
        let k3 = f(std::array::from_fn(|i| s[i] + 0.5 * h * k2[i]));
        let k4 = f(std::array::from_fn(|i| s[i] + h * k3[i]));
        s = std::array::from_fn(|i| s[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        out.push(s[3]);
    }
    out
}

#[test]
fn exdc2_terminal_voltage_step_matches_an_rk4_integration_of_its_diagram() {
    // Kundur's data with a lead–lag that acts (TC ≠ TB) and the rate feedback on; SE = 0
    // there. Reference: the diagram's ODEs integrated by RK4 at 5 µs in this test (global
    // error ~ (5 µs/TR)⁴, negligible). A 1 % terminal-voltage drop moves VR by ~0.2 pu,
    // far from VRMAX·ET = 5.1. Tolerance: the one-step delay of the rate feedback (50 µs
    // against TF1 = 1.25 s) and the trapezoidal rule's O(h²) error, < 1e-4 of the swing.
    let p = Exdc2Params {
        tc_s: 0.5,
        tb_s: 2.0,
        ..Exdc2Params::kundur_two_area().unwrap()
    };
    let (efd0, vt0, vt) = (1.9, 1.0, 0.99);
    let mut x = Exdc2::new(p.clone(), H).unwrap();
    x.init(efd0, vt0).unwrap();
    let sub = 10;
    let reference = exdc2_rk4(&p, efd0, vt0, vt, 3.0, H / sub as f64);
    let (mut worst, mut swing) = (0.0_f64, 0.0_f64);
    for k in 1..=(3.0 / H).round() as usize {
        let e = x.step(vt);
        // The discrete step input lands between t = 0 and h: compare half a step earlier.
        let r = reference[k * sub - sub / 2 - 1];
        worst = worst.max((e - r).abs());
        swing = swing.max((r - efd0).abs());
    }
    assert!(swing > 0.1, "the step must move EFD: {swing}");
    println!("worst {worst:.2e} of {:.2e}", swing);
    assert!(worst < 1e-4 * swing, "worst {worst:e} of swing {swing:e}");
}

#[test]
fn exdc2_ceiling_is_vrmax_times_et_and_does_not_wind_up() {
    // A large VREF step drives VR to VRMAX·ET (IEEE 421.5 DC2A: limits ∝ VT). Then
    // TE·dEFD/dt = VRMAX·ET − KE·EFD (SE = 0, KF's washout does not enter the exciter
    // equation): EFD(t) = EFD∞ + (EFD0 − EFD∞)e^(−KE·t/TE), EFD∞ = VRMAX·ET/KE. Reference:
    // that closed form, from 20 ms on. VR reaches the limit after −TA·ln(1 − 2.8/20) ≈ 3 ms;
    // the area it misses on the way, ≈ 4e-3 pu·s, leaves EFD ≈ 5e-3 behind (0.2 % of the
    // swing), decaying with TE/KE: the bound is 0.4 %.
    let p = Exdc2Params::kundur_two_area().unwrap();
    let mut x = Exdc2::new(p.clone(), H).unwrap();
    let (efd0, vt) = (1.9, 0.9);
    x.init(efd0, vt).unwrap();
    let v_ref0 = x.v_ref_pu();
    x.set_v_ref_pu(v_ref0 + 1.0);
    let efd_inf = p.vrmax * vt / p.ke;
    let mut worst = 0.0_f64;
    for k in 1..=40_000 {
        let t = k as f64 * H;
        let e = x.step(vt);
        assert!(x.vr_pu() <= p.vrmax * vt);
        if t > 0.02 {
            let r = efd_inf + (efd0 - efd_inf) * (-(p.ke * t / p.te_s)).exp();
            worst = worst.max((e - r).abs());
        }
    }
    assert_eq!(x.vr_pu(), p.vrmax * vt);
    println!("worst {worst:.2e} of {:.2e}", efd_inf - efd0);
    assert!(worst < 0.004 * (efd_inf - efd0), "{worst}");
    // Non-windup: with the error reversed, VR leaves the ceiling on the next steps (a windup
    // state would sit above it for as long as it had integrated).
    x.set_v_ref_pu(v_ref0 - 1.0);
    for _ in 0..20 {
        x.step(vt);
    }
    assert!(x.vr_pu() < p.vrmax * vt - 0.1, "{}", x.vr_pu());
}

#[test]
fn exdc2_ke_zero_is_set_so_that_vr_starts_at_zero() {
    // PSS/E: "KE = 0: computed at initialization so that VR starts at 0", i.e. KE = −SE(EFD0).
    // With a quadratic SE through (2.3, 0.1) and (3.1, 0.33) (illustrative points), at
    // EFD0 = 2.5. Reference: the curve's own value at EFD0, and VR0 = 0 exactly.
    let sat = SaturationCurve::exciter_quadratic(3.1, 0.33, 2.3, 0.1).unwrap();
    let p = Exdc2Params {
        ke: 0.0,
        saturation: sat,
        ..Exdc2Params::kundur_two_area().unwrap()
    };
    let mut x = Exdc2::new(p, H).unwrap();
    x.init(2.5, 1.0).unwrap();
    assert_eq!(x.vr_pu(), 0.0);
    assert_eq!(x.ke_in_use(), -sat.value(2.5));
    for _ in 0..20_000 {
        let e = x.step(1.0);
        assert!((e - 2.5).abs() < 1e-12, "{e}");
    }
}

#[test]
fn exdc2_rejects_a_start_beyond_vrmax_times_et() {
    // KE = 1, SE = 0: VR0 = EFD0 = 4.8 > VRMAX·ET = 5.2 × 0.9 = 4.68.
    let mut x = Exdc2::new(Exdc2Params::kundur_two_area().unwrap(), H).unwrap();
    let err = x.init(4.8, 0.9).unwrap_err();
    assert!(err.to_string().contains("VR"), "{err}");
    assert!(x.init(4.6, 0.9).is_ok());
}

#[test]
fn exciter_quadratic_saturation_passes_through_its_points_or_is_off() {
    // Reference: the defining points themselves, in either order; and ANDES 2.0.0's reading
    // of E·SE = 0 as no saturation (its Kundur case's `0 0 1 1` initializes with SAT_B = 0).
    for (e1, s1, e2, s2) in [(3.1, 0.33, 2.3, 0.1), (2.3, 0.1, 3.1, 0.33)] {
        let c = SaturationCurve::exciter_quadratic(e1, s1, e2, s2).unwrap();
        assert!((c.value(e1) - s1).abs() < 1e-12);
        assert!((c.value(e2) - s2).abs() < 1e-12);
    }
    for pts in [
        (0.0, 0.0, 1.0, 1.0),
        (0.0, 0.0, 0.0, 0.0),
        (3.0, 0.0, 4.0, 0.2),
    ] {
        let c = SaturationCurve::exciter_quadratic(pts.0, pts.1, pts.2, pts.3).unwrap();
        assert_eq!(c, SaturationCurve::None);
    }
    assert!(SaturationCurve::exciter_quadratic(2.0, 0.3, 3.0, 0.1).is_err());
}

#[test]
fn tgov1_speed_step_matches_the_closed_form() {
    // ΔPm/Δω = −(1/R)(1 + sT2)/((1 + sT1)(1 + sT3)) − Dt, limits inactive (PSS/E TGOV1 block
    // diagram). Reference: its partial-fraction step response, at t − h/2. Kundur's data with
    // Dt = 0.5 so that the damping path is exercised.
    let p = Tgov1Params {
        dt: 0.5,
        ..Tgov1Params::kundur_two_area()
    };
    let mut g = Tgov1::new(p.clone(), H).unwrap();
    let pm0 = 0.78;
    g.init(pm0).unwrap();
    let dw = -1e-3;
    let mut worst = 0.0_f64;
    for k in 1..=400_000 {
        let t = k as f64 * H - H / 2.0;
        let pm = g.step(dw) - pm0;
        let r = -dw / p.r * lead_two_lags(p.t2_s, p.t1_s, p.t3_s, t) - p.dt * dw;
        worst = worst.max((pm - r).abs());
    }
    let swing = dw.abs() / p.r;
    println!("worst {worst:.2e} of {:.2e}", swing);
    assert!(worst < 1e-5 * swing, "worst {worst:e} of {swing:e}");
}

#[test]
fn tgov1_valve_stops_at_vmax_and_leaves_it_at_once() {
    // Pm0 = 0.8, VMAX = 1: a 5 % speed drop asks for 0.8 + 0.05/0.05 = 1.8. The valve must sit
    // at VMAX exactly, and Pm tend to VMAX − Dt·Δω through the reheater lag (residual after
    // 100 s ≤ e^(−100/7) of the swing). Reference: the limit itself and the DC gain of the
    // lead–lag (1).
    let p = Tgov1Params {
        vmax: 1.0,
        dt: 0.2,
        ..Tgov1Params::kundur_two_area()
    };
    let mut g = Tgov1::new(p.clone(), H).unwrap();
    g.init(0.8).unwrap();
    let dw = -0.05;
    let mut pm = 0.0;
    for _ in 0..(100.0 / H) as usize {
        pm = g.step(dw);
        assert!(g.valve_pu() <= p.vmax);
    }
    assert_eq!(g.valve_pu(), p.vmax);
    assert!((pm - (p.vmax - p.dt * dw)).abs() < 1e-6, "{pm}");
    // Non-windup: the demand falls below VMAX and the valve follows at once: on the second
    // step (the trapezoidal rule averages the old input, 1.8, with the new, 0.8, and
    // a·1 + b·2.6 > 1 still clips on the first). A windup state, 1.8, would hold the output
    // at VMAX for T1·ln(1/0.2) ≈ 0.8 s.
    g.step(0.0);
    g.step(0.0);
    assert!(g.valve_pu() < p.vmax, "{}", g.valve_pu());
    // A start outside [VMIN, VMAX] is rejected.
    let mut h = Tgov1::new(p.clone(), H).unwrap();
    assert!(h.init(0.3).is_err());
    assert!(h.init(1.2).is_err());
}

#[test]
fn sexs_vref_step_matches_lead_lag_times_lag() {
    // ΔEFD/ΔVREF = K(1 + sTA)/((1 + sTB)(1 + sTE)), limits inactive. Reference: its
    // closed-form step response at t − h/2. Data: TA/TB = 0.1, TB = 10 s, K = 100, TE = 0.05 s
    // (illustrative, of the magnitudes SEXS data sets have).
    let p = SexsParams {
        ta_over_tb: 0.1,
        tb_s: 10.0,
        k: 100.0,
        te_s: 0.05,
        emin: -5.0,
        emax: 5.0,
    };
    let mut x = Sexs::new(p.clone(), H).unwrap();
    x.init(1.5, 1.0).unwrap();
    let dv = 1e-4;
    x.set_v_ref_pu(x.v_ref_pu() + dv);
    let mut worst = 0.0_f64;
    for k in 1..=200_000 {
        let t = k as f64 * H - H / 2.0;
        let e = x.step(1.0) - 1.5;
        let r = p.k * dv * lead_two_lags(p.ta_over_tb * p.tb_s, p.tb_s, p.te_s, t);
        worst = worst.max((e - r).abs());
    }
    // The transient gain K·TA/TB·ΔV is the scale of the fast part.
    println!("worst {worst:.2e} of {:.2e}", p.k * dv);
    assert!(worst < 1e-5 * p.k * dv, "{worst:e}");
}

#[test]
fn sexs_output_is_limited_and_te_zero_is_a_pure_gain() {
    let p = SexsParams {
        ta_over_tb: 0.1,
        tb_s: 10.0,
        k: 100.0,
        te_s: 0.0,
        emin: 0.0,
        emax: 4.0,
    };
    let mut x = Sexs::new(p.clone(), H).unwrap();
    x.init(1.5, 1.0).unwrap();
    // TE = 0: the first step's EFD is K·(TA/TB)·ΔV on top of EFD0 (the lead–lag's direct
    // part; its lag moves by h/TB only).
    x.set_v_ref_pu(x.v_ref_pu() + 1e-3);
    let e = x.step(1.0);
    assert!((e - (1.5 + 100.0 * 0.1 * 1e-3)).abs() < 1e-5, "{e}");
    x.set_v_ref_pu(x.v_ref_pu() + 1.0);
    for _ in 0..10_000 {
        assert!(x.step(1.0) <= p.emax);
    }
    assert_eq!(x.step(1.0), p.emax);
    let mut y = Sexs::new(p, H).unwrap();
    assert!(y.init(4.5, 1.0).is_err());
}

/// Step response of `Π 1/(1 + s·Tᵢ)` for distinct `Tᵢ` (residues):
/// `1 − Σᵢ Tᵢⁿ⁻¹/Πⱼ≠ᵢ(Tᵢ − Tⱼ) · e^(−t/Tᵢ)`.
fn lags(ts: &[f64], t: f64) -> f64 {
    let n = ts.len() as i32;
    let mut y = 1.0;
    for (i, &ti) in ts.iter().enumerate() {
        let den: f64 = ts
            .iter()
            .enumerate()
            .filter(|&(j, _)| j != i)
            .map(|(_, &tj)| ti - tj)
            .product();
        y -= ti.powi(n - 1) / den * (-t / ti).exp();
    }
    y
}

/// IEEEG1 data of the usual magnitudes (reheat unit; illustrative): K = 20, T3 = 0.1 s,
/// Uo = 0.5, Uc = −1 pu/s, T4 = 0.3 s, T5 = 7 s, T6 = 0.6 s, T7 = 0.4 s, HP 0.3 in the first
/// stage and LP 0.7 in the second; speed lead–lag bypassed.
fn ieeeg1_params() -> Ieeeg1Params {
    Ieeeg1Params {
        k: 20.0,
        t1_s: 0.0,
        t2_s: 0.0,
        t3_s: 0.1,
        uo: 0.5,
        uc: -1.0,
        pmax: 1.0,
        pmin: 0.0,
        t_stage_s: [0.3, 7.0, 0.6, 0.4],
        k_hp: [0.3, 0.0, 0.0, 0.0],
        k_lp: [0.0, 0.7, 0.0, 0.0],
    }
}

#[test]
fn ieeeg1_speed_step_matches_the_closed_form() {
    // Limits inactive: ΔGV/Δω = −K/(1 + sT3), ΔPm = ΔGV·[K1/(1 + sT4) + K4/((1 + sT4)(1 + sT5))].
    // Reference: the residue step responses of those lag chains, at t − h/2.
    let p = ieeeg1_params();
    let mut g = Ieeeg1::new(p.clone(), H).unwrap();
    g.init(0.6).unwrap();
    let dw = -1e-3;
    let [t3, t4, t5] = [p.t3_s, p.t_stage_s[0], p.t_stage_s[1]];
    let mut worst = 0.0_f64;
    for k in 1..=600_000 {
        let t = k as f64 * H - H / 2.0;
        let pm = g.step(dw) - 0.6;
        let r = -p.k * dw * (0.3 * lags(&[t3, t4], t) + 0.7 * lags(&[t3, t4, t5], t));
        worst = worst.max((pm - r).abs());
    }
    let swing = p.k * dw.abs();
    println!("worst {worst:.2e} of {:.2e}", swing);
    assert!(worst < 1e-5 * swing, "worst {worst:e} of {swing:e}");
}

#[test]
fn ieeeg1_valve_obeys_its_rate_and_position_limits() {
    // A 5 % speed drop asks for GV = 0.6 + 20·0.05 = 1.6: the valve must open at exactly Uo
    // (0.5 pu/s) and stop at PMAX; a rise then closes it at exactly Uc. Reference: the limits.
    let p = ieeeg1_params();
    let mut g = Ieeeg1::new(p.clone(), H).unwrap();
    g.init(0.6).unwrap();
    let mut prev = g.valve_pu();
    let (mut max_rate, mut min_rate) = (0.0_f64, 0.0_f64);
    for k in 0..(4.0 / H) as usize {
        g.step(if k < (2.0 / H) as usize { -0.05 } else { 0.05 });
        let rate = (g.valve_pu() - prev) / H;
        (max_rate, min_rate) = (max_rate.max(rate), min_rate.min(rate));
        prev = g.valve_pu();
        assert!((p.pmin..=p.pmax).contains(&g.valve_pu()));
        if k == (2.0 / H) as usize - 1 {
            assert_eq!(g.valve_pu(), p.pmax, "open after 2 s at 0.5 pu/s from 0.6");
        }
    }
    assert!((max_rate - p.uo).abs() < 1e-9, "{max_rate}");
    assert!((min_rate - p.uc).abs() < 1e-9, "{min_rate}");
    let mut h = Ieeeg1::new(p, H).unwrap();
    assert!(h.init(1.2).is_err());
}
