//! The explicit-MPC table (Sec. 5.3, law (5.43)): axes, layout, value storage, parallel build
//! from any batched law, and the versioned binary file format.
//!
//! **Layouts.** The thesis tabulates ΔTm over (Fcl_r, Fcl, ω, Tm(k−1)) on a uniform grid
//! (31 × 34 × 23 × 26 = 630,292 points, [`TableLayout::thesis`]). Its 1 kN force axis leaves
//! about two cells across a 2 kN step, so the interpolated law misses small steps (SPEC §6);
//! [`LayoutKind::ForceError`] tabulates over the force error Fcl − Fcl_r instead, on an axis
//! that can be dense near 0 ([`Axis::dense_near_zero`]). Either way the law and the lookup see
//! the physical inputs (Fcl_r, Fcl, ω, Tm(k−1)); the layout maps them to table coordinates.
//!
//! **Storage.** Values ΔTm [N·m] are kept as f64, f32 or scaled i16 (value = q·scale with
//! scale = max|ΔTm|/32767, so the quantisation error is ≤ scale/2, ≈ 9e-5 N·m for |ΔTm| ≤ 6).
//!
//! **File format** (version 1, all integers and floats little-endian):
//!
//! | offset | size | content |
//! |---|---|---|
//! | 0 | 8 | magic `\x89EMBTBL\n` |
//! | 8 | 4 | u32 format version (1) |
//! | 12 | 4 | u32 header length H (bytes from offset 16 to the payload) |
//! | 16 | 1 | u8 layout kind: 0 thesis (Fcl_r, Fcl, ω, Tm), 1 force error (Fcl_r, Fcl − Fcl_r, ω, Tm) |
//! | 17 | 1 | u8 storage: 0 f64, 1 f32, 2 scaled i16 |
//! | 18 | 2 | u16 reserved (0) |
//! | 20 | 16 | 4 × u32 axis lengths n0..n3 |
//! | 36 | 8 | u64 value count (= n0·n1·n2·n3) |
//! | 44 | 8 | f64 value scale (i16 storage; 1 otherwise) |
//! | 52 | 8 | u64 parameter hash (the caller's) |
//! | 60 | 8 | i64 creation time [s since 1970] |
//! | 68 | … | creator: u32 length + UTF-8 |
//! | … | … | knots: n0 + n1 + n2 + n3 f64 |
//! | … | … | settings: u32 count, then per entry key (u32 length + UTF-8), u8 tag (0 f64, 1 text), f64 or (u32 length + UTF-8) |
//! | 16 + H | 4 | u32 CRC-32 (IEEE) of bytes 0 .. 16 + H (the header checksum) |
//! | 20 + H | count × 8/4/2 | values, row-major (last axis fastest) |
//! | end − 4 | 4 | u32 CRC-32 (IEEE) of every byte before it |
//!
//! Reading checks, in order: magic ("not an embcore table file"), version ("unknown format
//! version"), the header's size ("truncated"), the header checksum ("corrupt header"), the
//! header's contents, the file size against the header ("truncated" / "unexpected bytes"), the
//! file checksum ("corrupt values") and finally the caller's expected parameter hash
//! ("mismatched parameters"). Each failure is an [`EmbError::TableFile`] (or
//! [`EmbError::TableMismatch`]) naming the file and the problem; nothing panics. The header
//! checksum makes a size read from the header trustworthy, so truncation is told apart from
//! corruption.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex};
use std::time::Duration;

use crate::error::{EmbError, Result};

/// The four table inputs, in order.
pub const INPUTS: usize = 4;
/// Largest number of grid points accepted (2^30: 8 GiB as f64).
pub const MAX_POINTS: usize = 1 << 30;
/// File magic bytes (PNG-style: a high byte and a newline catch text-mode transfers).
pub const MAGIC: [u8; 8] = *b"\x89EMBTBL\n";
/// The file format version this code writes and reads.
pub const FORMAT_VERSION: u32 = 1;
const FIXED_HEADER: usize = 16;
const CHECKSUM: usize = 4;

