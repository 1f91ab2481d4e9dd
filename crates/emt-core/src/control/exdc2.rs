//! PSS/E EXDC2: the IEEE 1992 type DC2A field-controlled DC commutator exciter (IEEE Std
//! 421.5-2005 §5.2, Fig. 5-2; PSS/E Model Library "EXDC2").
//!
//! ```text
//!  ET ─► 1/(1+sTR) ─► VC          VRMAX·ET
//!                      │             ┌─
//!  VREF ─►(Σ)─► (1+sTC)/(1+sTB) ─► KA/(1+sTA) ─► VR ─►(Σ)─► 1/(sTE) ─┬─► EFD
//!         −VC, −VF                    ─┘               −VFE            │
//!                                   VRMIN·ET      VFE = (KE + SE(EFD))·EFD
//!  VF ◄── sKF/(1+sTF1) ◄───────────────────────────────────────────────┘
//! ```
//!
//! The regulator's limits are proportional to the terminal voltage ET (the regulator is fed
//! from the generator bus; this is what distinguishes DC2A from DC1A) and non-windup.
//! Not modelled: load compensation (VC is ET), the PSS and UEL/OEL inputs, and PSS/E's
//! `Switch` constant (documented as not implemented by PSS/E itself; ANDES's ESDC2A notes the
//! same). There is no limit on EFD (DC2A has none).

use super::blocks::{Lag, LeadLag, LimitKind, Washout};
use super::saturation::SaturationCurve;
use super::{ControlError, check_limits, check_nonneg, check_positive, check_within};

/// PSS/E EXDC2 parameters (the DYR record's constants, in its order).
#[derive(Debug, Clone, PartialEq)]
pub struct Exdc2Params {
    /// Voltage transducer time constant TR (s); 0 bypasses the transducer.
    pub tr_s: f64,
    /// Regulator gain KA.
    pub ka: f64,
    /// Regulator time constant TA (s); 0 makes the regulator a pure (limited) gain.
    pub ta_s: f64,
    /// Lead–lag lag time constant TB (s); 0 (with TC = 0) bypasses the lead–lag.
    pub tb_s: f64,
    /// Lead–lag lead time constant TC (s).
    pub tc_s: f64,
    /// Regulator upper limit VRMAX, multiplied by the terminal voltage.
    pub vrmax: f64,
    /// Regulator lower limit VRMIN, multiplied by the terminal voltage.
    pub vrmin: f64,
    /// Exciter constant KE; 0 means "computed at initialization so that VR starts at 0"
    /// (PSS/E's rule for self-excited DC exciters: KE = −SE(EFD0)).
    pub ke: f64,
    /// Exciter time constant TE (s).
    pub te_s: f64,
    /// Rate feedback gain KF.
    pub kf: f64,
    /// Rate feedback time constant TF1 (s).
    pub tf1_s: f64,
    /// Exciter saturation SE(EFD), see [`SaturationCurve::exciter_quadratic`].
    pub saturation: SaturationCurve,
}

impl Exdc2Params {
    /// The EXDC2 of all four machines of Kundur's two-area case as ANDES 2.0.0 ships it
    /// (`andes/cases/kundur/kundur_full.dyr`): `0.02 20 0.02 1 1 5.2 -4.16 1 0.83 0.0754
    /// 1.246 0 0 0 1 1`. Its saturation points (0, 0) and (1, 1) give no saturation (E1·SE(E1)
    /// = 0, as ANDES reads them).
    pub fn kundur_two_area() -> Result<Self, ControlError> {
        Ok(Self {
            tr_s: 0.02,
            ka: 20.0,
            ta_s: 0.02,
            tb_s: 1.0,
            tc_s: 1.0,
            vrmax: 5.2,
            vrmin: -4.16,
            ke: 1.0,
            te_s: 0.83,
            kf: 0.0754,
            tf1_s: 1.246,
            saturation: SaturationCurve::exciter_quadratic(0.0, 0.0, 1.0, 1.0)?,
        })
    }
}

/// PSS/E EXDC2 (IEEE DC2A).
#[derive(Debug, Clone)]
pub struct Exdc2 {
    p: Exdc2Params,
    transducer: Lag,
    lead_lag: LeadLag,
    // KA/(1 + sTA), trapezoidal, with limits that move with ET (so not a `Lag`).
    reg_a: f64,
    reg_b: f64,
    reg_in_prev: f64,
    half_step_over_te: f64,
    rate_feedback: Washout,
    // KE in use: the parameter, or −SE(EFD0) when it is 0.
    ke_eff: f64,
    v_ref_pu: f64,
    vr_pu: f64,
    efd_pu: f64,
    // SE(EFD) at the present EFD (one curve evaluation per step).
    se_pu: f64,
    vf_pu: f64,
}

