//! Recorded runs: named float64 columns, one row per record instant, appended chunk by chunk.

/// Columns with fixed names, all of one length.
#[derive(Debug, Clone, PartialEq)]
pub struct Columns {
    names: &'static [&'static str],
    values: Vec<Vec<f64>>,
}

impl Columns {
    /// Empty columns named `names`, each with room for `rows` rows.
    pub fn new(names: &'static [&'static str], rows: usize) -> Self {
        Self { names, values: names.iter().map(|_| Vec::with_capacity(rows)).collect() }
    }

    pub fn len(&self) -> usize {
        self.values.first().map_or(0, Vec::len)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// One column by name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names.iter().position(|n| *n == name).map(|k| self.values[k].as_slice())
    }

    /// Append one row, its values in the order of [`Self::names`].
    #[inline]
    pub fn push(&mut self, row: &[f64]) {
        debug_assert_eq!(row.len(), self.values.len());
        for (column, value) in self.values.iter_mut().zip(row) {
            column.push(*value);
        }
    }

    /// Append every row of `other` (the same names).
    pub fn extend(&mut self, other: &Columns) {
        debug_assert_eq!(self.names, other.names);
        for (column, more) in self.values.iter_mut().zip(&other.values) {
            column.extend_from_slice(more);
        }
    }

    /// The columns as slices, in the order of [`Self::names`] (what a log writer consumes).
    pub fn slices(&self) -> Vec<&[f64]> {
        self.values.iter().map(Vec::as_slice).collect()
    }

    /// The columns by name, consumed.
    pub fn into_named(self) -> impl Iterator<Item = (&'static str, Vec<f64>)> {
        self.names.iter().copied().zip(self.values)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_land_in_their_named_columns() {
        let mut c = Columns::new(&["time", "clamp_force"], 2);
        c.push(&[0.0, 1.0]);
        c.push(&[1e-3, 2.0]);
        assert_eq!(c.len(), 2);
        assert_eq!(c.column("clamp_force"), Some(&[1.0, 2.0][..]));
        assert_eq!(c.column("voltage"), None);
        let mut all = Columns::new(&["time", "clamp_force"], 0);
        all.extend(&c);
        all.extend(&c);
        assert_eq!(all.len(), 4);
        let named: Vec<_> = all.into_named().collect();
        assert_eq!(named[0].0, "time");
        assert_eq!(named[1].1, vec![1.0, 2.0, 1.0, 2.0]);
    }
}
