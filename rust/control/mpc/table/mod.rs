//! The explicit-MPC table (Sec. 5.3, law (5.43)): the [`Table`] type, its metadata, and the
//! rooms it is made of.
//!
//! * [`axis`]: axes ([`Axis`]: uniform, dense near zero, graded) and layouts ([`TableLayout`],
//!   [`LayoutKind`]): the grid and the map between physical inputs and table coordinates.
//! * [`storage`]: the values ΔTm [N·m] as f64, f32 or scaled i16 ([`Storage`], [`Values`]).
//! * [`build`]: the one build engine: any batched law evaluated on worker threads, with
//!   progress and cancellation ([`Table::build`], [`Table::try_build_monitored`]).
//! * [`file`]: the versioned binary file format with its CRCs ([`Table::save`], [`Table::load`]).
//!
//! The lookup and the controller that runs it are in [`super::lookup`], the C export in
//! [`super::export_c`].

pub mod axis;
pub mod build;
pub mod file;
pub mod storage;

use std::collections::BTreeMap;

pub use axis::{Axis, LayoutKind, TableLayout};
pub use build::BuildOutcome;
pub use file::{FORMAT_VERSION, MAGIC};
pub use storage::{Storage, Values};

use crate::error::{EmbError, Result};

/// The four table inputs, in order.
pub const INPUTS: usize = 4;
/// Largest number of grid points accepted (2^30: 8 GiB as f64).
pub const MAX_POINTS: usize = 1 << 30;

fn invalid(name: &'static str, reason: impl Into<String>) -> EmbError {
    EmbError::InvalidInput { name, reason: reason.into() }
}

/// One MPC setting as stored (opaque to the table: weights, horizons, ts, force scale, …).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Setting {
    Number(f64),
    Text(String),
}

/// What the table was built from and when.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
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
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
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
        self.layout.axes().iter().map(|a| a.len() * 8).sum()
    }
}

/// Small tables and a law for the tests of every part of the table.
#[cfg(test)]
mod fixtures {
    use super::*;

    pub fn small_layout(kind: LayoutKind) -> TableLayout {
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

    pub fn law(inputs: &[[f64; 4]], out: &mut [f64]) {
        for (q, o) in inputs.iter().zip(out.iter_mut()) {
            *o = (1e-3 * (q[0] - q[1]) - 0.01 * q[2] - q[3]).clamp(-6.0, 6.0);
        }
    }

    pub fn info() -> TableInfo {
        let mut settings = BTreeMap::new();
        settings.insert("hp".into(), Setting::Number(10.0));
        settings.insert("solver".into(), Setting::Text("analytic".into()));
        TableInfo { parameter_hash: 0xdead_beef_0123_4567, settings, created_unix_s: 1_800_000_000, creator: "test".into() }
    }
}
