//! The crate's error type: a bad parameter, named by field, joint and allowed range.

use std::fmt;

/// A controller or CMAC parameter outside its allowed range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamError {
    /// The field's path as the `[controller]` config spells it, e.g. `k_b_rad` or `cmac.layers`.
    pub field: &'static str,
    /// The joint (or input axis) index for per-joint arrays, `None` for scalars.
    pub joint: Option<usize>,
    /// The offending value (integers are converted exactly up to 2^53).
    pub value: f64,
    /// The allowed range, in words, e.g. `"finite and > 0"`.
    pub allowed: &'static str,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.joint {
            Some(j) => write!(
                f,
                "controller.{}[{}] = {} is out of range: allowed {}",
                self.field, j, self.value, self.allowed
            ),
            None => write!(
                f,
                "controller.{} = {} is out of range: allowed {}",
                self.field, self.value, self.allowed
            ),
        }
    }
}

impl std::error::Error for ParamError {}

/// Checks `value` against `ok`, returning a [`ParamError`] describing `allowed` if it fails.
pub(crate) fn check(
    field: &'static str,
    joint: Option<usize>,
    value: f64,
    allowed: &'static str,
    ok: impl Fn(f64) -> bool,
) -> Result<(), ParamError> {
    if ok(value) {
        Ok(())
    } else {
        Err(ParamError {
            field,
            joint,
            value,
            allowed,
        })
    }
}

/// `value` is finite and strictly positive.
pub(crate) fn positive(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

/// `value` is finite and not negative.
pub(crate) fn non_negative(v: f64) -> bool {
    v.is_finite() && v >= 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_names_field_joint_and_range() {
        let e = check("k_b_rad", Some(4), -1.0, "finite and > 0", positive).unwrap_err();
        assert_eq!(
            e.to_string(),
            "controller.k_b_rad[4] = -1 is out of range: allowed finite and > 0"
        );
        let e = check("cmac.layers", None, 0.0, "1..=256", |v| v >= 1.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "controller.cmac.layers = 0 is out of range: allowed 1..=256"
        );
    }
}
