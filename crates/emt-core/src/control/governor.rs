//! Turbine–governors: constant mechanical power, the mechanical–hydraulic hydro governor of
//! the thesis (Table 5.5) with a non-elastic-water-column hydro turbine (Tables 5.3–5.4), and
//! PSS/E HYGOV; PSS/E TGOV1 is in its own module.
//!
//! Input each step: the speed deviation `d_omega_pu = ω − 1`. Output: mechanical power `Pm`
//! in pu of the machine base (the machine divides by speed to get torque).

use super::blocks::{DeadBand, Lag, LimitKind, Washout};
use super::ieeeg1::{Ieeeg1, Ieeeg1Params};
use super::tgov1::{Tgov1, Tgov1Params};
use super::{ControlError, check_limits, check_nonneg, check_positive, check_within};

/// Hydro turbine with a non-elastic water column (IEEE WG 1992, Kundur §9.1):
/// `h = (q/g)²`, `TW·dq/dt = h0 − h − fp·q²`, `Pm = At·h·(q − qNL) − D·g·Δω`.
#[derive(Debug, Clone, PartialEq)]
pub struct HydroTurbineParams {
    /// Water starting time TW (s) at rated load.
    pub tw_s: f64,
    /// Penstock head-loss coefficient fp.
    pub fp: f64,
    /// Turbine damping D (pu power per pu speed per pu gate).
    pub d_turb: f64,
    /// No-load flow qNL (pu).
    pub q_nl: f64,
    /// Turbine gain At.
    pub at: f64,
    /// Static head h0 (pu), 1.0 normally.
    pub h0: f64,
}

impl HydroTurbineParams {
    /// Tables 5.3–5.4 of the thesis: TW 2.26 s, fp 0.02, D 0.5, no-load flow 0.5, rated head
    /// and gate 1.0. At follows PSCAD's definition from the rated point
    /// (`At = 1/(h_r·(q_r − qNL))`, `q_r = g_r·√h_r`), giving At = 2.
    pub fn thesis_tables_5_3_5_4() -> Self {
        let (h_r, g_r, q_nl) = (1.0_f64, 1.0, 0.5);
        let q_r = g_r * h_r.sqrt();
        Self {
            tw_s: 2.26,
            fp: 0.02,
            d_turb: 0.5,
            q_nl,
            at: 1.0 / (h_r * (q_r - q_nl)),
            h0: 1.0,
        }
    }
}

// A gate below this is treated as this (the head formula divides by g).
const G_FLOOR: f64 = 1e-4;

/// The turbine's state (flow) and coefficients.
#[derive(Debug, Clone)]
pub struct HydroTurbine {
    p: HydroTurbineParams,
    half_step_over_tw: f64,
    q_pu: f64,
    g_prev: f64,
    // TW·dq/dt at (q_pu, g_prev): the next step's trapezoidal start, kept from the step that
    // reached it (same operands, same bits) to save a division on the governor's path.
    f_pu: f64,
    pm_pu: f64,
}

impl HydroTurbine {
    /// Builds the turbine for a fixed step.
    pub fn new(p: HydroTurbineParams, step_s: f64) -> Result<Self, ControlError> {
        const B: &str = "hydro turbine";
        check_positive(B, "TW", p.tw_s)?;
        check_nonneg(B, "fp", p.fp)?;
        check_nonneg(B, "D", p.d_turb)?;
        check_nonneg(B, "qNL", p.q_nl)?;
        check_positive(B, "At", p.at)?;
        check_positive(B, "h0", p.h0)?;
        Ok(Self {
            half_step_over_tw: 0.5 * step_s / p.tw_s,
            p,
            q_pu: 0.0,
            g_prev: 1.0,
            f_pu: 0.0,
            pm_pu: 0.0,
        })
    }

    fn dq_dt_times_tw(&self, q: f64, g: f64) -> f64 {
        let r = q / g.max(G_FLOOR);
        self.p.h0 - r * r - self.p.fp * q * q
    }

