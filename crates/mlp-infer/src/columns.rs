//! The names of a model's inputs (PMU quantities at a lag) and outputs (rotor state at a lead).

/// Quantities in one PMU report (Table 5.12 of the thesis).
pub const COLUMN_COUNT: usize = 30;

/// One PMU report: the 30 quantities in the order of [`COLUMNS`].
pub type Report<T> = [T; COLUMN_COUNT];

/// The report's columns, in the canonical order of `docs/model-format.md`: signal
/// (`v_bus2000, i_tl1, i_tl2, i_tl3, i_load`), then phase `a, b, c`, magnitude before angle.
pub const COLUMNS: [&str; COLUMN_COUNT] = [
    "v_bus2000_a_mag_pu",
    "v_bus2000_a_ang_rad",
    "v_bus2000_b_mag_pu",
    "v_bus2000_b_ang_rad",
    "v_bus2000_c_mag_pu",
    "v_bus2000_c_ang_rad",
    "i_tl1_a_mag_pu",
    "i_tl1_a_ang_rad",
    "i_tl1_b_mag_pu",
    "i_tl1_b_ang_rad",
    "i_tl1_c_mag_pu",
    "i_tl1_c_ang_rad",
    "i_tl2_a_mag_pu",
    "i_tl2_a_ang_rad",
    "i_tl2_b_mag_pu",
    "i_tl2_b_ang_rad",
    "i_tl2_c_mag_pu",
    "i_tl2_c_ang_rad",
    "i_tl3_a_mag_pu",
    "i_tl3_a_ang_rad",
    "i_tl3_b_mag_pu",
    "i_tl3_b_ang_rad",
    "i_tl3_c_mag_pu",
    "i_tl3_c_ang_rad",
    "i_load_a_mag_pu",
    "i_load_a_ang_rad",
    "i_load_b_mag_pu",
    "i_load_b_ang_rad",
    "i_load_c_mag_pu",
    "i_load_c_ang_rad",
];

/// The same phasors in rectangular form, derived by the estimator from each pushed report:
/// `RECT_COLUMNS[c]` is `COLUMNS[c]` with `_mag_pu` → `_re_pu` (mag·cos ang) and `_ang_rad` →
/// `_im_pu` (mag·sin ang). A net may read them like the polar columns, at any lag; they do not
/// jump when an angle wraps at ±π, which is why they train better.
pub const RECT_COLUMNS: [&str; COLUMN_COUNT] = [
    "v_bus2000_a_re_pu",
    "v_bus2000_a_im_pu",
    "v_bus2000_b_re_pu",
    "v_bus2000_b_im_pu",
    "v_bus2000_c_re_pu",
    "v_bus2000_c_im_pu",
    "i_tl1_a_re_pu",
    "i_tl1_a_im_pu",
    "i_tl1_b_re_pu",
    "i_tl1_b_im_pu",
    "i_tl1_c_re_pu",
    "i_tl1_c_im_pu",
    "i_tl2_a_re_pu",
    "i_tl2_a_im_pu",
    "i_tl2_b_re_pu",
    "i_tl2_b_im_pu",
    "i_tl2_c_re_pu",
    "i_tl2_c_im_pu",
    "i_tl3_a_re_pu",
    "i_tl3_a_im_pu",
    "i_tl3_b_re_pu",
    "i_tl3_b_im_pu",
    "i_tl3_c_re_pu",
    "i_tl3_c_im_pu",
    "i_load_a_re_pu",
    "i_load_a_im_pu",
    "i_load_b_re_pu",
    "i_load_b_im_pu",
    "i_load_c_re_pu",
    "i_load_c_im_pu",
];

/// Values the estimator keeps per report: the 30 pushed polar quantities, then the 30
/// rectangular ones derived from them (computed only when the model reads one).
pub const ROW_WIDTH: usize = 2 * COLUMN_COUNT;

/// Deepest lag a name may carry (`@t-99`).
pub const MAX_LAG: usize = 99;

/// One input of a net: a column `lag` reports ago. `column` < 30 is `COLUMNS[column]`;
/// 30 ≤ `column` < 60 is `RECT_COLUMNS[column − 30]` (the estimator's row layout, [`ROW_WIDTH`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Tap {
    pub column: u8,
    pub lag: u8,
}

