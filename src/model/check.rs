//! Physical validation in one place. Every checked constructor of the model
//! calls [`require`], so an invalid physical object cannot exist and every
//! refusal reads the same way: `key = value is not allowed: must be …`.

use crate::{Error, Result};

/// The range a quantity must lie in.
#[derive(Debug, Clone, Copy)]
pub enum Bound {
    /// Finite and > 0.
    Positive,
    /// Finite and >= 0.
    NonNegative,
    /// Finite and lo < x < hi.
    Open(f64, f64),
    /// Finite and lo <= x < hi.
    ClosedOpen(f64, f64),
    /// Finite and lo <= x <= hi: a physical band (a modulus of 5e-324 Pa
    /// is a typing error, and makes every wave speed 0 and NaN follow).
    Within(f64, f64),
}

impl Bound {
    fn admits(self, x: f64) -> bool {
        x.is_finite()
            && match self {
                Bound::Positive => x > 0.0,
                Bound::NonNegative => x >= 0.0,
                Bound::Open(lo, hi) => x > lo && x < hi,
                Bound::ClosedOpen(lo, hi) => x >= lo && x < hi,
                Bound::Within(lo, hi) => x >= lo && x <= hi,
            }
    }

    fn describe(self) -> String {
        match self {
            Bound::Positive => "must be a finite number > 0".into(),
            Bound::NonNegative => "must be a finite number >= 0".into(),
            Bound::Open(lo, hi) => format!("must be > {lo} and < {hi}"),
            Bound::ClosedOpen(lo, hi) => format!("must be >= {lo} and < {hi}"),
            Bound::Within(lo, hi) => {
                // As written by hand: 2, 50, 0.01; 1e15 and 1e-12 where
                // the plain form would be long.
                let end = |x: f64| {
                    let plain = format!("{x}");
                    if plain.len() <= 5 {
                        plain
                    } else {
                        format!("{x:e}")
                    }
                };
                format!("must be between {} and {}", end(lo), end(hi))
            }
        }
    }
}

/// Origin used by model constructors; callers replace it with the file or
/// flag the value came from ([`Error::with_origin`]).
pub const MODEL: &str = "model";

/// Return `x` if it lies in `bound`, otherwise an [`Error::Invalid`] naming `key`.
pub fn require(key: &str, x: f64, bound: Bound) -> Result<f64> {
    if bound.admits(x) {
        Ok(x)
    } else {
        Err(Error::invalid(MODEL, key, fmt_value(x), bound.describe()))
    }
}

/// A value as the user would have written it (`-0` kept, NaN spelled out;
/// beyond 1e16 or below 1e-6 in exponent form: 1e300, not 301 digits).
pub fn fmt_value(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x == 0.0 && x.is_sign_negative() {
        "-0".into()
    } else if x.is_finite() && x != 0.0 && !(1e-6..1e16).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Magnitudes below this are taken as underflowed: a field so weak (a
/// range of megametres, a profile of 1e-308 m) that double precision keeps
/// no digits of it. Plots and peak lists report such a field instead of
/// drawing or ranking rounding noise.
pub const UNDERFLOW: f64 = 1e-300;

/// The largest finite |x|, if it is at least [`UNDERFLOW`]; `None` for an
/// empty, all-zero or underflowed set of values.
pub fn significant_max(values: impl IntoIterator<Item = f64>) -> Option<f64> {
    let max = values
        .into_iter()
        .filter(|x| x.is_finite())
        .fold(0.0_f64, |m, x| m.max(x.abs()));
    (max >= UNDERFLOW).then_some(max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_refuse_nan_infinity_and_edges() {
        assert!(require("k", f64::NAN, Bound::NonNegative).is_err());
        assert!(require("k", f64::INFINITY, Bound::Positive).is_err());
        assert!(require("k", 0.0, Bound::Positive).is_err());
        assert!(require("k", -0.0, Bound::Positive).is_err());
        assert_eq!(require("k", 0.0, Bound::NonNegative).unwrap(), 0.0);
        assert!(require("k", 0.5, Bound::Open(-1.0, 0.5)).is_err());
        assert!(require("k", -1.0, Bound::Open(-1.0, 0.5)).is_err());
        assert_eq!(require("k", 0.0, Bound::ClosedOpen(0.0, 1.0)).unwrap(), 0.0);
        assert!(require("k", 1.0, Bound::ClosedOpen(0.0, 1.0)).is_err());
    }

    #[test]
    fn values_read_as_written() {
        assert_eq!(fmt_value(-0.0), "-0");
        assert_eq!(fmt_value(f64::NAN), "NaN");
        assert_eq!(fmt_value(-40000000.0), "-40000000");
        assert_eq!(fmt_value(0.169), "0.169");
        assert_eq!(fmt_value(1e300), "1e300");
        assert_eq!(fmt_value(5e-324), "5e-324");
        assert_eq!(fmt_value(f64::INFINITY), "inf");
    }

    #[test]
    fn underflowed_values_have_no_significant_maximum() {
        assert_eq!(significant_max([0.0, -2.0, 1.0]), Some(2.0));
        assert_eq!(significant_max([0.0, 0.0]), None);
        assert_eq!(significant_max([1e-310, 5e-324]), None);
        assert_eq!(significant_max([f64::NAN, 1e-301]), None);
        assert_eq!(significant_max(std::iter::empty()), None);
    }

    #[test]
    fn message_names_key_value_and_range() {
        let e = require("poisson_ratio", 0.5, Bound::Open(-1.0, 0.5))
            .unwrap_err()
            .with_origin("grounds/clay.toml");
        assert_eq!(
            e.to_string(),
            "grounds/clay.toml: poisson_ratio = 0.5 is not allowed: must be > -1 and < 0.5"
        );
    }
}
