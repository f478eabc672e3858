//! A CSV file read for plotting, with errors that name the file and the line.

use std::fmt;
use std::io;
use std::path::{Path, PathBuf};

/// A CSV file that could not be used, with where and why.
#[derive(Debug, Clone, PartialEq)]
pub struct TableError {
    /// The file.
    pub file: PathBuf,
    /// 1-based line (0 = the file as a whole).
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for TableError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            write!(f, "{}: {}", self.file.display(), self.message)
        } else {
            write!(
                f,
                "{} line {}: {}",
                self.file.display(),
                self.line,
                self.message
            )
        }
    }
}

impl std::error::Error for TableError {}

/// The rows of one CSV file, by column name.
#[derive(Debug, Clone)]
pub struct Table {
    path: PathBuf,
    headers: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// Reads `path`; every row must have as many fields as the header.
    pub fn read(path: &Path) -> Result<Table, TableError> {
        let err = |line: usize, message: String| TableError {
            file: path.to_path_buf(),
            line,
            message,
        };
        let mut reader = csv::ReaderBuilder::new()
            .flexible(false)
            .from_path(path)
            .map_err(|e| err(0, format!("cannot read: {e}")))?;
        let headers = reader
            .headers()
            .map_err(|e| err(1, format!("bad header: {e}")))?
            .iter()
            .map(str::to_string)
            .collect();
        let mut rows = Vec::new();
        for (k, rec) in reader.records().enumerate() {
            let rec = rec.map_err(|e| err(k + 2, e.to_string()))?;
            rows.push(rec.iter().map(str::to_string).collect());
        }
        Ok(Table {
            path: path.to_path_buf(),
            headers,
            rows,
        })
    }

    /// Number of data rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether the table has no data rows.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The numbers of column `name`, one per row.
    pub fn numbers(&self, name: &str) -> Result<Vec<f64>, TableError> {
        let col = self.column(name)?;
        self.rows
            .iter()
            .enumerate()
            .map(|(k, r)| {
                let field = &r[col];
                field
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| TableError {
                        file: self.path.clone(),
                        line: k + 2,
                        message: format!("column `{name}`: `{field}` is not a finite number"),
                    })
            })
            .collect()
    }

    /// The raw fields of column `name`, one per row.
    pub fn strings(&self, name: &str) -> Result<Vec<&str>, TableError> {
        let col = self.column(name)?;
        Ok(self.rows.iter().map(|r| r[col].as_str()).collect())
    }

    fn column(&self, name: &str) -> Result<usize, TableError> {
        self.headers
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| TableError {
                file: self.path.clone(),
                line: 1,
                message: format!("no column `{name}` (columns: {})", self.headers.join(",")),
            })
    }
}

/// Data rows of a CSV file (header skipped).
pub fn read_rows(path: &Path) -> io::Result<Vec<Vec<String>>> {
    let mut r = csv::Reader::from_path(path)
        .map_err(|e| io::Error::other(format!("{}: {e}", path.display())))?;
    let mut out = Vec::new();
    for rec in r.records() {
        let rec = rec.map_err(|e| io::Error::other(format!("{}: {e}", path.display())))?;
        out.push(rec.iter().map(str::to_string).collect());
    }
    Ok(out)
}
