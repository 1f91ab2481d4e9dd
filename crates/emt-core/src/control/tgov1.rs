//! PSS/E TGOV1: the simple steam turbine–governor (PSS/E Model Library "TGOV1"): a droop,
//! a limited valve lag and the reheater as one lead–lag.
//!
//! ```text
//!                      VMAX
//!                    ┌─
//!  Pref −(Δω/R) ──► 1/(1+sT1) ──► (1+sT2)/(1+sT3) ──►(Σ)──► PMECH
//!                   ─┘                                 −Dt·Δω
//!                 VMIN
//! ```
//!
//! All per unit on the machine base, as PSS/E: R in pu speed per pu power, VMAX/VMIN in pu
//! power, Dt in pu power per pu speed. The valve lag's limits are non-windup. PSS/E writes the
//! input as `(VREF − Δω)/R`; here the reference is in power units, `Pref = VREF/R`, so that the
//! steady state `Pref = Pm0` is exact. No dead band (TGOV1 has none; that is TGOV1DB).

use super::blocks::{Lag, LeadLag, LimitKind};
use super::{ControlError, check_limits, check_nonneg, check_positive, check_within};

/// PSS/E TGOV1 parameters (the DYR record's constants, in its order).
#[derive(Debug, Clone, PartialEq)]
pub struct Tgov1Params {
    /// Permanent droop R (pu speed / pu power on the machine base).
    pub r: f64,
    /// Valve time constant T1 (s).
    pub t1_s: f64,
    /// Valve upper limit VMAX (pu power on the machine base).
    pub vmax: f64,
    /// Valve lower limit VMIN.
    pub vmin: f64,
    /// Lead time constant T2 (s) of the reheater lead–lag.
    pub t2_s: f64,
    /// Lag time constant T3 (s).
    pub t3_s: f64,
    /// Turbine damping Dt (pu power / pu speed).
    pub dt: f64,
}

impl Tgov1Params {
    /// The TGOV1 of all four machines of Kundur's two-area case as ANDES 2.0.0 ships it
    /// (`andes/cases/kundur/kundur_full.dyr`): `0.05 0.49 33 0.4 2.1 7 0`.
    pub fn kundur_two_area() -> Self {
        Self {
            r: 0.05,
            t1_s: 0.49,
            vmax: 33.0,
            vmin: 0.4,
            t2_s: 2.1,
            t3_s: 7.0,
            dt: 0.0,
        }
    }
}

/// PSS/E TGOV1.
#[derive(Debug, Clone)]
pub struct Tgov1 {
    p: Tgov1Params,
    inv_r: f64,
    valve: Lag,
    reheat: LeadLag,
    p_ref_pu: f64,
    valve_pu: f64,
}

impl Tgov1 {
    /// Builds the governor for a fixed step; call [`Tgov1::init`] before use.
    pub fn new(p: Tgov1Params, step_s: f64) -> Result<Self, ControlError> {
        const B: &str = "TGOV1";
        check_positive(B, "R", p.r)?;
        check_positive(B, "T1", p.t1_s)?;
        check_positive(B, "T3", p.t3_s)?;
        check_nonneg(B, "T2", p.t2_s)?;
        check_nonneg(B, "Dt", p.dt)?;
        check_limits(B, "VMIN/VMAX", p.vmin, p.vmax)?;
        Ok(Self {
            inv_r: 1.0 / p.r,
            valve: Lag::new(
                1.0,
                p.t1_s,
                LimitKind::NonWindup {
                    min: p.vmin,
                    max: p.vmax,
                },
                step_s,
            )?,
            reheat: LeadLag::new(1.0, p.t2_s, p.t3_s, step_s)?,
            p,
            p_ref_pu: 0.0,
            valve_pu: 0.0,
        })
    }

    /// Steady state delivering `pm_pu` at nominal speed: valve and reheater at Pm0,
    /// Pref = Pm0. Errors if Pm0 is outside [VMIN, VMAX].
    pub fn init(&mut self, pm_pu: f64) -> Result<(), ControlError> {
        check_within("TGOV1", "valve", pm_pu, self.p.vmin, self.p.vmax)?;
        self.valve_pu = self.valve.init_input(pm_pu);
        self.reheat.init_input(pm_pu);
        self.p_ref_pu = pm_pu;
        Ok(())
    }

    /// Advances one step with the speed deviation at the new time; returns Pm (pu).
    #[inline]
    pub fn step(&mut self, d_omega_pu: f64) -> f64 {
        self.valve_pu = self.valve.step(self.p_ref_pu - d_omega_pu * self.inv_r);
        self.reheat.step(self.valve_pu) - self.p.dt * d_omega_pu
    }

    /// Valve position (pu power).
    pub fn valve_pu(&self) -> f64 {
        self.valve_pu
    }

    /// Load reference Pref = VREF/R (pu power).
    pub fn p_ref_pu(&self) -> f64 {
        self.p_ref_pu
    }

    /// Sets the load reference.
    pub fn set_p_ref_pu(&mut self, p_ref_pu: f64) {
        self.p_ref_pu = p_ref_pu;
    }
}