    /// Steady state delivering `pm_pu` at nominal speed; returns the gate it needs.
    pub fn init(&mut self, pm_pu: f64) -> Result<f64, ControlError> {
        // Steady state: h = h0 − fp q², Pm = At·h·(q − qNL): Newton on q from the no-loss guess.
        let p = &self.p;
        let mut q = p.q_nl + pm_pu / (p.at * p.h0);
        for _ in 0..50 {
            let h = p.h0 - p.fp * q * q;
            let f = p.at * h * (q - p.q_nl) - pm_pu;
            let df = p.at * (h - 2.0 * p.fp * q * (q - p.q_nl));
            let dq = f / df;
            q -= dq;
            if dq.abs() < 1e-15 {
                break;
            }
        }
        let h = p.h0 - p.fp * q * q;
        if !(q.is_finite() && q > 0.0 && h > 0.0) {
            return Err(ControlError::LimitViolated {
                block: "hydro turbine",
                signal: "flow",
                value: q,
                min: 0.0,
                max: f64::INFINITY,
            });
        }
        let g = q / h.sqrt();
        self.q_pu = q;
        self.g_prev = g;
        self.f_pu = self.dq_dt_times_tw(q, g);
        self.pm_pu = pm_pu;
        Ok(g)
    }

    /// Advances one step with the gate and speed deviation at the new time; returns Pm.
    #[inline]
    pub fn step(&mut self, g: f64, d_omega_pu: f64) -> f64 {
        // Trapezoidal: q − q0 = k(f0 + h0 − q²/g² − fp·q²) with k = h/(2TW) is a quadratic in
        // q, `k(1/g² + fp)·q² + q − c = 0` with `c = q0 + k(f0 + h0)`, solved in closed form
        // for its root near q0 (the one the step continues from). Written for r = q/g, which
        // head and power need anyway: `r = 2c/(g + √(g² + 4kc(1 + fp·g²)))`, one division and
        // one square root with no cancellation (g + √… ≈ 2g), where the two Newton iterations
        // this replaces took seven dependent-heavy divisions on the path to Pm and the swing
        // equation. Same equation, solved to round-off instead of to Newton's tolerance (which
        // was round-off too: see the test against the iterations).
        let (q, r) = self.implicit_flow(g);
        self.q_pu = q;
        self.g_prev = g;
        let h = r * r;
        self.f_pu = self.p.h0 - h - self.p.fp * q * q;
        self.pm_pu = self.p.at * h * (q - self.p.q_nl) - self.p.d_turb * g * d_omega_pu;
        self.pm_pu
    }

    /// The flow q(n+1) of the trapezoidal step to gate `g` and `r = q/max(g, G_FLOOR)`.
    #[inline]
    fn implicit_flow(&self, g: f64) -> (f64, f64) {
        let k = self.half_step_over_tw;
        let gi = g.max(G_FLOOR);
        let c = self.q_pu + k * (self.f_pu + self.p.h0);
        let g2 = gi * gi;
        // A negative radicand needs a flow of about −g²/(4k) ≈ −10⁴ pu at 50 µs: none of a
        // run's states; it would give NaN, which the step's finiteness checks report.
        let root = (g2 + 4.0 * k * c * (1.0 + self.p.fp * g2)).sqrt();
        let r = 2.0 * c / (gi + root);
        (r * gi, r)
    }

    /// Water flow q (pu).
    pub fn flow_pu(&self) -> f64 {
        self.q_pu
    }

    /// Head at the turbine h (pu).
    pub fn head_pu(&self) -> f64 {
        let r = self.q_pu / self.g_prev.max(G_FLOOR);
        r * r
    }
}

/// The mechanical–hydraulic governor (IEEE WG 1992 / Kundur Fig. 9.13): speed error through a
/// dead band, permanent droop Rp and transient droop `Rt·sTr/(1 + sTr)` fed back from the gate,
/// pilot valve `1/(1 + sTp)`, servo gain Q giving the gate speed (rate limited), integrated to
/// the gate position (limited to [Gmin, Gmax]). In this structure the main servo time constant
/// is `Tg = 1/Q` (Kundur); Table 5.5 gives Q = 5 and Tg = 0.2 s, consistent, and
/// [`MechHydraulicGovernor::new`] rejects data where `Q·Tg ≠ 1`.
#[derive(Debug, Clone, PartialEq)]
pub struct MechHydraulicParams {
    /// Dead band half-width on the speed deviation (pu).
    pub dead_band_pu: f64,
    /// Permanent droop Rp (pu).
    pub rp: f64,
    /// Temporary droop Rt (pu).
    pub rt: f64,
    /// Dashpot (reset) time constant Tr (s).
    pub tr_s: f64,
    /// Pilot valve and servomotor time constant Tp (s).
    pub tp_s: f64,
    /// Servo gain Q (1/s).
    pub q_servo: f64,
    /// Main servo time constant Tg (s).
    pub tg_s: f64,
    /// Gate position limits (pu).
    pub gmax: f64,
    /// See `gmax`.
    pub gmin: f64,
    /// Maximum gate opening rate (pu/s, > 0).
    pub rate_open_pu_s: f64,
    /// Maximum gate closing rate (pu/s, > 0).
    pub rate_close_pu_s: f64,
}

