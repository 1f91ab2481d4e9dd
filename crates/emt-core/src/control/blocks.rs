//! The elementary blocks. Each holds its coefficients (precomputed for the step) and its state.

use super::{ControlError, check_limits, check_nonneg, check_positive};

/// How a block's output limits act (IEEE Std 421.5 Annex E).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LimitKind {
    /// No limit.
    None,
    /// The output is clipped but the state keeps integrating (winds up).
    Windup {
        /// Lower limit.
        min: f64,
        /// Upper limit.
        max: f64,
    },
    /// The state itself is held at the limit, so the block leaves it as soon as the input
    /// reverses.
    NonWindup {
        /// Lower limit.
        min: f64,
        /// Upper limit.
        max: f64,
    },
}

impl LimitKind {
    fn validate(self, block: &'static str) -> Result<(), ControlError> {
        match self {
            LimitKind::None => Ok(()),
            LimitKind::Windup { min, max } | LimitKind::NonWindup { min, max } => {
                check_limits(block, "limits", min, max)
            }
        }
    }

    /// The state after a step to `x`: held at the limits only when they are non-windup.
    #[inline]
    fn hold(self, x: f64) -> f64 {
        match self {
            LimitKind::NonWindup { min, max } => x.clamp(min, max),
            LimitKind::None | LimitKind::Windup { .. } => x,
        }
    }

    /// The output for state `x`. An unlimited block skips the clamp (with infinite bounds it
    /// returned `x` unchanged, NaN included), and a non-windup state, already held, is not
    /// clamped a second time: the clamps sit on the exciter's path to EFD within the step.
    #[inline]
    fn clip(self, x: f64) -> f64 {
        match self {
            LimitKind::Windup { min, max } => x.clamp(min, max),
            LimitKind::None | LimitKind::NonWindup { .. } => x,
        }
    }

    fn bounds(self) -> (f64, f64) {
        match self {
            LimitKind::None => (f64::NEG_INFINITY, f64::INFINITY),
            LimitKind::Windup { min, max } | LimitKind::NonWindup { min, max } => (min, max),
        }
    }
}

/// `y = K/(T s) · u`, i.e. `dy/dt = K·u/T`, trapezoidal.
#[derive(Debug, Clone)]
pub struct Integrator {
    half_gain_step: f64,
    limits: LimitKind,
    state: f64,
    u_prev: f64,
}

impl Integrator {
    /// An integrator with gain `gain` and time constant `t_s` (> 0).
    pub fn new(gain: f64, t_s: f64, limits: LimitKind, step_s: f64) -> Result<Self, ControlError> {
        check_positive("integrator", "T", t_s)?;
        check_positive("integrator", "step", step_s)?;
        limits.validate("integrator")?;
        Ok(Self {
            half_gain_step: 0.5 * gain * step_s / t_s,
            limits,
            state: 0.0,
            u_prev: 0.0,
        })
    }

    /// Steady state: output `y` with zero input.
    pub fn init(&mut self, y: f64) {
        self.state = y;
        self.u_prev = 0.0;
    }

    /// Advances one step with the input at the new time; returns the output at the new time.
    #[inline]
    pub fn step(&mut self, u: f64) -> f64 {
        self.state = self
            .limits
            .hold(self.state + self.half_gain_step * (u + self.u_prev));
        self.u_prev = u;
        self.limits.clip(self.state)
    }

    /// The output at the current time.
    pub fn output(&self) -> f64 {
        let (lo, hi) = self.limits.bounds();
        self.state.clamp(lo, hi)
    }
}

/// `y = K/(1 + T s) · u`, trapezoidal; `T = 0` makes it a pure gain.
#[derive(Debug, Clone)]
pub struct Lag {
    gain: f64,
    a: f64,
    b: f64,
    limits: LimitKind,
    state: f64,
    u_prev: f64,
}

