//! Lookup in the explicit-MPC table (5.43) and the controller that runs it.
//!
//! Each axis is searched by (branch-free) bisection (axes may be non-uniform), the query is clamped to the
//! grid's edges, and the value is either the 4-D multilinear interpolation of the 16 corners of
//! its cell or the value at the nearest knot on every axis. Allocation-free; the C export
//! (`export_c`) performs the same operations in the same order, so both agree to rounding.

use std::sync::Arc;

use super::table::{Axis, Table, Values, INPUTS};
use crate::control::{ClampForceController, Measurement};
use crate::error::{EmbError, Result};
use crate::control::reference::ForceReference;

/// How values between knots are obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Interpolation {
    /// 4-D multilinear interpolation over the query's cell (16 corners).
    Multilinear,
    /// The value at the nearest knot on each axis (ties go to the lower knot, as in scipy).
    Nearest,
}

impl Interpolation {
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "linear" | "multilinear" => Some(Interpolation::Multilinear),
            "nearest" => Some(Interpolation::Nearest),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Interpolation::Multilinear => "linear",
            Interpolation::Nearest => "nearest",
        }
    }
}

/// Cell `i` (knots[i] ≤ x ≤ knots[i + 1], i ≤ n − 2) and fraction t ∈ [0, 1] of `x` clamped to
/// the axis (a NaN goes to the lower edge). A query on an interior knot gives t = 0 exactly.
#[inline]
#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(x > k0)` is meant: NaN goes to the lower edge
pub fn locate(knots: &[f64], x: f64) -> (usize, f64) {
    let n = knots.len();
    if !(x > knots[0]) {
        return (0, 0.0);
    }
    if x >= knots[n - 1] {
        return (n - 2, 1.0);
    }
    // Bisection: std's partition_point runs a fixed number of halvings with a conditional move
    // (no branch to mispredict on random queries; a hand-written `if` compiled to a jump and
    // cost 3–8× more). It counts the knots ≤ x, here 1 ..= n − 1.
    let lo = knots.partition_point(|k| *k <= x) - 1;
    (lo, (x - knots[lo]) / (knots[lo + 1] - knots[lo]))
}

impl Axis {
    /// See [`locate`].
    #[inline]
    pub fn locate(&self, x: f64) -> (usize, f64) {
        locate(self.knots(), x)
    }

    /// Index of the knot nearest to `x` (clamped; ties to the lower knot).
    #[inline]
    pub fn nearest(&self, x: f64) -> usize {
        let (i, t) = self.locate(x);
        i + (t > 0.5) as usize
    }
}

/// A stored value type.
trait Stored: Copy {
    fn value(self, scale: f64) -> f64;
}

impl Stored for f64 {
    #[inline(always)]
    fn value(self, _: f64) -> f64 {
        self
    }
}

impl Stored for f32 {
    #[inline(always)]
    fn value(self, _: f64) -> f64 {
        self as f64
    }
}

impl Stored for i16 {
    #[inline(always)]
    fn value(self, scale: f64) -> f64 {
        self as f64 * scale
    }
}

/// (1 − t)·a + t·b: exact at t = 0 and t = 1.
#[inline(always)]
fn lerp(a: f64, b: f64, t: f64) -> f64 {
    (1.0 - t) * a + t * b
}

#[inline(always)]
fn multilinear<T: Stored>(values: &[T], scale: f64, strides: [usize; INPUTS], cells: [(usize, f64); INPUTS]) -> f64 {
    let base = cells[0].0 * strides[0] + cells[1].0 * strides[1] + cells[2].0 * strides[2] + cells[3].0;
    let t = [cells[0].1, cells[1].1, cells[2].1, cells[3].1];
    // Reduce the last axis first: corner c has bits (axis 0, axis 1, axis 2) = (c>>2, c>>1, c)&1.
    let mut v = [0.0; 8];
    for (c, slot) in v.iter_mut().enumerate() {
        let at = base + (c >> 2 & 1) * strides[0] + (c >> 1 & 1) * strides[1] + (c & 1) * strides[2];
        *slot = lerp(values[at].value(scale), values[at + 1].value(scale), t[3]);
    }
    let w = [lerp(v[0], v[1], t[2]), lerp(v[2], v[3], t[2]), lerp(v[4], v[5], t[2]), lerp(v[6], v[7], t[2])];
    let u = [lerp(w[0], w[1], t[1]), lerp(w[2], w[3], t[1])];
    lerp(u[0], u[1], t[0])
}

