//! Table axes and layouts: the knots of each input, the four-axis grid and the map between
//! physical inputs (Fcl_r, Fcl, ω, Tm(k−1)) and table coordinates.
//!
//! **Layouts.** The thesis tabulates ΔTm over (Fcl_r, Fcl, ω, Tm(k−1)) on a uniform grid
//! (31 × 34 × 23 × 26 = 630,292 points, [`TableLayout::thesis`]). Its 1 kN force axis leaves
//! about two cells across a 2 kN step, so the interpolated law misses small steps (docs/modelling/readings.md#explicit-mpc-grid);
//! [`LayoutKind::ForceError`] tabulates over the force error Fcl − Fcl_r instead, on an axis
//! that can be dense near 0 ([`Axis::dense_near_zero`]). Either way the law and the lookup see
//! the physical inputs (Fcl_r, Fcl, ω, Tm(k−1)); the layout maps them to table coordinates.

use super::{invalid, INPUTS, MAX_POINTS};
use crate::error::Result;

/// One table axis: strictly increasing, finite knots (at least two).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Axis {
    knots: Vec<f64>,
}

impl Axis {
    /// An axis through the given knots (strictly increasing, finite, ≥ 2).
    pub fn new(knots: Vec<f64>) -> Result<Self> {
        if knots.len() < 2 {
            return Err(invalid("axis", format!("needs at least 2 knots, got {}", knots.len())));
        }
        if knots.len() > u32::MAX as usize {
            return Err(invalid("axis", format!("{} knots is more than the file format holds", knots.len())));
        }
        if let Some(i) = knots.iter().position(|k| !k.is_finite()) {
            return Err(invalid("axis", format!("knot {i} is {} (knots must be finite)", knots[i])));
        }
        if let Some(i) = knots.windows(2).position(|w| w[1] <= w[0]) {
            return Err(invalid(
                "axis",
                format!("knots must be strictly increasing: knot {} = {} ≥ knot {} = {}", i, knots[i], i + 1, knots[i + 1]),
            ));
        }
        Ok(Self { knots })
    }

