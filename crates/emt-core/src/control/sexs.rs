//! PSS/E SEXS: the simplified excitation system (PSS/E Model Library "SEXS"; the structure
//! of IEEE Std 421.5's simplified models: transient gain reduction, then the exciter).
//!
//! ```text
//!                                                   EMAX
//!                                                 ┌─
//!  VREF −(Σ)──► (1 + s·TA)/(1 + s·TB) ──► K/(1 + s·TE) ──► EFD
//!        ET                                      ─┘
//!                                               EMIN
//! ```
//!
//! PSS/E gives the lead as the ratio TA/TB; the case format as TA itself. The output limits
//! are non-windup and fixed (not scaled by ET: that is SCRX's bus-fed variant). TE = 0 makes
//! the second block a pure limited gain. Not modelled: the PSS, UEL and OEL inputs.

use super::blocks::{Lag, LeadLag, LimitKind};
use super::{ControlError, check_limits, check_nonneg, check_positive, check_within};

/// PSS/E SEXS parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct SexsParams {
    /// Lead–lag ratio TA/TB.
    pub ta_over_tb: f64,
    /// Lead–lag lag time constant TB (s).
    pub tb_s: f64,
    /// Gain K.
    pub k: f64,
    /// Exciter time constant TE (s); 0 for none.
    pub te_s: f64,
    /// Output lower limit EMIN.
    pub emin: f64,
    /// Output upper limit EMAX.
    pub emax: f64,
}

/// PSS/E SEXS.
#[derive(Debug, Clone)]
pub struct Sexs {
    p: SexsParams,
    lead_lag: LeadLag,
    exciter: Lag,
    v_ref_pu: f64,
}

impl Sexs {
    /// Builds the exciter for a fixed step; call [`Sexs::init`] before use.
    pub fn new(p: SexsParams, step_s: f64) -> Result<Self, ControlError> {
        const B: &str = "SEXS";
        check_positive(B, "TB", p.tb_s)?;
        check_nonneg(B, "TA/TB", p.ta_over_tb)?;
        check_positive(B, "K", p.k)?;
        check_nonneg(B, "TE", p.te_s)?;
        check_limits(B, "EMIN/EMAX", p.emin, p.emax)?;
        Ok(Self {
            lead_lag: LeadLag::new(1.0, p.ta_over_tb * p.tb_s, p.tb_s, step_s)?,
            exciter: Lag::new(
                p.k,
                p.te_s,
                LimitKind::NonWindup {
                    min: p.emin,
                    max: p.emax,
                },
                step_s,
            )?,
            p,
            v_ref_pu: 0.0,
        })
    }

    /// Steady state for `efd_pu` at terminal voltage `vt_pu`: VREF = ET + EFD0/K. Errors if
    /// EFD0 is outside [EMIN, EMAX].
    pub fn init(&mut self, efd_pu: f64, vt_pu: f64) -> Result<(), ControlError> {
        check_within("SEXS", "EFD", efd_pu, self.p.emin, self.p.emax)?;
        let x = efd_pu / self.p.k;
        self.lead_lag.init_input(x);
        self.exciter.init_input(x);
        self.v_ref_pu = vt_pu + x;
        Ok(())
    }

    /// Advances one step with the terminal voltage at the new time; returns EFD.
    #[inline]
    pub fn step(&mut self, vt_pu: f64) -> f64 {
        self.exciter.step(self.lead_lag.step(self.v_ref_pu - vt_pu))
    }

    /// VREF (pu).
    pub fn v_ref_pu(&self) -> f64 {
        self.v_ref_pu
    }

    /// Changes VREF.
    pub fn set_v_ref_pu(&mut self, v_ref_pu: f64) {
        self.v_ref_pu = v_ref_pu;
    }
}