impl Tap {
    /// Whether the tap reads a derived rectangular column.
    pub fn is_rectangular(self) -> bool {
        usize::from(self.column) >= COLUMN_COUNT
    }

    /// Bits of the pushed (polar) columns this tap's value comes from: its own column, or both
    /// the magnitude and the angle of a rectangular part.
    pub fn polar_mask(self) -> u32 {
        let c = u32::from(self.column);
        if self.is_rectangular() {
            let mag = (c - COLUMN_COUNT as u32) & !1;
            0b11 << mag
        } else {
            1 << c
        }
    }
}

/// What a net output is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    SinDelta,
    CosDelta,
    OmegaPu,
}

/// An output: a quantity now (`lead` 0) or one report ahead (`lead` 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OutputId {
    pub quantity: Quantity,
    pub lead: u8,
}

impl OutputId {
    /// Number of distinct outputs (3 quantities × 2 leads); also the size of an output table.
    pub const COUNT: usize = 6;

    pub fn index(self) -> usize {
        let q = match self.quantity {
            Quantity::SinDelta => 0,
            Quantity::CosDelta => 1,
            Quantity::OmegaPu => 2,
        };
        q + 3 * usize::from(self.lead)
    }

    pub fn name(self) -> &'static str {
        [
            "sin_delta",
            "cos_delta",
            "omega_pu",
            "sin_delta@t+1",
            "cos_delta@t+1",
            "omega_pu@t+1",
        ][self.index()]
    }
}

/// Why a name could not be read (the loader adds which net and position).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NameError {
    UnknownColumn,
    BadSuffix,
    LagTooDeep,
    UnknownOutput,
}

/// Splits `base@t-k`/`base@t+k`/`base@t`/`base`; returns the base and the signed offset
/// (negative = lag). `None` means there was no `@` suffix.
fn split_offset(name: &str) -> Result<(&str, Option<i32>), NameError> {
    let Some((base, suffix)) = name.split_once('@') else {
        return Ok((name, None));
    };
    let rest = suffix.strip_prefix('t').ok_or(NameError::BadSuffix)?;
    if rest.is_empty() {
        return Ok((base, Some(0)));
    }
    let (sign, digits) = match rest.as_bytes().first() {
        Some(b'-') => (-1, &rest[1..]),
        Some(b'+') => (1, &rest[1..]),
        _ => return Err(NameError::BadSuffix),
    };
    // One or two digits, no leading zero: `@t-0`, `@t-01` and `@t-100` are all rejected so each
    // offset has exactly one spelling.
    let ok = matches!(digits.len(), 1 | 2)
        && digits.bytes().all(|b| b.is_ascii_digit())
        && !digits.starts_with('0');
    if !ok {
        return Err(NameError::BadSuffix);
    }
    let value = digits
        .bytes()
        .fold(0i32, |acc, b| acc * 10 + i32::from(b - b'0'));
    Ok((base, Some(sign * value)))
}

/// Reads an input name such as `i_tl1_b_ang_rad@t-2`.
pub fn parse_input(name: &str) -> Result<Tap, NameError> {
    let (base, offset) = split_offset(name)?;
    let column = COLUMNS
        .iter()
        .chain(&RECT_COLUMNS)
        .position(|c| *c == base)
        .ok_or(NameError::UnknownColumn)?;
    let lag = match offset {
        Some(o) if o <= 0 => o.unsigned_abs() as usize,
        _ => return Err(NameError::BadSuffix),
    };
    if lag > MAX_LAG {
        return Err(NameError::LagTooDeep);
    }
    Ok(Tap {
        column: column as u8,
        lag: lag as u8,
    })
}

