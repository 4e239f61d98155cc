//! A CSV time series: a header of named columns with units, then one row per record.

use crate::error::{McaError, Result};
use std::io::Write;

/// A CSV file written row by row (flushed on every row, so a killed run keeps what it wrote).
pub struct CsvSeries {
    path: String,
    file: std::io::BufWriter<std::fs::File>,
    columns: usize,
}

impl CsvSeries {
    /// Create `path` with the given column names (put the unit in the name, e.g. `"time_s"`).
    pub fn create(path: impl AsRef<std::path::Path>, columns: &[&str]) -> Result<Self> {
        let p = path.as_ref();
        let io = |e: std::io::Error| McaError::Io {
            path: p.display().to_string(),
            message: e.to_string(),
        };
        let f = std::fs::File::create(p).map_err(io)?;
        let mut file = std::io::BufWriter::new(f);
        writeln!(file, "{}", columns.join(",")).map_err(io)?;
        Ok(CsvSeries {
            path: p.display().to_string(),
            file,
            columns: columns.len(),
        })
    }
    /// Append a row; it must have as many values as there are columns.
    pub fn row(&mut self, values: &[f64]) -> Result<()> {
        if values.len() != self.columns {
            return Err(McaError::Invalid(format!(
                "{}: row of {} values for {} columns",
                self.path,
                values.len(),
                self.columns
            )));
        }
        let line: Vec<String> = values.iter().map(|v| format!("{v:.10e}")).collect();
        let io = |e: std::io::Error| McaError::Io {
            path: self.path.clone(),
            message: e.to_string(),
        };
        writeln!(self.file, "{}", line.join(",")).map_err(io)?;
        self.file.flush().map_err(io)
    }
}