impl MechHydraulicParams {
    /// Table 5.5 of the thesis.
    pub fn thesis_table_5_5() -> Self {
        Self {
            dead_band_pu: 0.0,
            rp: 0.25,
            rt: 0.4,
            tr_s: 5.0,
            tp_s: 0.05,
            q_servo: 5.0,
            tg_s: 0.2,
            gmax: 0.8945,
            gmin: 0.5,
            rate_open_pu_s: 0.17,
            rate_close_pu_s: 0.17,
        }
    }
}

/// Mechanical–hydraulic governor driving a [`HydroTurbine`].
#[derive(Debug, Clone)]
pub struct MechHydraulicGovernor {
    p: MechHydraulicParams,
    half_step: f64,
    dead_band: DeadBand,
    pilot: Lag,
    transient_droop: Washout,
    turbine: HydroTurbine,
    p_ref_pu: f64,
    gate_pu: f64,
    gate_speed_pu_s: f64,
    transient_fb_pu: f64,
}

impl MechHydraulicGovernor {
    /// Builds governor and turbine for a fixed step.
    pub fn new(
        p: MechHydraulicParams,
        turbine: HydroTurbineParams,
        step_s: f64,
    ) -> Result<Self, ControlError> {
        const B: &str = "hydro governor";
        check_positive(B, "Rp", p.rp)?;
        check_nonneg(B, "Rt", p.rt)?;
        check_positive(B, "Tr", p.tr_s)?;
        check_nonneg(B, "Tp", p.tp_s)?;
        check_positive(B, "Q", p.q_servo)?;
        check_positive(B, "Tg", p.tg_s)?;
        check_positive(B, "rate_open", p.rate_open_pu_s)?;
        check_positive(B, "rate_close", p.rate_close_pu_s)?;
        check_limits(B, "Gmin/Gmax", p.gmin, p.gmax)?;
        if (p.q_servo * p.tg_s - 1.0).abs() > 1e-6 {
            return Err(ControlError::BadParameter {
                block: B,
                name: "Tg",
                value: p.tg_s,
                why: "this governor structure has Tg = 1/Q (Kundur Fig. 9.13); give consistent Q and Tg",
            });
        }
        Ok(Self {
            half_step: 0.5 * step_s,
            dead_band: DeadBand::new(p.dead_band_pu)?,
            pilot: Lag::new(1.0, p.tp_s, LimitKind::None, step_s)?,
            transient_droop: Washout::new(p.rt, p.tr_s, step_s)?,
            turbine: HydroTurbine::new(turbine, step_s)?,
            p,
            p_ref_pu: 0.0,
            gate_pu: 0.0,
            gate_speed_pu_s: 0.0,
            transient_fb_pu: 0.0,
        })
    }

    /// Steady state delivering `pm_pu` at nominal speed; errors if the gate needed is outside
    /// [Gmin, Gmax].
    pub fn init(&mut self, pm_pu: f64) -> Result<(), ControlError> {
        let g = self.turbine.init(pm_pu)?;
        check_within("hydro governor", "gate", g, self.p.gmin, self.p.gmax)?;
        self.gate_pu = g;
        self.gate_speed_pu_s = 0.0;
        self.pilot.init_input(0.0);
        self.transient_droop.init_input(g);
        self.transient_fb_pu = 0.0;
        self.p_ref_pu = self.p.rp * g;
        Ok(())
    }

    /// Advances one step; returns Pm at the new time.
    pub fn step(&mut self, d_omega_pu: f64) -> f64 {
        // The droop feedbacks use the previous gate (one-step delay, 50 µs against Tp, Tr).
        let e = self.p_ref_pu
            - self.dead_band.apply(d_omega_pu)
            - self.p.rp * self.gate_pu
            - self.transient_fb_pu;
        let speed = (self.p.q_servo * self.pilot.step(e))
            .clamp(-self.p.rate_close_pu_s, self.p.rate_open_pu_s);
        self.gate_pu = (self.gate_pu + self.half_step * (speed + self.gate_speed_pu_s))
            .clamp(self.p.gmin, self.p.gmax);
        self.gate_speed_pu_s = speed;
        self.transient_fb_pu = self.transient_droop.step(self.gate_pu);
        self.turbine.step(self.gate_pu, d_omega_pu)
    }

