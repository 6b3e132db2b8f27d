//! Loop rates: every period a whole multiple (≥ 1) of the base period, checked in one place.

use crate::error::{EmbError, Result};

/// `period` as a whole number (≥ 1) of `base` periods; `name` is the argument that set it.
pub fn whole_multiple(name: &'static str, period: f64, base: f64) -> Result<u64> {
    let n = (period / base).round();
    if !(period.is_finite() && n >= 1.0 && (n * base - period).abs() <= 1e-9 * period) {
        return Err(EmbError::InvalidInput {
            name,
            reason: format!("{period} s is not a whole multiple (≥ 1) of the base period {base} s"),
        });
    }
    Ok(n as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_must_be_whole_multiples() {
        assert_eq!(whole_multiple("control_period", 1e-3, 2e-4).unwrap(), 5);
        assert_eq!(whole_multiple("record_period", 8e-3, 2e-4).unwrap(), 40);
        for bad in [3e-4, 0.0, 1e-5, f64::NAN, f64::INFINITY] {
            let err = whole_multiple("control_period", bad, 2e-4).unwrap_err().to_string();
            assert!(err.contains("control_period"), "{err}");
        }
    }
}