#[inline(always)]
fn nearest<T: Stored>(values: &[T], scale: f64, strides: [usize; INPUTS], cells: [(usize, f64); INPUTS]) -> f64 {
    let mut at = 0;
    for i in 0..INPUTS {
        at += (cells[i].0 + (cells[i].1 > 0.5) as usize) * strides[i];
    }
    values[at].value(scale)
}

#[inline(always)]
fn evaluate<T: Stored>(table: &Table, values: &[T], scale: f64, inputs: [f64; INPUTS], mode: Interpolation) -> f64 {
    at_coordinates(table, values, scale, table.layout().coordinates(inputs), mode)
}

#[inline(always)]
fn at_coordinates<T: Stored>(table: &Table, values: &[T], scale: f64, c: [f64; INPUTS], mode: Interpolation) -> f64 {
    let layout = table.layout();
    let axes = layout.axes();
    let cells = [axes[0].locate(c[0]), axes[1].locate(c[1]), axes[2].locate(c[2]), axes[3].locate(c[3])];
    match mode {
        Interpolation::Multilinear => multilinear(values, scale, layout.strides(), cells),
        Interpolation::Nearest => nearest(values, scale, layout.strides(), cells),
    }
}

fn evaluate_rows<T: Stored>(table: &Table, values: &[T], scale: f64, rows: &[f64], out: &mut [f64], mode: Interpolation) {
    for (q, o) in rows.chunks_exact(INPUTS).zip(out.iter_mut()) {
        *o = evaluate(table, values, scale, [q[0], q[1], q[2], q[3]], mode);
    }
}

impl Table {
    /// ΔTm [N·m] at the physical inputs (Fcl_r [N], Fcl [N], ω [rad/s], Tm(k−1) [N·m]).
    #[inline]
    pub fn lookup(&self, inputs: [f64; INPUTS], mode: Interpolation) -> f64 {
        match self.values() {
            Values::F64(v) => evaluate(self, v, 1.0, inputs, mode),
            Values::F32(v) => evaluate(self, v, 1.0, inputs, mode),
            Values::I16 { data, scale } => evaluate(self, data, *scale, inputs, mode),
        }
    }

    /// ΔTm [N·m] at table coordinates (the force error on axis 1 in the force-error layout):
    /// exact at every knot.
    #[inline]
    pub fn lookup_coordinates(&self, coordinates: [f64; INPUTS], mode: Interpolation) -> f64 {
        match self.values() {
            Values::F64(v) => at_coordinates(self, v, 1.0, coordinates, mode),
            Values::F32(v) => at_coordinates(self, v, 1.0, coordinates, mode),
            Values::I16 { data, scale } => at_coordinates(self, data, *scale, coordinates, mode),
        }
    }

    /// [`Self::lookup`] for many queries (`out.len() == inputs.len()`).
    pub fn lookup_batch(&self, inputs: &[[f64; INPUTS]], out: &mut [f64], mode: Interpolation) -> Result<()> {
        self.lookup_rows(inputs.as_flattened(), out, mode)
    }

    /// [`Self::lookup`] for queries stored row-major, 4 numbers each (`rows.len() == 4·out.len()`).
    pub fn lookup_rows(&self, rows: &[f64], out: &mut [f64], mode: Interpolation) -> Result<()> {
        if rows.len() != INPUTS * out.len() {
            return Err(EmbError::InvalidInput {
                name: "out",
                reason: format!("{} outputs for {} numbers (4 per query)", out.len(), rows.len()),
            });
        }
        match self.values() {
            Values::F64(v) => evaluate_rows(self, v, 1.0, rows, out, mode),
            Values::F32(v) => evaluate_rows(self, v, 1.0, rows, out, mode),
            Values::I16 { data, scale } => evaluate_rows(self, data, *scale, rows, out, mode),
        }
        Ok(())
    }
}

/// The explicit MPC (5.43): Tm(k) = clip(Tm(k−1) + table(Fcl_r, Fcl, ω, Tm(k−1)), ±Tm_max).
///
/// Fcl and ω are the measured clamp force and motor speed, Fcl_r the held reference, Tm(k−1)
/// the controller's previous command (0 after a reset). The table is shared (`Arc`): copies of
/// the controller, as the simulator makes, do not copy it.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LookupController {
    table: Arc<Table>,
    mode: Interpolation,
    torque_limit: f64,
    previous_torque: f64,
}

