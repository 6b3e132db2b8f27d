//! EMB parameters: Table 3.1 ("nominal", the identification start point) and Table 4.3
//! ("optimised", the simulation truth used by every controller chapter), with validation.

use crate::error::{EmbError, Result};
use crate::plant::friction::model::Friction;
use crate::plant::stiffness::curve::Stiffness;

/// The names of [`EmbParams`]' scalar fields (the thesis' symbols), in declaration order.
pub const FIELD_NAMES: [&str; 21] = [
    "J", "Kt", "Kb", "Lm", "N", "Rm", "TC", "Ts0", "Tv", "mu_s", "omega_s", "eps", "eps_v", "kcp", "kci",
    "current_loop_period", "Fcl_max", "Tm_max", "vq_max", "omega_max", "i_max",
];

/// Physical, friction, current-loop and limit parameters of the EMB (docs/modelling/parameters.md#emb-parameter-sets).
///
/// Field names are the thesis' symbols; units are SI.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EmbParams {
    /// Lumped moment of inertia J [kg·m²].
    pub j: f64,
    /// Motor torque constant Kt [N·m/A].
    pub kt: f64,
    /// Back-EMF constant Kb [V·s/rad]; (2/3)·Kt by (3.5) (docs/modelling/readings.md#back-emf-constant).
    pub kb: f64,
    /// Armature inductance Lm [H].
    pub lm: f64,
    /// Gear ratio N [m/rad]: load torque = N·Fcl.
    pub n: f64,
    /// Armature resistance Rm [Ω].
    pub rm: f64,
    /// The clamp-force curve Fcl(θ): the cubic k1·θ³ + k2·θ² (3.8) in both tables.
    pub stiffness: Stiffness,
    /// The friction model: the thesis' (3.9)–(3.12) in both tables, or LuGre (σ0, σ1) on the
    /// same TC, Ts0, mu_s, omega_s and Tv (= σ2).
    pub friction: Friction,
    /// Coulomb friction TC [N·m].
    pub tc: f64,
    /// Static friction at zero clamp force Ts0 [N·m] (3.11).
    pub ts0: f64,
    /// Viscous friction Tv [N·m·s/rad].
    pub tv: f64,
    /// Load-dependent static friction coefficient mu_s [N·m/N] (3.11).
    pub mu_s: f64,
    /// Stribeck velocity omega_s [rad/s].
    pub omega_s: f64,
    /// Slope of tanh in the smooth friction model (3.12) [s/rad].
    pub eps: f64,
    /// Zero-velocity band of the Karnopp model (3.10) [rad/s].
    pub eps_v: f64,
    /// Current-loop proportional gain kcp [V/A] (3.14).
    pub kcp: f64,
    /// Current-loop integral gain kci [V/(A·s)] (3.14).
    pub kci: f64,
    /// Current-loop sample period [s] (5 kHz on the hardware).
    pub current_loop_period: f64,
    /// Clamp-force limit [N].
    pub fcl_max: f64,
    /// Motor-torque limit [N·m].
    pub tm_max: f64,
    /// Quadrature-voltage limit [V].
    pub vq_max: f64,
    /// Motor-speed limit (amplifier) [rad/s].
    pub omega_max: f64,
    /// Amplifier current limit |iq| ≤ i_max [A]; Tm_max/Kt by default, so that Kt·|iq| ≤ Tm_max.
    pub i_max: f64,
}

impl EmbParams {
    /// Table 3.1: the manufacturer/steady-state-test values.
    pub fn nominal() -> Self {
        let kt = 4.65e-2;
        Self {
            j: 2.91e-4,
            kt,
            kb: 2.0 / 3.0 * kt,
            lm: 5.64e-5,
            n: 2.63e-5,
            rm: 5.00e-2,
            stiffness: Stiffness::Cubic { k1: -3.54e-1, k2: 3.52e1 },
            friction: Friction::Thesis,
            tc: 7.67e-2,
            ts0: 4.68e-2,
            tv: 4.46e-4,
            mu_s: 3.55e-5,
            omega_s: 2.89e1,
            eps: 1000.0,
            eps_v: 1e-3,
            kcp: 0.3385,
            kci: 199.0,
            current_loop_period: 2e-4,
            fcl_max: 30_000.0,
            tm_max: 3.0,
            vq_max: 42.0,
            omega_max: 300.0,
            i_max: 3.0 / kt,
        }
    }

    /// Table 4.3: the parameters after rapid identification (simulation truth).
    pub fn optimised() -> Self {
        Self {
            stiffness: Stiffness::Cubic { k1: -2.98e-1, k2: 3.29e1 },
            tc: 1.28e-1,
            ts0: 4.31e-2,
            tv: 1.09e-3,
            mu_s: 5.40e-5,
            omega_s: 1.17e1,
            ..Self::nominal()
        }
    }

    /// The cubic's (k1, k2); the thesis' parameter sets (and the identification of Ch. 4) use it.
    /// Errors for another curve, naming what needs the cubic.
    pub fn cubic_stiffness(&self, needed_by: &str) -> Result<(f64, f64)> {
        self.stiffness.cubic_coefficients().ok_or_else(|| EmbError::Unsupported {
            name: "stiffness",
            reason: format!("{needed_by} needs the cubic k1·θ³ + k2·θ² (3.8), not a {} curve", self.stiffness.kind()),
        })
    }