fn invalid(name: &'static str, reason: impl Into<String>) -> EmbError {
    EmbError::InvalidInput { name, reason: reason.into() }
}

/// One table axis: strictly increasing, finite knots (at least two).
#[derive(Debug, Clone, PartialEq)]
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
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
#[derive(Debug, Clone, PartialEq)]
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

/// How the values are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Storage {
    F64,
    F32,
    /// Scaled 16-bit integers: value = q·scale, scale = max|value|/32767.
    I16,
}

impl Storage {
    pub fn code(self) -> u8 {
        match self {
            Storage::F64 => 0,
            Storage::F32 => 1,
            Storage::I16 => 2,
        }
    }

    pub fn from_code(code: u8) -> Option<Self> {
        match code {
            0 => Some(Storage::F64),
            1 => Some(Storage::F32),
            2 => Some(Storage::I16),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Storage::F64 => "f64",
            Storage::F32 => "f32",
            Storage::I16 => "i16",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "f64" => Some(Storage::F64),
            "f32" => Some(Storage::F32),
            "i16" => Some(Storage::I16),
            _ => None,
        }
    }

    /// Bytes per value.
    pub fn size(self) -> usize {
        match self {
            Storage::F64 => 8,
            Storage::F32 => 4,
            Storage::I16 => 2,
        }
    }
}

/// The stored values ΔTm [N·m], row-major.
#[derive(Clone, PartialEq)]
pub enum Values {
    F64(Vec<f64>),
    F32(Vec<f32>),
    I16 { data: Vec<i16>, scale: f64 },
}

impl Values {
    /// Store `values` (finite) as `storage`.
    pub fn encode(values: &[f64], storage: Storage) -> Self {
        match storage {
            Storage::F64 => Values::F64(values.to_vec()),
            Storage::F32 => Values::F32(values.iter().map(|v| *v as f32).collect()),
            Storage::I16 => {
                let peak = values.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                let scale = if peak > 0.0 { peak / 32767.0 } else { 1.0 };
                let data = values.iter().map(|v| (v / scale).round().clamp(-32767.0, 32767.0) as i16).collect();
                Values::I16 { data, scale }
            }
        }
    }

    pub fn storage(&self) -> Storage {
        match self {
            Values::F64(_) => Storage::F64,
            Values::F32(_) => Storage::F32,
            Values::I16 { .. } => Storage::I16,
        }
    }

    pub fn len(&self) -> usize {
        match self {
            Values::F64(v) => v.len(),
            Values::F32(v) => v.len(),
            Values::I16 { data, .. } => data.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Scale of the i16 storage (1 for the float ones).
    pub fn scale(&self) -> f64 {
        match self {
            Values::I16 { scale, .. } => *scale,
            _ => 1.0,
        }
    }

    /// Value `i` as f64 (what the lookup uses).
    #[inline]
    pub fn get(&self, i: usize) -> f64 {
        match self {
            Values::F64(v) => v[i],
            Values::F32(v) => v[i] as f64,
            Values::I16 { data, scale } => data[i] as f64 * scale,
        }
    }

    /// All values as f64.
    pub fn to_f64(&self) -> Vec<f64> {
        (0..self.len()).map(|i| self.get(i)).collect()
    }

    /// Payload bytes.
    pub fn nbytes(&self) -> usize {
        self.len() * self.storage().size()
    }
}

impl std::fmt::Debug for Values {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Values::{}({} values)", self.storage().name(), self.len())
    }
}

/// One MPC setting as stored (opaque to the table: weights, horizons, ts, force scale, …).
#[derive(Debug, Clone, PartialEq)]
pub enum Setting {
    Number(f64),
    Text(String),
}

/// What the table was built from and when.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TableInfo {
    /// Hash of the model parameters and settings the law was built for (the caller's).
    pub parameter_hash: u64,
    /// MPC settings, by name.
    pub settings: BTreeMap<String, Setting>,
    /// Creation time [s since 1970-01-01 UTC].
    pub created_unix_s: i64,
    /// Who built it (e.g. "embcore 0.1.0").
    pub creator: String,
}