impl LookupController {
    /// A controller on `table`, limiting |Tm| ≤ `torque_limit` [N·m].
    pub fn new(table: Arc<Table>, mode: Interpolation, torque_limit: f64) -> Result<Self> {
        if !(torque_limit.is_finite() && torque_limit > 0.0) {
            return Err(EmbError::InvalidParameter {
                name: "torque_limit",
                value: torque_limit,
                allowed: "finite and > 0 [N·m]".into(),
            });
        }
        Ok(Self { table, mode, torque_limit, previous_torque: 0.0 })
    }

    pub fn table(&self) -> &Arc<Table> {
        &self.table
    }

    pub fn mode(&self) -> Interpolation {
        self.mode
    }

    pub fn torque_limit(&self) -> f64 {
        self.torque_limit
    }

    /// Tm(k−1), the last command [N·m].
    pub fn previous_torque(&self) -> f64 {
        self.previous_torque
    }

    /// Set Tm(k−1) (e.g. for a bumpless switch from another controller), clamped to the limit.
    pub fn set_previous_torque(&mut self, torque: f64) {
        self.previous_torque = if torque.is_finite() { torque.clamp(-self.torque_limit, self.torque_limit) } else { 0.0 };
    }
}

impl ClampForceController for LookupController {
    #[inline]
    fn step(&mut self, m: &Measurement, r: &ForceReference) -> f64 {
        let inputs = [r.clamp_force, m.clamp_force, m.motor_speed, self.previous_torque];
        let delta = self.table.lookup(inputs, self.mode); // (5.43)
        let torque = (self.previous_torque + delta).clamp(-self.torque_limit, self.torque_limit);
        self.previous_torque = torque;
        torque
    }

