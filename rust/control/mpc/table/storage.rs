//! Table value storage: ΔTm [N·m] kept as f64, f32 or scaled i16 (value = q·scale with
//! scale = max|ΔTm|/32767, so the quantisation error is ≤ scale/2, ≈ 9e-5 N·m for |ΔTm| ≤ 6).

/// How the values are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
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
#[derive(Clone, PartialEq, serde::Serialize, serde::Deserialize)]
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

#[cfg(test)]
mod tests {
    use super::super::fixtures::{info, law, small_layout};
    use super::super::{LayoutKind, Table};
    use super::*;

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
}