impl TableInfo {
    /// Info stamped now by this crate's version.
    pub fn now(parameter_hash: u64, settings: BTreeMap<String, Setting>) -> Self {
        let created_unix_s = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs() as i64)
            .unwrap_or(0);
        Self { parameter_hash, settings, created_unix_s, creator: format!("embcore {}", env!("CARGO_PKG_VERSION")) }
    }
}

/// An explicit-MPC table: layout, values ΔTm [N·m] and metadata.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    layout: TableLayout,
    values: Values,
    info: TableInfo,
}

impl Table {
    /// A table from row-major values over `layout` (finite, one per grid point), stored as `storage`.
    pub fn from_values(layout: TableLayout, values: &[f64], storage: Storage, info: TableInfo) -> Result<Self> {
        if values.len() != layout.points() {
            return Err(invalid("values", format!("{} values for a grid of {} points", values.len(), layout.points())));
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(invalid(
                "values",
                format!("value {i} is {} at grid point {:?} (the law must be finite everywhere)", values[i], layout.grid_point(i)),
            ));
        }
        Ok(Self { values: Values::encode(values, storage), layout, info })
    }

    /// Evaluate `law` at every grid point, in chunks of `chunk` points on all available cores.
    ///
    /// `law(inputs, out)` receives the physical inputs (Fcl_r, Fcl, ω, Tm(k−1)) of up to `chunk`
    /// points and writes ΔTm [N·m] for each; it must be deterministic (the result does not depend
    /// on the thread count or order). `progress(done, total)` is called on the calling thread
    /// while the workers run (at least every 50 ms and at the end). The values are stored as f64
    /// (convert with [`Self::with_storage`]).
    pub fn build<L, P>(layout: TableLayout, info: TableInfo, law: L, chunk: usize, progress: P) -> Result<Self>
    where
        L: Fn(&[[f64; INPUTS]], &mut [f64]) + Sync,
        P: FnMut(usize, usize),
    {
        let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
        Self::build_with_threads(layout, info, law, chunk, progress, threads)
    }

    /// [`Self::build`] on `threads` worker threads.
    pub fn build_with_threads<L, P>(
        layout: TableLayout,
        info: TableInfo,
        law: L,
        chunk: usize,
        mut progress: P,
        threads: usize,
    ) -> Result<Self>
    where
        L: Fn(&[[f64; INPUTS]], &mut [f64]) + Sync,
        P: FnMut(usize, usize),
    {
        let monitor = |done, total| {
            progress(done, total);
            true
        };
        Self::build_monitored(layout, info, law, chunk, threads, monitor)?
            .ok_or_else(|| invalid("build", "cancelled"))
    }