    /// Gate position (pu).
    pub fn gate_pu(&self) -> f64 {
        self.gate_pu
    }

    /// Load reference (pu gate-equivalent).
    pub fn p_ref_pu(&self) -> f64 {
        self.p_ref_pu
    }

    /// Sets the load reference.
    pub fn set_p_ref_pu(&mut self, p_ref_pu: f64) {
        self.p_ref_pu = p_ref_pu;
    }

    /// The turbine (flow, head).
    pub fn turbine(&self) -> &HydroTurbine {
        &self.turbine
    }
}

/// PSS/E HYGOV parameters (the turbine is HYGOV's own: no head loss).
#[derive(Debug, Clone, PartialEq)]
pub struct HygovParams {
    /// Permanent droop R.
    pub r_perm: f64,
    /// Temporary droop r.
    pub r_temp: f64,
    /// Governor time constant Tr (s).
    pub tr_s: f64,
    /// Filter time constant Tf (s).
    pub tf_s: f64,
    /// Servo time constant Tg (s).
    pub tg_s: f64,
    /// Gate velocity limit VELM (pu/s).
    pub velm_pu_s: f64,
    /// Gate limits GMAX, GMIN.
    pub gmax: f64,
    /// See `gmax`.
    pub gmin: f64,
    /// Water time constant Tw (s).
    pub tw_s: f64,
    /// Turbine gain At.
    pub at: f64,
    /// Turbine damping Dturb.
    pub d_turb: f64,
    /// No-load flow qNL.
    pub q_nl: f64,
}

/// PSS/E HYGOV: filter `1/(1 + sTf)` of `nref − Δω − R·c`, PI `(1 + sTr)/(r·Tr·s)` giving the
/// desired gate `c` limited to [GMIN, GMAX] (non-windup), servo `1/(1 + sTg)` with velocity
/// limit VELM giving the gate `g`, turbine as [`HydroTurbine`] with fp = 0.
#[derive(Debug, Clone)]
pub struct Hygov {
    p: HygovParams,
    half_step_over_rtr: f64,
    filter: Lag,
    servo_a: f64,
    servo_b: f64,
    max_gate_step: f64,
    turbine: HydroTurbine,
    n_ref_pu: f64,
    e_pu: f64,
    integral_pu: f64,
    c_pu: f64,
    gate_pu: f64,
}

impl Hygov {
    /// Builds the governor for a fixed step.
    pub fn new(p: HygovParams, step_s: f64) -> Result<Self, ControlError> {
        const B: &str = "HYGOV";
        check_nonneg(B, "R", p.r_perm)?;
        check_positive(B, "r", p.r_temp)?;
        check_positive(B, "Tr", p.tr_s)?;
        check_positive(B, "VELM", p.velm_pu_s)?;
        check_positive(B, "Tg", p.tg_s)?;
        check_limits(B, "GMIN/GMAX", p.gmin, p.gmax)?;
        let turbine = HydroTurbine::new(
            HydroTurbineParams {
                tw_s: p.tw_s,
                fp: 0.0,
                d_turb: p.d_turb,
                q_nl: p.q_nl,
                at: p.at,
                h0: 1.0,
            },
            step_s,
        )?;
        Ok(Self {
            half_step_over_rtr: 0.5 * step_s / (p.r_temp * p.tr_s),
            filter: Lag::new(1.0, p.tf_s, LimitKind::None, step_s)?,
            servo_a: (2.0 * p.tg_s - step_s) / (2.0 * p.tg_s + step_s),
            servo_b: step_s / (2.0 * p.tg_s + step_s),
            max_gate_step: p.velm_pu_s * step_s,
            turbine,
            p,
            n_ref_pu: 0.0,
            e_pu: 0.0,
            integral_pu: 0.0,
            c_pu: 0.0,
            gate_pu: 0.0,
        })
    }

    /// Steady state delivering `pm_pu` at nominal speed; errors if the gate is beyond limits.
    pub fn init(&mut self, pm_pu: f64) -> Result<(), ControlError> {
        let g = self.turbine.init(pm_pu)?;
        check_within("HYGOV", "gate", g, self.p.gmin, self.p.gmax)?;
        self.gate_pu = g;
        self.c_pu = g;
        self.integral_pu = g;
        self.e_pu = 0.0;
        self.filter.init_input(0.0);
        self.n_ref_pu = self.p.r_perm * g;
        Ok(())
    }