    fn reset(&mut self) {
        self.previous_torque = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::mpc::table::{LayoutKind, Storage, TableInfo, TableLayout};
    use proptest::prelude::*;

    fn layout(kind: LayoutKind) -> TableLayout {
        TableLayout::new(
            kind,
            [
                Axis::new(vec![0.0, 2e3, 5e3, 30e3]).unwrap(),
                Axis::dense_near_zero(-6e3, 9e3, 11, 80.0).unwrap(),
                Axis::new(vec![-330.0, -40.0, 0.0, 12.0, 100.0, 330.0]).unwrap(),
                Axis::uniform(-3.0, 3.0, 4).unwrap(),
            ],
        )
        .unwrap()
    }

    /// A function multilinear in every cell of `layout` (any function of the grid's knots,
    /// interpolated): here the product of per-axis piecewise-linear functions plus a sum.
    fn knot_function(layout: &TableLayout, c: [f64; 4]) -> f64 {
        let f = [
            |x: f64| 1.0 + 1e-4 * x,
            |x: f64| (1e-3 * x).sin(),
            |x: f64| 2.0 - 0.003 * x,
            |x: f64| x * x,
        ];
        let mut product = 1.0;
        let mut sum = 0.0;
        for i in 0..4 {
            let (k, t) = layout.axes()[i].locate(c[i]);
            let knots = layout.axes()[i].knots();
            let value = lerp(f[i](knots[k]), f[i](knots[k + 1]), t);
            product *= value;
            sum += (i as f64 + 1.0) * value;
        }
        product + sum
    }

    fn table_of(kind: LayoutKind, storage: Storage) -> Table {
        let l = layout(kind);
        let lc = l.clone();
        Table::build(
            l,
            TableInfo::default(),
            move |inputs: &[[f64; 4]], out: &mut [f64]| {
                for (q, o) in inputs.iter().zip(out.iter_mut()) {
                    *o = knot_function(&lc, lc.coordinates(*q));
                }
            },
            37,
            |_, _| (),
        )
        .unwrap()
        .with_storage(storage)
    }

    #[test]
    fn locate_clamps_and_finds_cells() {
        let k = [0.0, 1.0, 4.0, 10.0];
        assert_eq!(locate(&k, -5.0), (0, 0.0));
        assert_eq!(locate(&k, f64::NAN), (0, 0.0));
        assert_eq!(locate(&k, 0.0), (0, 0.0));
        assert_eq!(locate(&k, 1.0), (1, 0.0));
        assert_eq!(locate(&k, 2.5), (1, 0.5));
        assert_eq!(locate(&k, 10.0), (2, 1.0));
        assert_eq!(locate(&k, 1e9), (2, 1.0));
    }

    #[test]
    fn exact_at_every_knot_in_both_modes_and_all_storages() {
        for kind in [LayoutKind::Thesis, LayoutKind::ForceError, LayoutKind::ErrorAtForce] {
            for storage in [Storage::F64, Storage::F32, Storage::I16] {
                let table = table_of(kind, storage);
                let layout = table.layout();
                for i in 0..layout.points() {
                    let c = layout.coordinates(layout.grid_point(i));
                    let knot = std::array::from_fn(|a| {
                        let k = layout.axes()[a].knots();
                        *k.iter().min_by(|x, y| (*x - c[a]).abs().total_cmp(&(*y - c[a]).abs())).unwrap()
                    });
                    let want = table.values().get(i);
                    assert_eq!(table.lookup_coordinates(knot, Interpolation::Multilinear), want, "{kind:?} {storage:?} point {i}");
                    assert_eq!(table.lookup_coordinates(knot, Interpolation::Nearest), want);
                    // In physical inputs the error layout's Fcl − Fcl_r rounds: equal to rounding.
                    let got = table.lookup(layout.grid_point(i), Interpolation::Multilinear);
                    assert!((got - want).abs() <= 1e-9 * (1.0 + want.abs()), "{got} vs {want}");
                    assert_eq!(table.lookup(layout.grid_point(i), Interpolation::Nearest), want);
                }
            }
        }
    }

    #[test]
    fn batch_equals_single() {
        let table = table_of(LayoutKind::ForceError, Storage::F32);
        let queries: Vec<[f64; 4]> =
            (0..500).map(|i| { let s = i as f64; [s * 61.0, s * 40.0 - 3e3, s - 250.0, (s * 0.37).sin() * 3.5] }).collect();
        let mut out = vec![0.0; 500];
        for mode in [Interpolation::Multilinear, Interpolation::Nearest] {
            table.lookup_batch(&queries, &mut out, mode).unwrap();
            for (q, o) in queries.iter().zip(&out) {
                assert_eq!(*o, table.lookup(*q, mode));
            }
        }
        assert!(table.lookup_batch(&queries, &mut out[..3], Interpolation::Nearest).is_err());
    }

    #[test]
    fn the_controller_integrates_and_clamps() {
        let l = TableLayout::new(
            LayoutKind::ForceError,
            [
                Axis::uniform(0.0, 30e3, 2).unwrap(),
                Axis::uniform(-30e3, 30e3, 3).unwrap(),
                Axis::uniform(-330.0, 330.0, 2).unwrap(),
                Axis::uniform(-3.0, 3.0, 2).unwrap(),
            ],
        )
        .unwrap();
        // ΔTm = −1e-4·e: linear in the error, so exact everywhere on the grid.
        let law = |q: &[[f64; 4]], out: &mut [f64]| {
            for (x, o) in q.iter().zip(out.iter_mut()) {
                *o = -1e-4 * (x[1] - x[0]);
            }
        };
        let table = Arc::new(Table::build(l, TableInfo::default(), law, 4, |_, _| ()).unwrap());
        let mut c = LookupController::new(table, Interpolation::Multilinear, 3.0).unwrap();
        let r = ForceReference { clamp_force: 10e3, ..Default::default() };
        let m = Measurement { clamp_force: 2e3, motor_angle: 0.0, motor_speed: 0.0 };
        assert!((c.step(&m, &r) - 0.8).abs() < 1e-12);
        assert!((c.step(&m, &r) - 1.6).abs() < 1e-12);
        for _ in 0..5 {
            c.step(&m, &r);
        }
        assert_eq!(c.previous_torque(), 3.0);
        c.reset();
        assert_eq!(c.previous_torque(), 0.0);
        let far = Measurement { clamp_force: 60e3, ..m };
        assert_eq!(c.step(&far, &r), -3.0, "error clamped to the edge (−30 kN·1e-4 = 3 N·m)");
        assert!(LookupController::new(c.table().clone(), Interpolation::Nearest, 0.0).is_err());
    }

    fn query_strategy() -> impl Strategy<Value = [f64; 4]> {
        (-2e3..35e3f64, -8e3..40e3f64, -400.0..400.0f64, -3.5..3.5f64).prop_map(|(a, b, c, d)| [a, b, c, d])
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]

        #[test]
        fn multilinear_reproduces_cellwise_multilinear_functions(q in query_strategy(), error_axes in proptest::bool::ANY) {
            let kind = if error_axes { LayoutKind::ForceError } else { LayoutKind::Thesis };
            let table = table_of(kind, Storage::F64);
            let c = table.layout().coordinates(q);
            let want = knot_function(table.layout(), c);
            let got = table.lookup(q, Interpolation::Multilinear);
            prop_assert!((got - want).abs() <= 1e-12 * (1.0 + want.abs()) * 16.0, "{got} vs {want}");
        }

        #[test]
        fn clamping_at_the_edges_equals_the_clamped_query(q in query_strategy()) {
            let table = table_of(LayoutKind::ForceError, Storage::F32);
            let layout = table.layout();
            let c = layout.coordinates(q);
            let mut clamped = c;
            for i in 0..4 {
                clamped[i] = c[i].clamp(layout.axes()[i].first(), layout.axes()[i].last());
            }
            let inside = layout.inputs(clamped);
            for mode in [Interpolation::Multilinear, Interpolation::Nearest] {
                let (a, b) = (table.lookup(q, mode), table.lookup(inside, mode));
                prop_assert!((a - b).abs() <= 1e-12 * (1.0 + a.abs()), "{a} vs {b}");
            }
        }

        #[test]
        fn nearest_returns_the_nearest_knots_value(q in query_strategy()) {
            let table = table_of(LayoutKind::ForceError, Storage::F64);
            let layout = table.layout();
            let c = layout.coordinates(q);
            let mut index = 0;
            for (i, ci) in c.iter().enumerate() {
                let knots = layout.axes()[i].knots();
                let x = ci.clamp(knots[0], knots[knots.len() - 1]);
                let (k, _) = knots.iter().enumerate().fold((0, f64::INFINITY), |(bk, bd), (k, v)| {
                    let d = (v - x).abs();
                    if d < bd { (k, d) } else { (bk, bd) } // ties: lower knot
                });
                index += k * layout.strides()[i];
            }
            prop_assert_eq!(table.lookup(q, Interpolation::Nearest), table.values().get(index));
        }
    }
}

