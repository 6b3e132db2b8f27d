//! Which friction model a calliper has: the thesis' (3.9)–(3.12) or LuGre, with its checks.

use crate::error::{EmbError, Result};

/// Which friction model the calliper has. Both share TC, Ts0, mu_s, omega_s and the viscous
/// coefficient Tv (LuGre's σ2).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub enum Friction {
    /// (3.9)–(3.12): Karnopp or smooth, as the simulation chooses.
    #[default]
    Thesis,
    /// LuGre: bristle stiffness σ0 [N·m/rad] and damping σ1 [N·m·s/rad] ([`lugre`]).
    LuGre { sigma0: f64, sigma1: f64 },
}

impl Friction {
    /// σ0 > 0 and σ1 ≥ 0, finite; LuGre's level g also needs TC > 0 and Ts0 > 0 (checked with
    /// the other parameters).
    pub fn validate(&self, tc: f64, ts0: f64) -> Result<()> {
        let Friction::LuGre { sigma0, sigma1 } = *self else {
            return Ok(());
        };
        let bad = |name: &'static str, value: f64, allowed: &str| Err(EmbError::InvalidParameter { name, value, allowed: allowed.into() });
        if !(sigma0.is_finite() && sigma0 > 0.0) {
            return bad("friction.sigma0", sigma0, "finite and > 0 [N·m/rad]");
        }
        if !(sigma1.is_finite() && sigma1 >= 0.0) {
            return bad("friction.sigma1", sigma1, "finite and ≥ 0 [N·m·s/rad]");
        }
        if tc <= 0.0 {
            return bad("TC", tc, "> 0 for LuGre friction (its level g ≥ min(TC, Ts) divides)");
        }
        if ts0 <= 0.0 {
            return bad("Ts0", ts0, "> 0 for LuGre friction (its level g ≥ min(TC, Ts) divides)");
        }
        Ok(())
    }

    pub fn kind(&self) -> &'static str {
        match self {
            Friction::Thesis => "thesis",
            Friction::LuGre { .. } => "lugre",
        }
    }

    pub fn is_lugre(&self) -> bool {
        matches!(self, Friction::LuGre { .. })
    }
}