impl Lag {
    /// A first-order lag with gain `gain` and time constant `t_s` (>= 0).
    pub fn new(gain: f64, t_s: f64, limits: LimitKind, step_s: f64) -> Result<Self, ControlError> {
        check_nonneg("lag", "T", t_s)?;
        check_positive("lag", "step", step_s)?;
        limits.validate("lag")?;
        let (a, b) = if t_s == 0.0 {
            (0.0, 0.0)
        } else {
            (
                (2.0 * t_s - step_s) / (2.0 * t_s + step_s),
                gain * step_s / (2.0 * t_s + step_s),
            )
        };
        Ok(Self {
            gain,
            a,
            b,
            limits,
            state: 0.0,
            u_prev: 0.0,
        })
    }

    /// Steady state for input `u`; returns the output `K·u` (unclipped: the caller checks limits).
    pub fn init_input(&mut self, u: f64) -> f64 {
        self.u_prev = u;
        self.state = self.gain * u;
        self.state
    }

    /// Advances one step with the input at the new time; returns the output at the new time.
    #[inline]
    pub fn step(&mut self, u: f64) -> f64 {
        let x = if self.b == 0.0 {
            self.gain * u
        } else {
            self.a * self.state + self.b * (u + self.u_prev)
        };
        self.u_prev = u;
        self.state = self.limits.hold(x);
        self.limits.clip(self.state)
    }

    /// The output at the current time.
    pub fn output(&self) -> f64 {
        let (lo, hi) = self.limits.bounds();
        self.state.clamp(lo, hi)
    }
}

/// `y = K (1 + Ta s)/(1 + Tb s) · u`, trapezoidal, as `y = K[(Ta/Tb) u + (1 − Ta/Tb) x]` with
/// `x` a unit lag of `u` with `Tb`.
#[derive(Debug, Clone)]
pub struct LeadLag {
    direct: f64,
    through_lag: f64,
    lag: Lag,
}

impl LeadLag {
    /// A lead–lag; `tb_s = 0` is allowed only with `ta_s = 0` (a pure gain).
    pub fn new(gain: f64, ta_s: f64, tb_s: f64, step_s: f64) -> Result<Self, ControlError> {
        check_nonneg("lead-lag", "Ta", ta_s)?;
        check_nonneg("lead-lag", "Tb", tb_s)?;
        if tb_s == 0.0 {
            if ta_s != 0.0 {
                return Err(ControlError::BadParameter {
                    block: "lead-lag",
                    name: "Tb",
                    value: tb_s,
                    why: "Tb = 0 with Ta > 0 is an improper (pure derivative) block",
                });
            }
            return Ok(Self {
                direct: gain,
                through_lag: 0.0,
                lag: Lag::new(1.0, 0.0, LimitKind::None, step_s)?,
            });
        }
        let ratio = ta_s / tb_s;
        Ok(Self {
            direct: gain * ratio,
            through_lag: gain * (1.0 - ratio),
            lag: Lag::new(1.0, tb_s, LimitKind::None, step_s)?,
        })
    }

    /// Steady state for input `u`; returns the output `K·u`.
    pub fn init_input(&mut self, u: f64) -> f64 {
        let x = self.lag.init_input(u);
        self.direct * u + self.through_lag * x
    }

    /// Advances one step with the input at the new time; returns the output at the new time.
    #[inline]
    pub fn step(&mut self, u: f64) -> f64 {
        let x = self.lag.step(u);
        self.direct * u + self.through_lag * x
    }
}

/// `y = K·T s/(1 + T s) · u`, trapezoidal.
#[derive(Debug, Clone)]
pub struct Washout {
    gain: f64,
    lag: Lag,
}

impl Washout {
    /// A washout with gain `gain` and time constant `t_s` (> 0).
    pub fn new(gain: f64, t_s: f64, step_s: f64) -> Result<Self, ControlError> {
        check_positive("washout", "T", t_s)?;
        Ok(Self {
            gain,
            lag: Lag::new(1.0, t_s, LimitKind::None, step_s)?,
        })
    }

    /// Steady state for a constant input `u` (output 0).
    pub fn init_input(&mut self, u: f64) {
        self.lag.init_input(u);
    }

    /// Advances one step with the input at the new time; returns the output at the new time.
    #[inline]
    pub fn step(&mut self, u: f64) -> f64 {
        let x = self.lag.step(u);
        self.gain * (u - x)
    }
}