impl Exdc2 {
    /// Builds the exciter for a fixed step; call [`Exdc2::init`] before use.
    pub fn new(p: Exdc2Params, step_s: f64) -> Result<Self, ControlError> {
        const B: &str = "EXDC2";
        check_positive(B, "KA", p.ka)?;
        check_positive(B, "TE", p.te_s)?;
        check_positive(B, "TF1", p.tf1_s)?;
        for (name, v) in [
            ("TR", p.tr_s),
            ("TA", p.ta_s),
            ("TB", p.tb_s),
            ("TC", p.tc_s),
            ("KF", p.kf),
        ] {
            check_nonneg(B, name, v)?;
        }
        if !p.ke.is_finite() {
            return Err(ControlError::BadParameter {
                block: B,
                name: "KE",
                value: p.ke,
                why: "must be finite",
            });
        }
        check_limits(B, "VRMIN/VRMAX", p.vrmin, p.vrmax)?;
        check_positive(B, "step", step_s)?;
        let (reg_a, reg_b) = if p.ta_s == 0.0 {
            (0.0, 0.0)
        } else {
            (
                (2.0 * p.ta_s - step_s) / (2.0 * p.ta_s + step_s),
                p.ka * step_s / (2.0 * p.ta_s + step_s),
            )
        };
        Ok(Self {
            transducer: Lag::new(1.0, p.tr_s, LimitKind::None, step_s)?,
            lead_lag: LeadLag::new(1.0, p.tc_s, p.tb_s, step_s)?,
            reg_a,
            reg_b,
            reg_in_prev: 0.0,
            half_step_over_te: 0.5 * step_s / p.te_s,
            rate_feedback: Washout::new(p.kf / p.tf1_s, p.tf1_s, step_s)?,
            ke_eff: p.ke,
            p,
            v_ref_pu: 0.0,
            vr_pu: 0.0,
            efd_pu: 0.0,
            se_pu: 0.0,
            vf_pu: 0.0,
        })
    }

    /// Steady state for field voltage `efd_pu` at terminal voltage `vt_pu`:
    /// `VR0 = (KE + SE(EFD0))·EFD0` (with KE = 0, KE is set to −SE(EFD0) so VR0 = 0), every
    /// block at its input, VREF = ET + VR0/KA. Errors if VR0 is outside
    /// [VRMIN·ET, VRMAX·ET].
    pub fn init(&mut self, efd_pu: f64, vt_pu: f64) -> Result<(), ControlError> {
        if !(vt_pu.is_finite() && vt_pu > 0.0 && efd_pu.is_finite()) {
            return Err(ControlError::LimitViolated {
                block: "EXDC2",
                signal: "ET",
                value: vt_pu,
                min: 0.0,
                max: f64::INFINITY,
            });
        }
        let se = self.p.saturation.value(efd_pu);
        self.ke_eff = if self.p.ke == 0.0 { -se } else { self.p.ke };
        let vr = (self.ke_eff + se) * efd_pu;
        check_within(
            "EXDC2",
            "VR",
            vr,
            self.p.vrmin * vt_pu,
            self.p.vrmax * vt_pu,
        )?;
        let x = vr / self.p.ka;
        self.transducer.init_input(vt_pu);
        self.lead_lag.init_input(x);
        self.reg_in_prev = x;
        self.rate_feedback.init_input(efd_pu);
        self.v_ref_pu = vt_pu + x;
        self.vr_pu = vr;
        self.efd_pu = efd_pu;
        self.se_pu = se;
        self.vf_pu = 0.0;
        Ok(())
    }

    /// Advances one step with the terminal voltage at the new time; returns EFD.
    #[inline]
    pub fn step(&mut self, vt_pu: f64) -> f64 {
        let vc = self.transducer.step(vt_pu);
        // The rate feedback enters with the previous step's value (a one-step delay, 50 µs
        // against TF1 ~ 1 s), as in AC1A.
        let x = self.lead_lag.step(self.v_ref_pu - vc - self.vf_pu);
        let vr_free = if self.reg_b == 0.0 {
            self.p.ka * x
        } else {
            self.reg_a * self.vr_pu + self.reg_b * (x + self.reg_in_prev)
        };
        self.reg_in_prev = x;
        // Non-windup: the state itself is held at the ET-scaled limit.
        let vr = vr_free.clamp(self.p.vrmin * vt_pu, self.p.vrmax * vt_pu);
        // TE·dEFD/dt = VR − (KE + SE(EFD))·EFD: trapezoidal, the saturated feedback
        // linearized about the old EFD (AC1A's scheme).
        let efd = self.efd_pu;
        let vfe_old = (self.ke_eff + self.se_pu) * efd;
        let slope = self.ke_eff + self.p.saturation.d_x_times_s_given(efd, self.se_pu);
        let k = self.half_step_over_te;
        let d_efd = k * (vr + self.vr_pu - 2.0 * vfe_old) / (1.0 + k * slope);
        self.vr_pu = vr;
        self.efd_pu = efd + d_efd;
        self.se_pu = self.p.saturation.value(self.efd_pu);
        self.vf_pu = self.rate_feedback.step(self.efd_pu);
        self.efd_pu
    }

    /// VREF (pu).
    pub fn v_ref_pu(&self) -> f64 {
        self.v_ref_pu
    }

    /// Changes VREF.
    pub fn set_v_ref_pu(&mut self, v_ref_pu: f64) {
        self.v_ref_pu = v_ref_pu;
    }

    /// The regulator output VR after its limits (pu).
    pub fn vr_pu(&self) -> f64 {
        self.vr_pu
    }

    /// The exciter constant in use: KE, or −SE(EFD0) when KE was given as 0.
    pub fn ke_in_use(&self) -> f64 {
        self.ke_eff
    }
}
