//! Where the master's loop puts its record: in memory ([`InMemory`], a
//! [`super::CosimResult`]) or streamed as CSV lines ([`CsvLines`]).

use std::time::Instant;

use super::CosimError;

/// One CSV line of numbers in Rust's shortest round-trip form.
pub(super) fn write_csv_row(w: &mut impl std::io::Write, row: &[f64]) -> std::io::Result<()> {
    for (i, v) in row.iter().enumerate() {
        if i > 0 {
            w.write_all(b",")?;
        }
        write!(w, "{v}")?;
    }
    w.write_all(b"\n")
}

/// Where the loop puts the record: the column names once, then row by row.
pub(super) trait Record {
    /// Called once before the loop with the column names and the row count.
    fn begin(&mut self, columns: &[String], rows: usize) -> Result<(), CosimError>;
    /// One row (`columns.len()` values).
    fn row(&mut self, row: &[f64]) -> Result<(), CosimError>;
    /// Wall-clock seconds spent in [`Record::row`], left out of the loop time.
    fn seconds(&self) -> f64 {
        0.0
    }
}

/// The record in memory ([`super::CosimResult::data`]).
#[derive(Default)]
pub(super) struct InMemory {
    pub(super) data: Vec<f64>,
}

impl Record for InMemory {
    fn begin(&mut self, columns: &[String], rows: usize) -> Result<(), CosimError> {
        let values = rows as f64 * columns.len() as f64;
        crate::limits::check_memory(
            "duration / step",
            rows.saturating_sub(1),
            values * 8.0,
            "the co-simulation record in memory",
            crate::limits::available_memory(),
        )
        .map_err(CosimError::Memory)?;
        self.data
            .try_reserve_exact(rows * columns.len())
            .map_err(|e| CosimError::Spec(format!("co-simulation record of {rows} rows: {e}")))
    }
    fn row(&mut self, row: &[f64]) -> Result<(), CosimError> {
        self.data.extend_from_slice(row);
        Ok(())
    }
}

/// The record streamed as CSV lines (the format of [`super::CosimResult::to_csv`]).
pub(super) struct CsvLines<'w, W: std::io::Write> {
    pub(super) w: &'w mut W,
    pub(super) seconds: f64,
}

impl<W: std::io::Write> Record for CsvLines<'_, W> {
    fn begin(&mut self, columns: &[String], _rows: usize) -> Result<(), CosimError> {
        writeln!(self.w, "{}", columns.join(",")).map_err(CosimError::Io)
    }
    fn row(&mut self, row: &[f64]) -> Result<(), CosimError> {
        let t = Instant::now();
        write_csv_row(self.w, row).map_err(CosimError::Io)?;
        self.seconds += t.elapsed().as_secs_f64();
        Ok(())
    }
    fn seconds(&self) -> f64 {
        self.seconds
    }
}