    /// `points` equally spaced knots from `lo` to `hi` (both exact).
    pub fn uniform(lo: f64, hi: f64, points: usize) -> Result<Self> {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(invalid("axis", format!("uniform axis needs finite lo < hi, got [{lo}, {hi}]")));
        }
        if points < 2 {
            return Err(invalid("axis", format!("needs at least 2 knots, got {points}")));
        }
        let last = (points - 1) as f64;
        let knots = (0..points)
            .map(|i| if i == points - 1 { hi } else { lo + (hi - lo) * (i as f64 / last) })
            .collect();
        Self::new(knots)
    }

    /// An axis over [lo, hi] (lo < 0 < hi) that includes 0 exactly, with knot spacing
    /// `spacing_at_zero` next to 0 growing smoothly outwards (sinh spacing,
    /// x_j = L·sinh(s·j)/sinh(s·k) on each side), for force-error axes.
    ///
    /// The `points − 1` intervals are split between the sides in proportion to
    /// ln(1 + extent/spacing_at_zero), so a symmetric range gives a symmetric axis. A side whose
    /// uniform spacing would already be ≤ `spacing_at_zero` is uniform (spacing finer than asked).
    pub fn dense_near_zero(lo: f64, hi: f64, points: usize, spacing_at_zero: f64) -> Result<Self> {
        if !(lo.is_finite() && hi.is_finite() && lo < 0.0 && hi > 0.0) {
            return Err(invalid("axis", format!("a dense-near-zero axis needs finite lo < 0 < hi, got [{lo}, {hi}]")));
        }
        if !(spacing_at_zero.is_finite() && spacing_at_zero > 0.0) {
            return Err(invalid("axis", format!("spacing_at_zero = {spacing_at_zero} must be finite and > 0")));
        }
        if points < 3 {
            return Err(invalid("axis", format!("a dense-near-zero axis needs at least 3 knots (lo, 0, hi), got {points}")));
        }
        let intervals = points - 1;
        let (neg, pos) = (-lo, hi);
        let weight = |extent: f64| (1.0 + extent / spacing_at_zero).ln();
        let share = weight(neg) / (weight(neg) + weight(pos));
        let k_neg = ((intervals as f64 * share).round() as usize).clamp(1, intervals - 1);
        let k_pos = intervals - k_neg;
        let negative = side_knots(neg, k_neg, spacing_at_zero)?;
        let positive = side_knots(pos, k_pos, spacing_at_zero)?;
        let mut knots: Vec<f64> = negative[1..].iter().rev().map(|x| -x).collect();
        knots.push(0.0); // +0, not the −0 the mirror would give
        knots.extend_from_slice(&positive[1..]);
        Self::new(knots)
    }

    /// An axis over [lo, hi] with spacing `spacing_at_lo` at `lo` growing smoothly towards `hi`
    /// (one side of [`Self::dense_near_zero`]), e.g. a clamp-force axis dense at small forces.
    pub fn graded(lo: f64, hi: f64, points: usize, spacing_at_lo: f64) -> Result<Self> {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(invalid("axis", format!("a graded axis needs finite lo < hi, got [{lo}, {hi}]")));
        }
        if !(spacing_at_lo.is_finite() && spacing_at_lo > 0.0) {
            return Err(invalid("axis", format!("spacing_at_lo = {spacing_at_lo} must be finite and > 0")));
        }
        if points < 2 {
            return Err(invalid("axis", format!("needs at least 2 knots, got {points}")));
        }
        let mut knots = side_knots(hi - lo, points - 1, spacing_at_lo)?;
        for x in &mut knots[..points - 1] {
            *x += lo;
        }
        knots[points - 1] = hi;
        Self::new(knots)
    }

    #[inline]
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    #[inline]
    #[allow(clippy::len_without_is_empty)] // an axis has ≥ 2 knots
    pub fn len(&self) -> usize {
        self.knots.len()
    }

    pub fn first(&self) -> f64 {
        self.knots[0]
    }

    pub fn last(&self) -> f64 {
        self.knots[self.knots.len() - 1]
    }

    /// Smallest and largest knot spacing.
    pub fn spacing_range(&self) -> (f64, f64) {
        self.knots
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold((f64::INFINITY, 0.0), |(lo, hi), d| (lo.min(d), hi.max(d)))
    }

    /// Whether all spacings agree to 1e-9 of the range (a uniform axis).
    pub fn is_uniform(&self) -> bool {
        let (lo, hi) = self.spacing_range();
        hi - lo <= 1e-9 * (self.last() - self.first())
    }
}

/// ln(sinh(x)) for x > 0 without overflow.
fn ln_sinh(x: f64) -> f64 {
    if x < 20.0 {
        x.sinh().ln()
    } else {
        x - std::f64::consts::LN_2 + (-(-2.0 * x).exp()).ln_1p()
    }
}