    /// [`Self::build`] that can be cancelled: `monitor(done, total)` runs on the calling thread
    /// while `threads` workers evaluate chunks (at least every 50 ms and once at the end);
    /// returning `false` stops the workers after their current chunk and gives `Ok(None)`.
    /// (The Python binding checks for Ctrl-C here.)
    pub fn build_monitored<L, M>(
        layout: TableLayout,
        info: TableInfo,
        law: L,
        chunk: usize,
        threads: usize,
        mut monitor: M,
    ) -> Result<Option<Self>>
    where
        L: Fn(&[[f64; INPUTS]], &mut [f64]) + Sync,
        M: FnMut(usize, usize) -> bool,
    {
        if chunk == 0 {
            return Err(invalid("chunk", "must be ≥ 1 point"));
        }
        let total = layout.points();
        let threads = threads.clamp(1, total.div_ceil(chunk));
        let mut values = vec![f64::NAN; total];
        let done = AtomicUsize::new(0);
        let cancelled = AtomicBool::new(false);
        let running = Mutex::new(threads);
        let wake = Condvar::new();
        /// Counts a worker out, also when its law panics, so the monitor loop ends.
        struct Leaving<'a>(&'a Mutex<usize>, &'a Condvar);
        impl Drop for Leaving<'_> {
            fn drop(&mut self) {
                if let Ok(mut n) = self.0.lock() {
                    *n -= 1;
                }
                self.1.notify_all();
            }
        }
        let queue = Mutex::new(values.chunks_mut(chunk).enumerate());
        std::thread::scope(|scope| {
            for _ in 0..threads {
                scope.spawn(|| {
                    let _leaving = Leaving(&running, &wake);
                    let mut inputs = Vec::with_capacity(chunk);
                    while !cancelled.load(Ordering::Relaxed) {
                        // A poisoned queue means another worker's law panicked: stop too.
                        let next = match queue.lock() {
                            Ok(mut q) => q.next(),
                            Err(_) => None,
                        };
                        let Some((index, out)) = next else { break };
                        let start = index * chunk;
                        inputs.clear();
                        inputs.extend((start..start + out.len()).map(|i| layout.grid_point(i)));
                        law(&inputs, out);
                        done.fetch_add(out.len(), Ordering::Relaxed);
                        wake.notify_all();
                    }
                });
            }
            let mut guard = running.lock().unwrap_or_else(|e| e.into_inner());
            while *guard > 0 {
                guard = wake.wait_timeout(guard, Duration::from_millis(50)).map(|r| r.0).unwrap_or_else(|e| e.into_inner().0);
                if *guard == 0 {
                    break;
                }
                drop(guard);
                if !cancelled.load(Ordering::Relaxed) && !monitor(done.load(Ordering::Relaxed), total) {
                    cancelled.store(true, Ordering::Relaxed);
                }
                guard = running.lock().unwrap_or_else(|e| e.into_inner());
            }
        });
        if cancelled.load(Ordering::Relaxed) || !monitor(done.load(Ordering::Relaxed), total) {
            return Ok(None);
        }
        Self::from_values(layout, &values, Storage::F64, info).map(Some)
    }

    /// The same table with its values stored as `storage` (f64 → f32 → i16 loses precision).
    pub fn with_storage(&self, storage: Storage) -> Self {
        if storage == self.values.storage() {
            return self.clone();
        }
        Self { layout: self.layout.clone(), values: Values::encode(&self.values.to_f64(), storage), info: self.info.clone() }
    }

    /// The same table with other metadata.
    pub fn with_info(mut self, info: TableInfo) -> Self {
        self.info = info;
        self
    }

    pub fn layout(&self) -> &TableLayout {
        &self.layout
    }

    pub fn values(&self) -> &Values {
        &self.values
    }

    pub fn info(&self) -> &TableInfo {
        &self.info
    }

    pub fn storage(&self) -> Storage {
        self.values.storage()
    }

    /// Bytes of the stored values (the table's memory, without the axes).
    pub fn nbytes(&self) -> usize {
        self.values.nbytes()
    }

    /// Bytes of the knots (f64 each).
    pub fn axes_nbytes(&self) -> usize {
        self.layout.axes.iter().map(|a| a.len() * 8).sum()
    }

    // ---- file format ----

    /// The file's bytes (see the module docs for the layout).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut header = Vec::new();
        header.push(self.layout.kind.code());
        header.push(self.storage().code());
        header.extend_from_slice(&0u16.to_le_bytes());
        for axis in &self.layout.axes {
            header.extend_from_slice(&(axis.len() as u32).to_le_bytes());
        }
        header.extend_from_slice(&(self.values.len() as u64).to_le_bytes());
        header.extend_from_slice(&self.values.scale().to_le_bytes());
        header.extend_from_slice(&self.info.parameter_hash.to_le_bytes());
        header.extend_from_slice(&self.info.created_unix_s.to_le_bytes());
        put_str(&mut header, &self.info.creator);
        for axis in &self.layout.axes {
            for k in &axis.knots {
                header.extend_from_slice(&k.to_le_bytes());
            }
        }
        header.extend_from_slice(&(self.info.settings.len() as u32).to_le_bytes());
        for (key, value) in &self.info.settings {
            put_str(&mut header, key);
            match value {
                Setting::Number(x) => {
                    header.push(0);
                    header.extend_from_slice(&x.to_le_bytes());
                }
                Setting::Text(s) => {
                    header.push(1);
                    put_str(&mut header, s);
                }
            }
        }
        let mut out = Vec::with_capacity(FIXED_HEADER + header.len() + self.nbytes() + 2 * CHECKSUM);
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&(header.len() as u32).to_le_bytes());
        out.extend_from_slice(&header);
        let header_crc = crc32fast::hash(&out);
        out.extend_from_slice(&header_crc.to_le_bytes());
        match &self.values {
            Values::F64(v) => v.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
            Values::F32(v) => v.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
            Values::I16 { data, .. } => data.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        }
        let crc = crc32fast::hash(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }

    /// Write the table to `path` (through a temporary file renamed into place, so a reader never
    /// sees a half-written table).
    pub fn save(&self, path: &str) -> Result<()> {
        let error = |e: std::io::Error| EmbError::TableFile { path: path.into(), reason: format!("cannot write: {e}") };
        let temporary = format!("{path}.partial");
        std::fs::write(&temporary, self.to_bytes()).map_err(error)?;
        std::fs::rename(&temporary, path).map_err(|e| {
            std::fs::remove_file(&temporary).ok();
            error(e)
        })
    }

    /// Read a table file; with `expected_hash`, a table built for another parameter hash is an
    /// [`EmbError::TableMismatch`].
    pub fn load(path: &str, expected_hash: Option<u64>) -> Result<Self> {
        let bytes = std::fs::read(path)
            .map_err(|e| EmbError::TableFile { path: path.into(), reason: format!("cannot read: {e}") })?;
        Self::from_bytes(&bytes, path, expected_hash)
    }

    /// Parse a table file's bytes; `path` only names the file in errors.
    pub fn from_bytes(bytes: &[u8], path: &str, expected_hash: Option<u64>) -> Result<Self> {
        let table = parse(bytes).map_err(|reason| EmbError::TableFile { path: path.into(), reason })?;
        if let Some(expected) = expected_hash {
            if expected != table.info.parameter_hash {
                return Err(EmbError::TableMismatch { path: path.into(), expected, found: table.info.parameter_hash });
            }
        }
        Ok(table)
    }
}