    /// Every scalar field with its name, in declaration order (the stiffness curve aside).
    pub fn fields(&self) -> [(&'static str, f64); 21] {
        let mut copy = *self;
        FIELD_NAMES.map(|name| (name, *copy.field_mut(name).expect("every name in FIELD_NAMES is a field")))
    }

    /// The scalar field called `name` (a name of [`FIELD_NAMES`]), to read or set.
    pub fn field_mut(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "J" => &mut self.j,
            "Kt" => &mut self.kt,
            "Kb" => &mut self.kb,
            "Lm" => &mut self.lm,
            "N" => &mut self.n,
            "Rm" => &mut self.rm,
            "TC" => &mut self.tc,
            "Ts0" => &mut self.ts0,
            "Tv" => &mut self.tv,
            "mu_s" => &mut self.mu_s,
            "omega_s" => &mut self.omega_s,
            "eps" => &mut self.eps,
            "eps_v" => &mut self.eps_v,
            "kcp" => &mut self.kcp,
            "kci" => &mut self.kci,
            "current_loop_period" => &mut self.current_loop_period,
            "Fcl_max" => &mut self.fcl_max,
            "Tm_max" => &mut self.tm_max,
            "vq_max" => &mut self.vq_max,
            "omega_max" => &mut self.omega_max,
            "i_max" => &mut self.i_max,
            _ => return None,
        })
    }

    /// Check every field; the error names the first offending field and its allowed range.
    pub fn validate(&self) -> Result<()> {
        for (name, value) in self.fields() {
            if !value.is_finite() {
                return Err(invalid(name, value, "a finite number"));
            }
        }
        let strictly_positive = [
            ("J", self.j),
            ("Kt", self.kt),
            ("Kb", self.kb),
            ("Lm", self.lm),
            ("N", self.n),
            ("Rm", self.rm),
            ("omega_s", self.omega_s),
            ("eps", self.eps),
            ("eps_v", self.eps_v),
            ("current_loop_period", self.current_loop_period),
            ("Fcl_max", self.fcl_max),
            ("Tm_max", self.tm_max),
            ("vq_max", self.vq_max),
            ("omega_max", self.omega_max),
            ("i_max", self.i_max),
        ];
        let non_negative = [
            ("TC", self.tc),
            ("Ts0", self.ts0),
            ("Tv", self.tv),
            ("mu_s", self.mu_s),
            ("kcp", self.kcp),
            ("kci", self.kci),
        ];
        let positive = strictly_positive.iter().map(|&(n, v)| (n, v, v > 0.0, "> 0"));
        let non_neg = non_negative.iter().map(|&(n, v)| (n, v, v >= 0.0, ">= 0"));
        if let Some((name, value, _, allowed)) = positive.chain(non_neg).find(|c| !c.2) {
            return Err(invalid(name, value, allowed));
        }
        self.friction.validate(self.tc, self.ts0)?;
        self.stiffness.validate(self.fcl_max)
    }

    /// Errors unless the friction is the thesis' (3.9)–(3.12), naming what needs it.
    pub fn thesis_friction(&self, needed_by: &str) -> Result<()> {
        if self.friction.is_lugre() {
            return Err(EmbError::Unsupported {
                name: "friction",
                reason: format!("{needed_by} needs the thesis' friction (3.9)–(3.12), not LuGre"),
            });
        }
        Ok(())
    }
}

fn invalid(name: &'static str, value: f64, allowed: &str) -> EmbError {
    EmbError::InvalidParameter {
        name,
        value,
        allowed: allowed.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid() {
        EmbParams::nominal().validate().unwrap();
        EmbParams::optimised().validate().unwrap();
    }

    #[test]
    fn time_constants_match_thesis() {
        let p = EmbParams::optimised();
        let t_mech = p.j * p.rm / (p.kt * p.kb);
        let t_elec = p.lm / p.rm;
        assert!((t_mech - 1.009e-2).abs() < 5e-5, "t_mech = {t_mech}");
        assert!((t_elec - 1.128e-3).abs() < 5e-6, "t_elec = {t_elec}");
    }

    #[test]
    fn every_field_name_reads_and_sets_its_field() {
        let mut p = EmbParams::optimised();
        for (i, name) in FIELD_NAMES.iter().enumerate() {
            *p.field_mut(name).unwrap() = i as f64 + 0.5;
        }
        assert_eq!(p.j, 0.5);
        assert_eq!(p.i_max, 20.5);
        assert!(p.fields().iter().enumerate().all(|(i, (_, v))| *v == i as f64 + 0.5));
        assert!(p.field_mut("k1").is_none());
    }

    #[test]
    fn rejects_bad_fields() {
        let bad_j = EmbParams { j: -1.0, ..EmbParams::optimised() };
        assert!(matches!(bad_j.validate(), Err(EmbError::InvalidParameter { name: "J", .. })));
        let nan = EmbParams { tv: f64::NAN, ..EmbParams::optimised() };
        assert!(matches!(nan.validate(), Err(EmbError::InvalidParameter { name: "Tv", .. })));
        let soft = EmbParams { stiffness: Stiffness::Cubic { k1: -1.0, k2: 32.9 }, ..EmbParams::optimised() };
        assert!(matches!(soft.validate(), Err(EmbError::InvalidParameter { name: "k1", .. })));
        let falling = EmbParams { stiffness: Stiffness::Cubic { k1: -0.298, k2: -1.0 }, ..EmbParams::optimised() };
        assert!(matches!(falling.validate(), Err(EmbError::InvalidParameter { name: "k2", .. })));
    }
}