/// Knots 0 = x_0 < … < x_k = extent with x_1 = spacing (sinh growth), or uniform when the
/// uniform spacing extent/k is already ≤ spacing.
fn side_knots(extent: f64, k: usize, spacing: f64) -> Result<Vec<f64>> {
    let mut knots = vec![0.0; k + 1];
    knots[k] = extent;
    if extent / k as f64 <= spacing {
        for (j, x) in knots.iter_mut().enumerate().take(k).skip(1) {
            *x = extent * (j as f64 / k as f64);
        }
        return Ok(knots);
    }
    if k < 2 {
        return Err(invalid(
            "axis",
            format!("too few knots: one interval of {extent} cannot have spacing {spacing} at zero; add knots"),
        ));
    }
    // g(s) = ln sinh(s) − ln sinh(k·s) − ln(spacing/extent) falls from ln(extent/(k·spacing)) > 0
    // at s → 0 to −∞; bisect for its root.
    let target = (spacing / extent).ln();
    let g = |s: f64| ln_sinh(s) - ln_sinh(k as f64 * s) - target;
    let (mut lo, mut hi) = (0.0_f64, (extent / spacing).ln() / (k - 1) as f64 + 1.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if g(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let s = 0.5 * (lo + hi);
    let denominator = ln_sinh(k as f64 * s);
    for (j, x) in knots.iter_mut().enumerate().take(k).skip(1) {
        *x = extent * (ln_sinh(j as f64 * s) - denominator).exp();
    }
    Ok(knots)
}

/// Which quantity the second axis tabulates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum LayoutKind {
    /// The thesis' (Fcl_r, Fcl, ω, Tm(k−1)).
    Thesis,
    /// (Fcl_r, Fcl − Fcl_r, ω, Tm(k−1)): the force error on the second axis.
    ForceError,
    /// (Fcl, Fcl − Fcl_r, ω, Tm(k−1)): the force error beside the measured force, so every
    /// grid point is a physical state (Fcl ≥ 0) however small the reference.
    ErrorAtForce,
}

impl LayoutKind {
    pub fn code(self) -> u8 {
        match self {
            LayoutKind::Thesis => 0,
            LayoutKind::ForceError => 1,
            LayoutKind::ErrorAtForce => 2,
        }
    }

    pub fn from_code(code: u8) -> Option<Self> {
        match code {
            0 => Some(LayoutKind::Thesis),
            1 => Some(LayoutKind::ForceError),
            2 => Some(LayoutKind::ErrorAtForce),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            LayoutKind::Thesis => "thesis",
            LayoutKind::ForceError => "force_error",
            LayoutKind::ErrorAtForce => "error_at_force",
        }
    }

    /// Names of the four table coordinates.
    pub fn axis_names(self) -> [&'static str; INPUTS] {
        match self {
            LayoutKind::Thesis => ["reference_force", "clamp_force", "motor_speed", "previous_torque"],
            LayoutKind::ForceError => ["reference_force", "force_error", "motor_speed", "previous_torque"],
            LayoutKind::ErrorAtForce => ["clamp_force", "force_error", "motor_speed", "previous_torque"],
        }
    }
}

/// Four axes and what they tabulate.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TableLayout {
    kind: LayoutKind,
    axes: [Axis; INPUTS],
    strides: [usize; INPUTS],
    points: usize,
}

impl TableLayout {
    pub fn new(kind: LayoutKind, axes: [Axis; INPUTS]) -> Result<Self> {
        let mut points = 1usize;
        for axis in &axes {
            points = points
                .checked_mul(axis.len())
                .filter(|p| *p <= MAX_POINTS)
                .ok_or_else(|| invalid("layout", format!("more than {MAX_POINTS} grid points")))?;
        }
        let mut strides = [1usize; INPUTS];
        for i in (0..INPUTS - 1).rev() {
            strides[i] = strides[i + 1] * axes[i + 1].len();
        }
        Ok(Self { kind, axes, strides, points })
    }

    /// The thesis grid (Sec. 5.3): Fcl_r 0–30 kN (31), Fcl 0–33 kN (34), ω ±330 rad/s (23),
    /// Tm ±3 N·m (26): 630,292 points.
    pub fn thesis() -> Self {
        let axes = [
            Axis::uniform(0.0, 30e3, 31),
            Axis::uniform(0.0, 33e3, 34),
            Axis::uniform(-330.0, 330.0, 23),
            Axis::uniform(-3.0, 3.0, 26),
        ];
        let [a, b, c, d] = axes.map(|a| a.expect("thesis axes are valid"));
        Self::new(LayoutKind::Thesis, [a, b, c, d]).expect("the thesis grid is within MAX_POINTS")
    }

    pub fn kind(&self) -> LayoutKind {
        self.kind
    }

    pub fn axes(&self) -> &[Axis; INPUTS] {
        &self.axes
    }