fn put_str(out: &mut Vec<u8>, s: &str) {
    out.extend_from_slice(&(s.len() as u32).to_le_bytes());
    out.extend_from_slice(s.as_bytes());
}

/// A bounds-checked little-endian reader over the header.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &str) -> std::result::Result<&'a [u8], String> {
        let end = self.at.checked_add(n).filter(|e| *e <= self.bytes.len());
        match end {
            Some(end) => {
                let out = &self.bytes[self.at..end];
                self.at = end;
                Ok(out)
            }
            None => Err(format!("corrupt header: {what} runs past the header's end")),
        }
    }

    fn array<const N: usize>(&mut self, what: &str) -> std::result::Result<[u8; N], String> {
        let mut out = [0u8; N];
        out.copy_from_slice(self.take(N, what)?);
        Ok(out)
    }

    fn u8(&mut self, what: &str) -> std::result::Result<u8, String> {
        Ok(self.array::<1>(what)?[0])
    }

    fn u32(&mut self, what: &str) -> std::result::Result<u32, String> {
        Ok(u32::from_le_bytes(self.array(what)?))
    }

    fn u64(&mut self, what: &str) -> std::result::Result<u64, String> {
        Ok(u64::from_le_bytes(self.array(what)?))
    }

    fn f64(&mut self, what: &str) -> std::result::Result<f64, String> {
        Ok(f64::from_le_bytes(self.array(what)?))
    }

    fn string(&mut self, what: &str) -> std::result::Result<String, String> {
        let n = self.u32(what)? as usize;
        let raw = self.take(n, what)?;
        String::from_utf8(raw.to_vec()).map_err(|_| format!("corrupt header: {what} is not UTF-8"))
    }
}

fn le_u32(bytes: &[u8], at: usize) -> u32 {
    let mut b = [0u8; 4];
    b.copy_from_slice(&bytes[at..at + 4]);
    u32::from_le_bytes(b)
}

