//! A simulated (or recorded) trace: a time column and named columns with units in names.

/// Columns of equal length; the first is `time_s`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trace {
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
}

impl Trace {
    pub fn new(names: Vec<String>) -> Self {
        let columns = vec![Vec::new(); names.len()];
        Self { names, columns }
    }

    /// Build from named columns; panics if lengths differ (a programming error).
    pub fn from_columns(names: Vec<String>, columns: Vec<Vec<f64>>) -> Self {
        assert_eq!(names.len(), columns.len());
        assert!(columns.windows(2).all(|w| w[0].len() == w[1].len()));
        Self { names, columns }
    }

    pub fn with_capacity(names: Vec<String>, rows: usize) -> Self {
        let columns = vec![Vec::with_capacity(rows); names.len()];
        Self { names, columns }
    }

    pub fn push_row(&mut self, row: &[f64]) {
        assert_eq!(row.len(), self.columns.len());
        for (c, &v) in self.columns.iter_mut().zip(row) {
            c.push(v);
        }
    }

    pub fn names(&self) -> &[String] {
        &self.names
    }
    pub fn columns(&self) -> &[Vec<f64>] {
        &self.columns
    }
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
    }
    /// The first column whose name starts with `prefix` (e.g. `force_`), with its name.
    pub fn column_starting(&self, prefix: &str) -> Option<(&str, &[f64])> {
        self.names
            .iter()
            .position(|n| n.starts_with(prefix))
            .map(|i| (self.names[i].as_str(), self.columns[i].as_slice()))
    }
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, |c| c.len())
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}