    pub fn shape(&self) -> [usize; INPUTS] {
        [self.axes[0].len(), self.axes[1].len(), self.axes[2].len(), self.axes[3].len()]
    }

    /// Row-major strides (last axis fastest).
    #[inline]
    pub fn strides(&self) -> [usize; INPUTS] {
        self.strides
    }

    /// Number of grid points.
    pub fn points(&self) -> usize {
        self.points
    }

    /// Table coordinates of the physical inputs (Fcl_r [N], Fcl [N], ω [rad/s], Tm(k−1) [N·m]).
    #[inline]
    pub fn coordinates(&self, inputs: [f64; INPUTS]) -> [f64; INPUTS] {
        match self.kind {
            LayoutKind::Thesis => inputs,
            LayoutKind::ForceError => [inputs[0], inputs[1] - inputs[0], inputs[2], inputs[3]],
            LayoutKind::ErrorAtForce => [inputs[1], inputs[1] - inputs[0], inputs[2], inputs[3]],
        }
    }

    /// Physical inputs of table coordinates (the inverse of [`Self::coordinates`]).
    #[inline]
    pub fn inputs(&self, coordinates: [f64; INPUTS]) -> [f64; INPUTS] {
        match self.kind {
            LayoutKind::Thesis => coordinates,
            LayoutKind::ForceError => [coordinates[0], coordinates[1] + coordinates[0], coordinates[2], coordinates[3]],
            LayoutKind::ErrorAtForce => [coordinates[0] - coordinates[1], coordinates[0], coordinates[2], coordinates[3]],
        }
    }

    /// Physical inputs of the grid point with row-major index `index` (< points). In the
    /// force-error layout Fcl = Fcl_r + e may fall outside the physical range (Fcl < 0): the law
    /// is evaluated there as given.
    #[inline]
    pub fn grid_point(&self, index: usize) -> [f64; INPUTS] {
        let mut rest = index;
        let c = std::array::from_fn(|i| {
            let k = rest / self.strides[i];
            rest %= self.strides[i];
            self.axes[i].knots[k]
        });
        self.inputs(c)
    }