fn parse(bytes: &[u8]) -> std::result::Result<Table, String> {
    let n = bytes.len();
    if n < MAGIC.len() || bytes[..MAGIC.len()] != MAGIC {
        if n < MAGIC.len() && MAGIC.starts_with(bytes) {
            return Err(format!("truncated: {n} bytes, not even the 8 magic bytes"));
        }
        return Err("not an embcore table file (bad magic bytes)".into());
    }
    if n < FIXED_HEADER {
        return Err(format!("truncated: {n} bytes, the fixed header alone is {FIXED_HEADER}"));
    }
    let version = le_u32(bytes, 8);
    if version != FORMAT_VERSION {
        return Err(format!(
            "unknown format version {version} (this embcore reads version {FORMAT_VERSION}; rebuild the table)"
        ));
    }
    let header_end = FIXED_HEADER + le_u32(bytes, 12) as usize;
    let payload_at = header_end + CHECKSUM;
    if n < payload_at {
        return Err(format!("truncated: the header needs {payload_at} bytes, the file has {n}"));
    }
    let (stored, computed) = (le_u32(bytes, header_end), crc32fast::hash(&bytes[..header_end]));
    if stored != computed {
        return Err(format!("corrupt header: checksum mismatch (stored {stored:#010x}, computed {computed:#010x})"));
    }
    // The header is what the writer wrote: parse it in full.
    let mut reader = Reader { bytes: &bytes[FIXED_HEADER..header_end], at: 0 };
    let kind_code = reader.u8("layout kind")?;
    let kind = LayoutKind::from_code(kind_code).ok_or_else(|| format!("corrupt header: unknown layout kind {kind_code}"))?;
    let storage_code = reader.u8("storage")?;
    let storage = Storage::from_code(storage_code).ok_or_else(|| format!("corrupt header: unknown storage code {storage_code}"))?;
    reader.take(2, "reserved bytes")?;
    let mut shape = [0usize; INPUTS];
    for (i, s) in shape.iter_mut().enumerate() {
        *s = reader.u32(&format!("length of axis {i}"))? as usize;
    }
    let count = reader.u64("value count")?;
    let scale = reader.f64("value scale")?;
    let parameter_hash = reader.u64("parameter hash")?;
    let created_unix_s = reader.u64("creation time")? as i64;
    let creator = reader.string("creator")?;
    let mut axes = Vec::with_capacity(INPUTS);
    for (i, len) in shape.iter().enumerate() {
        let raw = reader.take(len.checked_mul(8).ok_or("corrupt header: axis too long")?, &format!("knots of axis {i}"))?;
        let knots = raw.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8]))).collect();
        axes.push(Axis::new(knots).map_err(|e| format!("corrupt header: axis {i} ({}): {e}", kind.axis_names()[i]))?);
    }
    let mut settings = BTreeMap::new();
    let entries = reader.u32("settings count")?;
    for _ in 0..entries {
        let key = reader.string("setting name")?;
        let value = match reader.u8("setting tag")? {
            0 => Setting::Number(reader.f64("setting value")?),
            1 => Setting::Text(reader.string("setting value")?),
            tag => return Err(format!("corrupt header: setting {key:?} has unknown tag {tag}")),
        };
        settings.insert(key, value);
    }
    if reader.at != reader.bytes.len() {
        return Err(format!("corrupt header: {} unread header bytes", reader.bytes.len() - reader.at));
    }
    let axes: [Axis; INPUTS] = axes.try_into().map_err(|_| "corrupt header: not 4 axes".to_string())?;
    let layout = TableLayout::new(kind, axes).map_err(|e| format!("corrupt header: {e}"))?;
    if layout.points() as u64 != count {
        return Err(format!("corrupt header: {count} values for a grid of {} points", layout.points()));
    }
    let expected = payload_at + layout.points() * storage.size() + CHECKSUM;
    if n < expected {
        return Err(format!("truncated: expected {expected} bytes, the file has {n}"));
    }
    if n > expected {
        return Err(format!("{} unexpected bytes after the end of the table (expected {expected} bytes)", n - expected));
    }
    let (stored, computed) = (le_u32(bytes, n - CHECKSUM), crc32fast::hash(&bytes[..n - CHECKSUM]));
    if stored != computed {
        return Err(format!("corrupt values: checksum mismatch (stored {stored:#010x}, computed {computed:#010x})"));
    }
    let payload = &bytes[payload_at..n - CHECKSUM];
    let values = match storage {
        Storage::F64 => Values::F64(payload.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8]))).collect()),
        Storage::F32 => Values::F32(payload.chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().unwrap_or([0; 4]))).collect()),
        Storage::I16 => {
            if !(scale.is_finite() && scale > 0.0) {
                return Err(format!("corrupt header: i16 value scale {scale} must be finite and > 0"));
            }
            let data = payload.chunks_exact(2).map(|c| i16::from_le_bytes([c[0], c[1]])).collect();
            Values::I16 { data, scale }
        }
    };
    if let Some(i) = (0..values.len()).find(|i| !values.get(*i).is_finite()) {
        return Err(format!("corrupt values: value {i} is not finite"));
    }
    let info = TableInfo { parameter_hash, settings, created_unix_s, creator };
    Ok(Table { layout, values, info })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small_layout(kind: LayoutKind) -> TableLayout {
        TableLayout::new(
            kind,
            [
                Axis::uniform(0.0, 30e3, 4).unwrap(),
                Axis::dense_near_zero(-5e3, 8e3, 9, 100.0).unwrap(),
                Axis::new(vec![-330.0, -20.0, 0.0, 5.0, 330.0]).unwrap(),
                Axis::uniform(-3.0, 3.0, 3).unwrap(),
            ],
        )
        .unwrap()
    }

    fn law(inputs: &[[f64; 4]], out: &mut [f64]) {
        for (q, o) in inputs.iter().zip(out.iter_mut()) {
            *o = (1e-3 * (q[0] - q[1]) - 0.01 * q[2] - q[3]).clamp(-6.0, 6.0);
        }
    }

    fn info() -> TableInfo {
        let mut settings = BTreeMap::new();
        settings.insert("hp".into(), Setting::Number(10.0));
        settings.insert("solver".into(), Setting::Text("analytic".into()));
        TableInfo { parameter_hash: 0xdead_beef_0123_4567, settings, created_unix_s: 1_800_000_000, creator: "test".into() }
    }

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

    #[test]
    fn build_is_deterministic_over_thread_counts_and_chunks() {
        let layout = small_layout(LayoutKind::Thesis);
        let one = Table::build_with_threads(layout.clone(), info(), law, 7, |_, _| (), 1).unwrap();
        let mut seen = Vec::new();
        let many = Table::build_with_threads(layout.clone(), info(), law, 5, |done, total| seen.push((done, total)), 4).unwrap();
        assert_eq!(one, many);
        assert!(seen.windows(2).all(|w| w[0].0 <= w[1].0), "progress is monotone");
        assert_eq!(seen.last(), Some(&(layout.points(), layout.points())));
        for i in 0..layout.points() {
            let mut v = [0.0];
            law(&[layout.grid_point(i)], &mut v);
            assert_eq!(one.values().get(i), v[0]);
        }
        let bad = Table::build(layout, info(), |_: &[[f64; 4]], out: &mut [f64]| out.fill(f64::NAN), 64, |_, _| ());
        assert!(bad.unwrap_err().to_string().contains("must be finite"));
    }

    #[test]
    fn a_monitored_build_can_be_cancelled() {
        let layout = TableLayout::thesis();
        let evaluated = AtomicUsize::new(0);
        let slow = |q: &[[f64; 4]], out: &mut [f64]| {
            evaluated.fetch_add(q.len(), Ordering::Relaxed);
            std::thread::sleep(Duration::from_millis(5));
            law(q, out);
        };
        let mut calls = 0;
        let result = Table::build_monitored(layout.clone(), info(), slow, 1000, 2, |_, _| {
            calls += 1;
            calls < 3
        })
        .unwrap();
        assert!(result.is_none());
        assert!(evaluated.load(Ordering::Relaxed) < layout.points() / 2, "stopped early");
    }

    #[test]
    fn storage_options_and_their_memory() {
        let table = Table::build(small_layout(LayoutKind::ForceError), info(), law, 100, |_, _| ()).unwrap();
        let n = table.layout().points();
        assert_eq!(table.nbytes(), 8 * n);
        assert_eq!(table.with_storage(Storage::F32).nbytes(), 4 * n);
        let q = table.with_storage(Storage::I16);
        assert_eq!(q.nbytes(), 2 * n);
        let scale = q.values().scale();
        for i in 0..n {
            assert!((q.values().get(i) - table.values().get(i)).abs() <= 0.5 * scale + 1e-15);
        }
    }

    #[test]
    fn save_and_load_are_bit_exact() {
        let dir = std::env::temp_dir();
        for storage in [Storage::F64, Storage::F32, Storage::I16] {
            let table = Table::build(small_layout(LayoutKind::ForceError), info(), law, 100, |_, _| ()).unwrap().with_storage(storage);
            let path = dir.join(format!("embcore-table-{}-{}.embt", std::process::id(), storage.name()));
            let path = path.to_str().unwrap();
            table.save(path).unwrap();
            let back = Table::load(path, Some(info().parameter_hash)).unwrap();
            assert_eq!(back, table);
            assert_eq!(back.to_bytes(), table.to_bytes());
            std::fs::remove_file(path).ok();
        }
    }

    #[test]
    fn damaged_files_name_the_problem() {
        let table = Table::build(small_layout(LayoutKind::Thesis), info(), law, 100, |_, _| ()).unwrap().with_storage(Storage::F32);
        let bytes = table.to_bytes();
        let err = |b: &[u8], hash: Option<u64>| Table::from_bytes(b, "t.embt", hash).unwrap_err().to_string();
        assert!(err(b"hello, not a table", None).contains("bad magic"));
        assert!(err(&bytes[..5], None).contains("truncated"));
        assert!(err(&bytes[..12], None).contains("truncated"));
        for cut in [20, 60, 200, bytes.len() / 2, bytes.len() - 1] {
            assert!(err(&bytes[..cut], None).contains("truncated"), "cut {cut}: {}", err(&bytes[..cut], None));
        }
        let mut v2 = bytes.clone();
        v2[8] = 2;
        assert!(err(&v2, None).contains("unknown format version 2"));
        let mut flipped = bytes.clone();
        let at = bytes.len() - 40;
        flipped[at] ^= 0x10;
        assert!(err(&flipped, None).contains("corrupt values: checksum mismatch"));
        let mut header = bytes.clone();
        header[17] = 9; // storage code
        assert!(err(&header, None).contains("corrupt header: checksum mismatch"));
        let mut longer = bytes.clone();
        longer.extend_from_slice(b"junk");
        assert!(err(&longer, None).contains("unexpected bytes"));
        let mismatch = err(&bytes, Some(1));
        assert!(mismatch.contains("mismatched parameters") && mismatch.contains("0xdeadbeef01234567"), "{mismatch}");
        assert!(Table::load("/nonexistent/t.embt", None).unwrap_err().to_string().contains("cannot read"));
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(200))]
        #[test]
        fn mangled_files_error_and_never_panic(cut in 0usize..4000, flips in proptest::collection::vec((0usize..4000, 1u8..=255), 0..4)) {
            let layout = TableLayout::new(LayoutKind::ForceError, [
                Axis::uniform(0.0, 30e3, 3).unwrap(),
                Axis::dense_near_zero(-1e3, 1e3, 7, 10.0).unwrap(),
                Axis::uniform(-330.0, 330.0, 3).unwrap(),
                Axis::uniform(-3.0, 3.0, 5).unwrap(),
            ]).unwrap();
            let bytes = Table::build(layout, info(), law, 50, |_, _| ()).unwrap().to_bytes();
            let mut mangled = bytes[..cut.min(bytes.len())].to_vec();
            for (at, mask) in &flips {
                if let Some(b) = mangled.get_mut(*at) { *b ^= mask; }
            }
            let result = Table::from_bytes(&mangled, "p.embt", None);
            if mangled != bytes {
                proptest::prop_assert!(result.is_err());
            } else {
                proptest::prop_assert!(result.is_ok());
            }
        }
    }
}