/// Follows its input with the rate of change limited to `[−down, up]` per second.
#[derive(Debug, Clone)]
pub struct RateLimiter {
    max_rise: f64,
    max_fall: f64,
    y: f64,
}

impl RateLimiter {
    /// Rate limits in units per second, both > 0.
    pub fn new(up_per_s: f64, down_per_s: f64, step_s: f64) -> Result<Self, ControlError> {
        check_positive("rate limiter", "up", up_per_s)?;
        check_positive("rate limiter", "down", down_per_s)?;
        Ok(Self {
            max_rise: up_per_s * step_s,
            max_fall: down_per_s * step_s,
            y: 0.0,
        })
    }

    /// Steady state at `y`.
    pub fn init(&mut self, y: f64) {
        self.y = y;
    }

    /// Advances one step; returns the output at the new time.
    #[inline]
    pub fn step(&mut self, u: f64) -> f64 {
        self.y += (u - self.y).clamp(-self.max_fall, self.max_rise);
        self.y
    }
}

/// Zero inside `[−width, width]`, the input shifted towards zero by `width` outside (so the
/// output is continuous, no step at the band's edge).
#[derive(Debug, Clone, Copy)]
pub struct DeadBand {
    width: f64,
}

impl DeadBand {
    /// A dead band of half-width `width` (>= 0).
    pub fn new(width: f64) -> Result<Self, ControlError> {
        check_nonneg("dead band", "width", width)?;
        Ok(Self { width })
    }

    /// The output for input `u`.
    ///
    /// Branch-free: around steady state the speed deviation changes sign at random, and the
    /// if-chain's mispredictions cost more than both sides. The same result bit for bit:
    /// outside the band one side is +0 and adds exactly; inside both are ±0 and one of them
    /// is +0, so the sum is +0 as the if-chain's 0.0; a NaN input gives 0.0 in both (`max`
    /// and `min` ignore NaN) — tested in `dead_band_matches_the_if_chain`.
    #[inline]
    pub fn apply(&self, u: f64) -> f64 {
        (u - self.width).max(0.0) + (u + self.width).min(0.0)
    }
}

/// The smaller of two signals (an LV gate).
pub fn min(a: f64, b: f64) -> f64 {
    a.min(b)
}

/// The larger of two signals (an HV gate).
pub fn max(a: f64, b: f64) -> f64 {
    a.max(b)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn if_chain(width: f64, u: f64) -> f64 {
        if u > width {
            u - width
        } else if u < -width {
            u + width
        } else {
            0.0
        }
    }

    #[test]
    fn dead_band_matches_the_if_chain() {
        let widths: [f64; 6] = [0.0, -0.0, 1e-300, 2e-4, 0.5, 3.0];
        let mut inputs = vec![
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
        ];
        for w in widths {
            for x in [
                w,
                -w,
                w.next_up(),
                w.next_down(),
                (-w).next_up(),
                (-w).next_down(),
            ] {
                inputs.push(x);
            }
        }
        let mut x = 0.123_f64;
        for _ in 0..2000 {
            // A cheap deterministic spread of magnitudes and signs.
            x = (x * 7919.0 + 0.37).fract();
            let u = (x - 0.5) * 10f64.powi((x * 20.0) as i32 - 14);
            inputs.push(u);
        }
        for w in widths {
            let band = DeadBand::new(w).expect("valid width");
            for &u in &inputs {
                let (got, want) = (band.apply(u), if_chain(w, u));
                assert_eq!(got.to_bits(), want.to_bits(), "width {w:e}, input {u:e}");
            }
        }
    }

    #[test]
    fn limits_hold_and_clip() {
        let nw = LimitKind::NonWindup {
            min: -1.0,
            max: 2.0,
        };
        let w = LimitKind::Windup {
            min: -1.0,
            max: 2.0,
        };
        assert_eq!(nw.hold(3.0), 2.0);
        assert_eq!(nw.clip(1.5), 1.5);
        assert_eq!(w.hold(3.0), 3.0);
        assert_eq!(w.clip(3.0), 2.0);
        assert_eq!(LimitKind::None.hold(1e300), 1e300);
        assert!(LimitKind::None.clip(f64::NAN).is_nan());
    }
}