    /// Physical inputs of the grid points `start..start + out.len()`.
    pub fn grid_points(&self, start: usize, out: &mut [[f64; INPUTS]]) -> Result<()> {
        if start.checked_add(out.len()).is_none_or(|end| end > self.points) {
            return Err(invalid(
                "grid_points",
                format!("points {start}..{} exceed the grid's {}", start.saturating_add(out.len()), self.points),
            ));
        }
        for (j, point) in out.iter_mut().enumerate() {
            *point = self.grid_point(start + j);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::small_layout;
    use super::*;

    #[test]
    fn axes_validate_and_the_thesis_grid_has_630292_points() {
        assert!(Axis::new(vec![0.0]).is_err());
        assert!(Axis::new(vec![0.0, 0.0]).unwrap_err().to_string().contains("strictly increasing"));
        assert!(Axis::new(vec![0.0, f64::NAN]).unwrap_err().to_string().contains("finite"));
        let u = Axis::uniform(-330.0, 330.0, 23).unwrap();
        assert_eq!((u.first(), u.last(), u.knots()[11]), (-330.0, 330.0, 0.0));
        assert!(u.is_uniform());
        let t = TableLayout::thesis();
        assert_eq!(t.points(), 630_292);
        assert_eq!(t.shape(), [31, 34, 23, 26]);
        assert_eq!(t.axes()[1].knots()[13], 13e3);
    }

    #[test]
    fn dense_near_zero_axes_include_zero_with_the_asked_spacing() {
        let a = Axis::dense_near_zero(-30e3, 30e3, 29, 100.0).unwrap();
        let k = a.knots();
        assert_eq!(k.len(), 29);
        assert_eq!((k[0], k[14], k[28]), (-30e3, 0.0, 30e3));
        assert!(k[14].is_sign_positive());
        assert!((k[15] - 100.0).abs() < 1e-6 && (k[13] + 100.0).abs() < 1e-6, "{:?}", &k[12..17]);
        for j in 0..28 {
            assert_eq!(k[j], -k[28 - j], "symmetric");
        }
        let (lo, hi) = a.spacing_range();
        assert!((lo - 100.0).abs() < 1e-6 && hi > 2000.0);
        // asymmetric range, and a coarse request that falls back to uniform
        let b = Axis::dense_near_zero(-5e3, 20e3, 20, 50.0).unwrap();
        assert!(b.knots().contains(&0.0));
        assert!(b.spacing_range().0 <= 50.0 + 1e-9);
        let c = Axis::dense_near_zero(-1.0, 1.0, 11, 5.0).unwrap();
        assert!(c.is_uniform());
        assert!(Axis::dense_near_zero(-1e3, 1e3, 3, 10.0).is_err(), "one interval per side cannot be dense");
        assert!(Axis::dense_near_zero(0.0, 1e3, 10, 10.0).is_err());
    }

    #[test]
    fn graded_axes_start_with_the_asked_spacing_and_grow() {
        let a = Axis::graded(0.0, 33e3, 14, 250.0).unwrap();
        let k = a.knots();
        assert_eq!((k[0], k[13]), (0.0, 33e3));
        assert!((k[1] - 250.0).abs() < 1e-6, "{k:?}");
        assert!(k.windows(3).all(|w| w[2] - w[1] > w[1] - w[0]), "spacing grows: {k:?}");
        let b = Axis::graded(-3.0, 3.0, 13, 0.5).unwrap();
        assert!(b.is_uniform(), "uniform spacing is already fine enough");
        assert!(Axis::graded(1.0, 1.0, 5, 0.1).is_err());
        assert!(Axis::graded(0.0, 1.0, 5, -0.1).is_err());
        assert!(Axis::graded(0.0, 1e3, 2, 10.0).is_err(), "one interval cannot have a finer spacing");
    }

    #[test]
    fn error_at_force_layouts_keep_every_point_physical() {
        let axes = [Axis::graded(0.0, 33e3, 6, 500.0).unwrap(), Axis::dense_near_zero(-30e3, 30e3, 7, 20.0).unwrap(),
            Axis::uniform(-330.0, 330.0, 3).unwrap(), Axis::uniform(-3.0, 3.0, 3).unwrap()];
        let layout = TableLayout::new(LayoutKind::ErrorAtForce, axes).unwrap();
        for i in 0..layout.points() {
            let q = layout.grid_point(i);
            assert!(q[1] >= 0.0, "Fcl = {} at point {i}", q[1]);
            let c = layout.coordinates(q);
            let knot = layout.axes()[1].knots()[(i / layout.strides()[1]) % 7];
            assert!((c[1] - knot).abs() <= 1e-9 * knot.abs().max(1.0));
        }
        assert_eq!(layout.coordinates([2e3, 2.05e3, 1.0, 0.5]), [2.05e3, 50.0, 1.0, 0.5]);
        assert_eq!(LayoutKind::from_code(LayoutKind::ErrorAtForce.code()), Some(LayoutKind::ErrorAtForce));
    }

    #[test]
    fn grid_points_map_the_error_axis_back_to_clamp_force() {
        let layout = small_layout(LayoutKind::ForceError);
        let idx = 2 * layout.strides()[0] + 3 * layout.strides()[1] + 4 * layout.strides()[2] + 1;
        let p = layout.grid_point(idx);
        let ax = layout.axes();
        assert_eq!(p, [ax[0].knots()[2], ax[0].knots()[2] + ax[1].knots()[3], 330.0, 0.0]);
        assert!((layout.coordinates(p)[1] - ax[1].knots()[3]).abs() < 1e-9);
        let mut out = [[0.0; 4]; 3];
        assert!(layout.grid_points(layout.points() - 2, &mut out).is_err());
    }
}