/// Reads an output name such as `sin_delta` or `omega_pu@t+1`.
pub fn parse_output(name: &str) -> Result<OutputId, NameError> {
    let (base, offset) = split_offset(name)?;
    let quantity = match base {
        "sin_delta" => Quantity::SinDelta,
        "cos_delta" => Quantity::CosDelta,
        "omega_pu" => Quantity::OmegaPu,
        _ => return Err(NameError::UnknownOutput),
    };
    let lead = match offset.unwrap_or(0) {
        0 => 0,
        1 => 1,
        _ => return Err(NameError::UnknownOutput),
    };
    Ok(OutputId { quantity, lead })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_follow_model_format_doc() {
        // Reference: docs/model-format.md, "Input columns" and "Lags and leads".
        assert_eq!(
            parse_input("v_bus2000_a_mag_pu@t"),
            Ok(Tap { column: 0, lag: 0 })
        );
        assert_eq!(
            parse_input("i_load_c_ang_rad@t-2"),
            Ok(Tap { column: 29, lag: 2 })
        );
        assert_eq!(
            parse_input("i_tl2_b_mag_pu@t-99"),
            Ok(Tap {
                column: 14,
                lag: 99
            })
        );
        assert_eq!(
            parse_input("v_bus2000_a_re_pu@t"),
            Ok(Tap { column: 30, lag: 0 })
        );
        assert_eq!(
            parse_input("i_load_c_im_pu@t-2"),
            Ok(Tap { column: 59, lag: 2 })
        );
        for bad in [
            "i_tl1_a_re_pu",
            "i_tl1_a_re_pu@t+1",
            "i_tl1_a_re_rad@t",
            "i_tl1_a_im_rad@t",
            "i_tl1_a_mag_pu",
            "i_tl1_a_mag_pu@t+1",
            "i_tl1_a_mag_pu@t-0",
            "x@t",
        ] {
            assert!(parse_input(bad).is_err(), "{bad}");
        }
        for bad in [
            "i_tl1_a_mag_pu@t-01",
            "i_tl1_a_mag_pu@t-100",
            "i_tl1_a_mag_pu@t- 1",
        ] {
            assert!(parse_input(bad).is_err(), "{bad}");
        }
        assert_eq!(parse_output("sin_delta").map(OutputId::index), Ok(0));
        assert_eq!(parse_output("sin_delta@t").map(OutputId::index), Ok(0));
        assert_eq!(parse_output("omega_pu@t+1").map(OutputId::index), Ok(5));
        assert!(parse_output("omega_pu@t+2").is_err());
        assert!(parse_output("delta_rad").is_err());
        for (i, c) in COLUMNS.iter().enumerate() {
            assert_eq!(
                parse_input(alloc_free_concat(c, "@t-1").as_str()).map(|t| t.column),
                Ok(i as u8)
            );
            assert_eq!(
                parse_input(alloc_free_concat(RECT_COLUMNS[i], "@t-1").as_str()).map(|t| t.column),
                Ok((COLUMN_COUNT + i) as u8)
            );
            // Each rectangular name is its polar column's, renamed as docs/model-format.md says.
            let renamed = c.replace("_mag_pu", "_re_pu").replace("_ang_rad", "_im_pu");
            assert_eq!(RECT_COLUMNS[i], renamed);
        }
    }

    #[test]
    fn rectangular_taps_depend_on_their_phasors_magnitude_and_angle() {
        // Reference: docs/model-format.md, re = mag·cos(ang), im = mag·sin(ang) of one phasor.
        let tap = |name: &str| parse_input(name).unwrap();
        let bits = |cols: &[usize]| cols.iter().fold(0u32, |m, &c| m | 1 << c);
        assert_eq!(tap("v_bus2000_a_re_pu@t").polar_mask(), bits(&[0, 1]));
        assert_eq!(tap("v_bus2000_a_im_pu@t").polar_mask(), bits(&[0, 1]));
        assert_eq!(tap("i_load_c_im_pu@t-3").polar_mask(), bits(&[28, 29]));
        assert_eq!(tap("i_tl2_b_ang_rad@t").polar_mask(), bits(&[15]));
        assert!(!tap("i_tl2_b_ang_rad@t").is_rectangular());
        assert!(tap("i_tl2_b_re_pu@t").is_rectangular());
    }

    fn alloc_free_concat(a: &str, b: &str) -> crate::short_str::Name {
        use core::fmt::Write;
        let mut s = crate::short_str::Name::new();
        write!(s, "{a}{b}").unwrap();
        s
    }
}