#[cfg(test)]
mod timing {
    use super::*;
    use crate::control::mpc::table::{TableInfo, TableLayout};
    use rand::{Rng, SeedableRng};

    /// `cargo test --release -- --ignored --nocapture lookup_cost`: ns per query, random queries.
    #[test]
    #[ignore]
    fn lookup_cost() {
        let layout = TableLayout::thesis();
        let table = Table::build(layout, TableInfo::default(), |q: &[[f64; 4]], out: &mut [f64]| {
            for (x, o) in q.iter().zip(out.iter_mut()) {
                *o = 1e-4 * (x[0] - x[1]) - x[3];
            }
        }, 4096, |_, _| ()).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let queries: Vec<[f64; 4]> = (0..200_000)
            .map(|_| [rng.random_range(0.0..30e3), rng.random_range(0.0..33e3), rng.random_range(-330.0..330.0), rng.random_range(-3.0..3.0)])
            .collect();
        let knots = table.layout().axes()[1].knots().to_vec();
        for _ in 0..3 {
            let t = std::time::Instant::now();
            let mut s = 0usize;
            for q in &queries {
                s += locate(&knots, std::hint::black_box(q[1])).0;
            }
            std::hint::black_box(s);
            let locate_ns = t.elapsed().as_secs_f64() * 1e9 / queries.len() as f64;
            let mut out = vec![0.0; queries.len()];
            let mut times = [0.0; 2];
            for (i, mode) in [Interpolation::Multilinear, Interpolation::Nearest].into_iter().enumerate() {
                let t = std::time::Instant::now();
                table.lookup_batch(&queries, &mut out, mode).unwrap();
                std::hint::black_box(&out);
                times[i] = t.elapsed().as_secs_f64() * 1e9 / queries.len() as f64;
            }
            println!("locate {locate_ns:.1} ns, multilinear {:.1} ns, nearest {:.1} ns", times[0], times[1]);
        }
    }
}
