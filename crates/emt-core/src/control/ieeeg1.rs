//! PSS/E IEEEG1: the IEEE 1973 committee's general steam turbine–governor (IEEE Committee
//! Report, "Dynamic models for steam and hydro turbines in power system studies", 1973; PSS/E
//! Model Library "IEEEG1"), here for a single shaft: the high- and low-pressure outputs both
//! drive the one machine (PMECH = PMECH_HP + PMECH_LP).
//!
//! ```text
//!                                                       Uo        PMAX
//!  Po ─►(Σ)────────────────────────────────────► 1/T3 ─┤├─► 1/s ─┤├─► GV
//!       −K(1 + sT2)/(1 + sT1)·Δω, −GV                 Uc        PMIN
//!  GV ─► 1/(1+sT4) ─► 1/(1+sT5) ─► 1/(1+sT6) ─► 1/(1+sT7)
//!           x1           x2           x3           x4
//!  PMECH = (K1 + K2)·x1 + (K3 + K4)·x2 + (K5 + K6)·x3 + (K7 + K8)·x4
//! ```
//!
//! The valve rate limits [Uc, Uo] and position limits [PMIN, PMAX] (non-windup) are per unit on
//! the machine base. A zero T1 (with T2 = 0) bypasses the speed lead–lag; zero T4…T7 make their
//! lags pure (unit) gains. At the start GV0 = Pm0/ΣK (ANDES normalizes the K's to sum 1
//! instead; both are GV0 = Pm0 for data whose K's sum to 1, as usual). Not modelled: the second
//! (cross-compound) machine that PSS/E can feed with PMECH_LP, and any dead band.

use super::blocks::{Lag, LeadLag, LimitKind};
use super::{ControlError, check_limits, check_nonneg, check_positive, check_within};

/// PSS/E IEEEG1 parameters (the DYR record's constants, in its order).
#[derive(Debug, Clone, PartialEq)]
pub struct Ieeeg1Params {
    /// Governor gain K (1/droop).
    pub k: f64,
    /// Speed lead–lag lag T1 (s).
    pub t1_s: f64,
    /// Speed lead–lag lead T2 (s).
    pub t2_s: f64,
    /// Servo time constant T3 (s).
    pub t3_s: f64,
    /// Maximum valve opening rate Uo (pu/s, > 0).
    pub uo: f64,
    /// Maximum valve closing rate Uc (pu/s, < 0).
    pub uc: f64,
    /// Valve position limits PMAX, PMIN (pu on the machine base).
    pub pmax: f64,
    /// See `pmax`.
    pub pmin: f64,
    /// Stage time constants T4, T5, T6, T7 (s).
    pub t_stage_s: [f64; 4],
    /// Stage fractions on the high-pressure shaft K1, K3, K5, K7.
    pub k_hp: [f64; 4],
    /// Stage fractions on the low-pressure shaft K2, K4, K6, K8.
    pub k_lp: [f64; 4],
}

/// PSS/E IEEEG1, single shaft.
#[derive(Debug, Clone)]
pub struct Ieeeg1 {
    p: Ieeeg1Params,
    speed: LeadLag,
    stages: [Lag; 4],
    k_stage: [f64; 4],
    half_step: f64,
    servo_den: f64,
    inv_t3: f64,
    p_ref_pu: f64,
    gv_pu: f64,
    rate_pu_s: f64,
}

impl Ieeeg1 {
    /// Builds the governor for a fixed step; call [`Ieeeg1::init`] before use.
    pub fn new(p: Ieeeg1Params, step_s: f64) -> Result<Self, ControlError> {
        const B: &str = "IEEEG1";
        check_positive(B, "K", p.k)?;
        check_positive(B, "T3", p.t3_s)?;
        check_positive(B, "Uo", p.uo)?;
        check_positive(B, "-Uc", -p.uc)?;
        check_nonneg(B, "T1", p.t1_s)?;
        check_nonneg(B, "T2", p.t2_s)?;
        check_limits(B, "PMIN/PMAX", p.pmin, p.pmax)?;
        for (name, t) in ["T4", "T5", "T6", "T7"].into_iter().zip(p.t_stage_s) {
            check_nonneg(B, name, t)?;
        }
        let k_stage: [f64; 4] = std::array::from_fn(|i| p.k_hp[i] + p.k_lp[i]);
        if k_stage.iter().any(|k| !k.is_finite()) || k_stage.iter().sum::<f64>() <= 0.0 {
            return Err(ControlError::BadParameter {
                block: B,
                name: "K1..K8",
                value: k_stage.iter().sum(),
                why: "the stage fractions must be finite with a positive sum",
            });
        }
        let stage = |t| Lag::new(1.0, t, LimitKind::None, step_s);
        Ok(Self {
            speed: LeadLag::new(p.k, p.t2_s, p.t1_s, step_s)?,
            stages: [
                stage(p.t_stage_s[0])?,
                stage(p.t_stage_s[1])?,
                stage(p.t_stage_s[2])?,
                stage(p.t_stage_s[3])?,
            ],
            k_stage,
            half_step: 0.5 * step_s,
            servo_den: 1.0 + 0.5 * step_s / p.t3_s,
            inv_t3: 1.0 / p.t3_s,
            p,
            p_ref_pu: 0.0,
            gv_pu: 0.0,
            rate_pu_s: 0.0,
        })
    }

    /// Steady state delivering `pm_pu` at nominal speed: GV0 = Pm0/ΣK, every stage at GV0,
    /// Po = GV0. Errors if GV0 is outside [PMIN, PMAX].
    pub fn init(&mut self, pm_pu: f64) -> Result<(), ControlError> {
        let gv = pm_pu / self.k_stage.iter().sum::<f64>();
        check_within("IEEEG1", "valve", gv, self.p.pmin, self.p.pmax)?;
        self.speed.init_input(0.0);
        for s in &mut self.stages {
            s.init_input(gv);
        }
        self.gv_pu = gv;
        self.rate_pu_s = 0.0;
        self.p_ref_pu = gv;
        Ok(())
    }

    /// Advances one step with the speed deviation at the new time; returns Pm (pu).
    #[inline]
    pub fn step(&mut self, d_omega_pu: f64) -> f64 {
        let demand = self.p_ref_pu - self.speed.step(d_omega_pu);
        // Servo T3·dGV/dt = demand − GV, trapezoidal and implicit in GV; the rate limit and
        // then the (non-windup) position limit applied to the result.
        let gv_free = (self.gv_pu + self.half_step * (demand * self.inv_t3 + self.rate_pu_s))
            / self.servo_den;
        let rate = ((demand - gv_free) * self.inv_t3).clamp(self.p.uc, self.p.uo);
        let gv =
            (self.gv_pu + self.half_step * (rate + self.rate_pu_s)).clamp(self.p.pmin, self.p.pmax);
        self.rate_pu_s = rate;
        self.gv_pu = gv;
        let mut x = gv;
        let mut pm = 0.0;
        for (s, k) in self.stages.iter_mut().zip(self.k_stage) {
            x = s.step(x);
            pm += k * x;
        }
        pm
    }

    /// Valve position GV (pu).
    pub fn valve_pu(&self) -> f64 {
        self.gv_pu
    }

    /// Load reference Po (pu valve position).
    pub fn p_ref_pu(&self) -> f64 {
        self.p_ref_pu
    }

    /// Sets the load reference.
    pub fn set_p_ref_pu(&mut self, p_ref_pu: f64) {
        self.p_ref_pu = p_ref_pu;
    }
}