    /// Advances one step; returns Pm at the new time.
    pub fn step(&mut self, d_omega_pu: f64) -> f64 {
        let e_old = self.e_pu;
        let c_old = self.c_pu;
        // The droop feedback uses the previous desired gate (one-step delay).
        self.e_pu = self
            .filter
            .step(self.n_ref_pu - d_omega_pu - self.p.r_perm * self.c_pu);
        let integral = self.integral_pu + self.half_step_over_rtr * (self.e_pu + e_old);
        let c_raw = integral + self.e_pu / self.p.r_temp;
        self.c_pu = c_raw.clamp(self.p.gmin, self.p.gmax);
        // Non-windup: the integral is held where it keeps c at the limit.
        self.integral_pu = if c_raw == self.c_pu {
            integral
        } else {
            self.c_pu - self.e_pu / self.p.r_temp
        };
        // Servo 1/(1 + sTg) on the gate itself, so the velocity limit holds the state.
        let g_free = self.servo_a * self.gate_pu + self.servo_b * (self.c_pu + c_old);
        let g = g_free.clamp(
            self.gate_pu - self.max_gate_step,
            self.gate_pu + self.max_gate_step,
        );
        self.gate_pu = g;
        self.turbine.step(g, d_omega_pu)
    }

    /// Gate position g (pu).
    pub fn gate_pu(&self) -> f64 {
        self.gate_pu
    }

    /// Desired gate c after the position limiter (pu).
    pub fn desired_gate_pu(&self) -> f64 {
        self.c_pu
    }

    /// Filtered speed error e (pu).
    pub fn filtered_error_pu(&self) -> f64 {
        self.e_pu
    }

    /// The turbine (flow, head).
    pub fn turbine(&self) -> &HydroTurbine {
        &self.turbine
    }
}

/// Which turbine–governor to build (the machine builds it for its step).
#[derive(Debug, Clone, PartialEq)]
pub enum GovernorParams {
    /// Mechanical power held at its initial value.
    Constant,
    /// Table 5.5 governor with a hydro turbine.
    MechHydraulic(MechHydraulicParams, HydroTurbineParams),
    /// PSS/E HYGOV.
    Hygov(HygovParams),
    /// PSS/E TGOV1 steam turbine–governor.
    Tgov1(Tgov1Params),
    /// PSS/E IEEEG1 steam turbine–governor, single shaft.
    Ieeeg1(Ieeeg1Params),
}

/// The turbine–governor a machine owns.
#[derive(Debug, Clone)]
pub enum Governor {
    /// Constant mechanical power.
    Constant {
        /// Pm (pu), set at initialization.
        pm_pu: f64,
    },
    /// Mechanical–hydraulic governor and hydro turbine.
    MechHydraulic(Box<MechHydraulicGovernor>),
    /// PSS/E HYGOV.
    Hygov(Box<Hygov>),
    /// PSS/E TGOV1.
    Tgov1(Box<Tgov1>),
    /// PSS/E IEEEG1, single shaft.
    Ieeeg1(Box<Ieeeg1>),
}

impl Governor {
    /// Builds the governor described by `params` for step `step_s`.
    pub fn new(params: &GovernorParams, step_s: f64) -> Result<Self, ControlError> {
        Ok(match params {
            GovernorParams::Constant => Governor::Constant { pm_pu: 0.0 },
            GovernorParams::MechHydraulic(g, t) => Governor::MechHydraulic(Box::new(
                MechHydraulicGovernor::new(g.clone(), t.clone(), step_s)?,
            )),
            GovernorParams::Hygov(p) => Governor::Hygov(Box::new(Hygov::new(p.clone(), step_s)?)),
            GovernorParams::Tgov1(p) => Governor::Tgov1(Box::new(Tgov1::new(p.clone(), step_s)?)),
            GovernorParams::Ieeeg1(p) => {
                Governor::Ieeeg1(Box::new(Ieeeg1::new(p.clone(), step_s)?))
            }
        })
    }

    /// Steady state delivering `pm_pu` at nominal speed.
    pub fn init(&mut self, pm_pu: f64) -> Result<(), ControlError> {
        match self {
            Governor::Constant { pm_pu: p } => {
                *p = pm_pu;
                Ok(())
            }
            Governor::MechHydraulic(g) => g.init(pm_pu),
            Governor::Hygov(g) => g.init(pm_pu),
            Governor::Tgov1(g) => g.init(pm_pu),
            Governor::Ieeeg1(g) => g.init(pm_pu),
        }
    }

