//! Saturation functions through two points, as IEEE Std 421.5 gives exciter saturation
//! (`SE(VE1)`, `SE(VE2)`) and PSS/E gives machine saturation (`S(1.0)`, `S(1.2)`).

use super::ControlError;

/// A saturation function `S(x)` fitted through two points `(x1, S1)`, `(x2, S2)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SaturationCurve {
    /// No saturation, `S(x) = 0`.
    None,
    /// `S(x) = A·exp(B·x)` (the form PSCAD and many AC exciter data sheets use).
    Exponential {
        /// Factor A.
        a: f64,
        /// Exponent B (per unit of x).
        b: f64,
    },
    /// `S(x) = B·(x − A)²/x` for `x > A`, else 0 (the PSS/E quadratic form).
    Quadratic {
        /// Threshold A.
        a: f64,
        /// Factor B.
        b: f64,
    },
}

impl SaturationCurve {
    /// The exponential curve through `(x1, s1)` and `(x2, s2)`; both `s` zero gives `None`.
    pub fn exponential(x1: f64, s1: f64, x2: f64, s2: f64) -> Result<Self, ControlError> {
        if s1 == 0.0 && s2 == 0.0 {
            return Ok(Self::None);
        }
        Self::check_points(x1, s1, x2, s2)?;
        let b = (s1 / s2).ln() / (x1 - x2);
        let a = s1 / (b * x1).exp();
        Ok(Self::Exponential { a, b })
    }

    /// The PSS/E quadratic curve through `(x1, s1)` and `(x2, s2)` (x2 > x1, s2 > s1 > 0); both
    /// `s` zero gives `None`. For machine data these are `(1.0, S(1.0))`, `(1.2, S(1.2))`.
    pub fn quadratic(x1: f64, s1: f64, x2: f64, s2: f64) -> Result<Self, ControlError> {
        if s1 == 0.0 && s2 == 0.0 {
            return Ok(Self::None);
        }
        Self::check_points(x1, s1, x2, s2)?;
        // s·x = B(x − A)²  ⇒  √(s2 x2 / s1 x1) = (x2 − A)/(x1 − A).
        let r = ((s2 * x2) / (s1 * x1)).sqrt();
        let a = (x2 - r * x1) / (1.0 - r);
        let b = s1 * x1 / (x1 - a).powi(2);
        if !(a.is_finite() && b.is_finite()) || a >= x1 {
            return Err(ControlError::BadParameter {
                block: "saturation",
                name: "S(x1), S(x2)",
                value: s2,
                why: "no quadratic curve through these points",
            });
        }
        Ok(Self::Quadratic { a, b })
    }

    /// The PSS/E quadratic exciter saturation `SE(EFD)` of the DC exciters (EXDC2, IEEEX1)
    /// from their `E1, SE(E1), E2, SE(E2)` constants, the points in either order.
    ///
    /// A point with `E·SE(E) = 0` gives no saturation at all, as ANDES 2.0.0 reads these
    /// constants (`ExcQuadSat`: B = 0 when `√(E1·SE1/(E2·SE2))` is 0): data sets write
    /// `0 0 1 1` or `0 0 0 0` for "none". (Read literally, the quadratic through (0, 0) and
    /// (1, 1) is SE(EFD) = EFD, which would need VR0 = EFD0·(1 + EFD0) ≈ 5.5 at Kundur's
    /// two-area operating point, beyond its VRMAX of 5.2: that reading cannot be meant.)
    pub fn exciter_quadratic(e1: f64, se1: f64, e2: f64, se2: f64) -> Result<Self, ControlError> {
        if [e1, se1, e2, se2].iter().any(|v| !v.is_finite()) {
            return Err(ControlError::BadParameter {
                block: "saturation",
                name: "E1, SE(E1), E2, SE(E2)",
                value: f64::NAN,
                why: "must be finite",
            });
        }
        if e1 * se1 == 0.0 || e2 * se2 == 0.0 {
            return Ok(Self::None);
        }
        let (lo, hi) = if e1 < e2 {
            ((e1, se1), (e2, se2))
        } else {
            ((e2, se2), (e1, se1))
        };
        Self::quadratic(lo.0, lo.1, hi.0, hi.1)
    }

    fn check_points(x1: f64, s1: f64, x2: f64, s2: f64) -> Result<(), ControlError> {
        let ok = [x1, s1, x2, s2].iter().all(|v| v.is_finite() && *v > 0.0) && x1 != x2 && s1 != s2;
        let increasing = (x2 - x1) * (s2 - s1) > 0.0;
        if ok && increasing {
            Ok(())
        } else {
            Err(ControlError::BadParameter {
                block: "saturation",
                name: "points",
                value: s1,
                why: "needs two distinct positive points with S increasing in x",
            })
        }
    }

    /// `S(x)`; zero for `x <= 0`.
    pub fn value(&self, x: f64) -> f64 {
        if x <= 0.0 {
            return 0.0;
        }
        match *self {
            SaturationCurve::None => 0.0,
            SaturationCurve::Exponential { a, b } => a * (b * x).exp(),
            SaturationCurve::Quadratic { a, b } => {
                if x > a {
                    b * (x - a) * (x - a) / x
                } else {
                    0.0
                }
            }
        }
    }

    /// `d(x·S(x))/dx` given `s = S(x)` already evaluated (saves the exponential).
    pub fn d_x_times_s_given(&self, x: f64, s: f64) -> f64 {
        if x <= 0.0 {
            return 0.0;
        }
        match *self {
            SaturationCurve::None => 0.0,
            SaturationCurve::Exponential { b, .. } => s * (1.0 + b * x),
            SaturationCurve::Quadratic { a, b } => {
                if x > a {
                    2.0 * b * (x - a)
                } else {
                    0.0
                }
            }
        }
    }

    /// `d(x·S(x))/dx`, used to linearize saturated feedback inside an implicit step.
    pub fn d_x_times_s(&self, x: f64) -> f64 {
        if x <= 0.0 {
            return 0.0;
        }
        match *self {
            SaturationCurve::None => 0.0,
            SaturationCurve::Exponential { a, b } => a * (b * x).exp() * (1.0 + b * x),
            SaturationCurve::Quadratic { a, b } => {
                if x > a {
                    2.0 * b * (x - a)
                } else {
                    0.0
                }
            }
        }
    }
}