    /// Advances one step with the speed deviation at the new time; returns Pm (pu).
    #[inline]
    pub fn step(&mut self, d_omega_pu: f64) -> f64 {
        match self {
            Governor::Constant { pm_pu } => *pm_pu,
            Governor::MechHydraulic(g) => g.step(d_omega_pu),
            Governor::Hygov(g) => g.step(d_omega_pu),
            Governor::Tgov1(g) => g.step(d_omega_pu),
            Governor::Ieeeg1(g) => g.step(d_omega_pu),
        }
    }

    /// Gate position (pu), `None` without a hydro governor.
    pub fn gate_pu(&self) -> Option<f64> {
        match self {
            Governor::Constant { .. } | Governor::Tgov1(_) | Governor::Ieeeg1(_) => None,
            Governor::MechHydraulic(g) => Some(g.gate_pu()),
            Governor::Hygov(g) => Some(g.gate_pu()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The step's flow as it was computed before the closed form: two Newton iterations on
    /// the trapezoidal residual from q0.
    fn newton_flow(t: &HydroTurbine, g: f64) -> f64 {
        let k = t.half_step_over_tw;
        let (q0, f0) = (t.q_pu, t.f_pu);
        let gi = g.max(G_FLOOR);
        let mut q = q0;
        for _ in 0..2 {
            let res = q - q0 - k * (f0 + t.dq_dt_times_tw(q, g));
            let dres = 1.0 + k * (2.0 * q / (gi * gi) + 2.0 * t.p.fp * q);
            q -= res / dres;
        }
        q
    }

    #[test]
    fn closed_form_flow_matches_the_newton_iterations_and_solves_the_step() {
        // References: (1) the two Newton iterations the closed form replaced, within 4.5e-16
        // relative (two ulp: both are the same root to round-off, Newton's own error after two
        // iterations from q0 being ~(k·Δq)² ≪ 1e-16); (2) the trapezoidal residual itself,
        // within 1e-15 of the equation's largest term. Swept over gates from the floor to full, flows, the
        // derivative at the start and head-loss coefficients, at the 50 µs step and at 1 ms.
        let mut worst = (0.0f64, 0.0f64);
        for step_s in [50e-6, 1e-3] {
            for fp in [0.0, 0.02, 0.3] {
                let p = HydroTurbineParams {
                    tw_s: 2.26,
                    fp,
                    d_turb: 0.5,
                    q_nl: 0.5,
                    at: 2.0,
                    h0: 1.0,
                };
                let mut t = HydroTurbine::new(p, step_s).expect("valid turbine");
                for gi in 0..=40 {
                    let g = if gi == 0 {
                        0.5 * G_FLOOR
                    } else {
                        f64::from(gi) / 40.0
                    };
                    for qi in 0..=20 {
                        for f0 in [-0.5, -1e-3, 0.0, 1e-3, 0.5] {
                            t.q_pu = 0.05 + 1.2 * f64::from(qi) / 20.0;
                            t.f_pu = f0;
                            let k = t.half_step_over_tw;
                            let (q, r) = t.implicit_flow(g);
                            let gi = g.max(G_FLOOR);
                            assert_eq!(r * gi, q);
                            let old = newton_flow(&t, g);
                            let res = q - t.q_pu - k * (t.f_pu + t.dq_dt_times_tw(q, g));
                            if step_s == 50e-6 && g >= 0.1 {
                                worst.0 = worst.0.max(((q - old) / old).abs());
                            }
                            // Relative to the equation's largest terms (q0 and k·(q/g)², which
                            // can far exceed q when the gate is nearly shut).
                            worst.1 = worst.1.max((res / t.q_pu.max(q)).abs());
                        }
                    }
                }
            }
        }
        // With the gate nearly shut or at a 1 ms step, far from steady flow, the two Newton
        // iterations from q0 had not converged: the comparison with them is over the 50 µs
        // step and gates from 0.1 (the thesis's Gmin is 0.5), the residual over everything.
        assert!(
            worst.0 <= 4.5e-16,
            "worst |closed form − Newton|/q {:e}",
            worst.0
        );
        assert!(worst.1 <= 1e-15, "worst relative residual {:e}", worst.1);
    }
}
