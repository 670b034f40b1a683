//! Small CSV tables: a header and rows of numbers or strings.
//!
//! Floats are written with Rust's shortest round-trip formatting (`{:?}`: `0.1`, `1.0`,
//! `1e-7`, `NaN`, `inf`, `-inf`), so parsing a cell back with `str::parse::<f64>` (or numpy,
//! pandas) gives the bit-identical value. Fields are quoted (RFC 4180) only when they contain
//! a comma, a quote or a line break. Lines end in `\n`.

use crate::{Error, Result};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Shortest text that parses back to exactly `x`.
pub fn format_f64(x: f64) -> String {
    format!("{x:?}")
}

/// A row of a numeric table whose columns are a struct's fields, in declaration order: the
/// header and the cells come from one list, so they cannot drift apart. Implement it with
/// [`table_row!`](crate::table_row).
pub trait TableRow {
    /// The column names, in order.
    const COLUMNS: &'static [&'static str];
    /// The row's values, in [`COLUMNS`](Self::COLUMNS) order.
    fn cells(&self) -> Vec<f64>;
}

/// Declares a struct of `f64` fields and its [`TableRow`] implementation: the columns are the
/// field names in declaration order.
///
/// ```
/// paradyn_record::table_row! {
///     /// A sample.
///     #[derive(Default)]
///     pub struct Sample {
///         pub t_s: f64,
///         pub z_m: f64,
///     }
/// }
/// use paradyn_record::csv::TableRow;
/// assert_eq!(Sample::COLUMNS, ["t_s", "z_m"]);
/// assert_eq!(Sample { t_s: 1.0, z_m: 2.0 }.cells(), [1.0, 2.0]);
/// ```
#[macro_export]
macro_rules! table_row {
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident {
            $( $(#[$fmeta:meta])* $fvis:vis $field:ident : f64 ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        $vis struct $name {
            $( $(#[$fmeta])* $fvis $field: f64 ),*
        }
        impl $crate::csv::TableRow for $name {
            const COLUMNS: &'static [&'static str] = &[$(stringify!($field)),*];
            fn cells(&self) -> Vec<f64> {
                vec![$(self.$field),*]
            }
        }
    };
}

/// One cell of a mixed row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cell<'a> {
    Num(f64),
    Int(i64),
    Str(&'a str),
}

impl From<f64> for Cell<'_> {
    fn from(x: f64) -> Self {
        Cell::Num(x)
    }
}

impl From<i64> for Cell<'_> {
    fn from(x: i64) -> Self {
        Cell::Int(x)
    }
}

impl<'a> From<&'a str> for Cell<'a> {
    fn from(s: &'a str) -> Self {
        Cell::Str(s)
    }
}

fn write_field(out: &mut impl Write, field: &str) -> std::io::Result<()> {
    if field.contains([',', '"', '\n', '\r']) {
        write!(out, "\"{}\"", field.replace('"', "\"\""))
    } else {
        out.write_all(field.as_bytes())
    }
}

/// Writes one CSV record (fields quoted as needed, `\n` terminated).
pub fn write_record<'a>(
    out: &mut impl Write,
    fields: impl IntoIterator<Item = &'a str>,
) -> std::io::Result<()> {
    for (i, f) in fields.into_iter().enumerate() {
        if i > 0 {
            out.write_all(b",")?;
        }
        write_field(out, f)?;
    }
    out.write_all(b"\n")
}

/// A CSV file being written row by row. Every row must have as many cells as the header.
pub struct CsvWriter<W: Write = BufWriter<File>> {
    out: W,
    columns: usize,
    path: PathBuf,
    line: String,
    /// The file being written until [`finish`](Self::finish) renames it to `path`.
    partial: Option<PathBuf>,
}

impl CsvWriter<BufWriter<File>> {
    /// Starts `path`: the rows go to `path.partial` ([`crate::rundir::partial_path`]), which
    /// [`finish`](Self::finish) renames to `path`, so `path` never holds half a table.
    pub fn create(path: impl AsRef<Path>, header: &[&str]) -> Result<Self> {
        let path = path.as_ref();
        let partial = crate::rundir::partial_path(path);
        let file = File::create(&partial).map_err(Error::io(&partial))?;
        let mut w = Self::with_path(BufWriter::new(file), header, path.to_path_buf())?;
        w.partial = Some(partial);
        Ok(w)
    }
}

impl<W: Write> CsvWriter<W> {
    /// Writes to any writer (errors then name no file).
    pub fn new(out: W, header: &[&str]) -> Result<Self> {
        Self::with_path(out, header, PathBuf::from("<csv stream>"))
    }

    fn with_path(mut out: W, header: &[&str], path: PathBuf) -> Result<Self> {
        if header.is_empty() {
            return Err(Error::InvalidInput(format!(
                "{}: a CSV table needs at least one column",
                path.display()
            )));
        }
        write_record(&mut out, header.iter().copied()).map_err(Error::io(&path))?;
        Ok(CsvWriter {
            out,
            columns: header.len(),
            path,
            line: String::new(),
            partial: None,
        })
    }

    fn check_len(&self, n: usize) -> Result<()> {
        if n != self.columns {
            return Err(Error::InvalidInput(format!(
                "{}: row has {n} cells but the header has {} columns",
                self.path.display(),
                self.columns
            )));
        }
        Ok(())
    }

    /// Writes a row of numbers.
    pub fn write_row(&mut self, row: &[f64]) -> Result<()> {
        self.check_len(row.len())?;
        self.line.clear();
        for (i, x) in row.iter().enumerate() {
            if i > 0 {
                self.line.push(',');
            }
            use std::fmt::Write as _;
            let _ = write!(self.line, "{x:?}");
        }
        self.line.push('\n');
        self.out
            .write_all(self.line.as_bytes())
            .map_err(Error::io(&self.path))
    }

    /// Writes a row of mixed cells.
    pub fn write_cells(&mut self, row: &[Cell<'_>]) -> Result<()> {
        self.check_len(row.len())?;
        let texts: Vec<std::borrow::Cow<'_, str>> = row
            .iter()
            .map(|c| match c {
                Cell::Num(x) => format_f64(*x).into(),
                Cell::Int(i) => i.to_string().into(),
                Cell::Str(s) => (*s).into(),
            })
            .collect();
        write_record(&mut self.out, texts.iter().map(|s| s.as_ref())).map_err(Error::io(&self.path))
    }

    /// Flushes, gives a file its final name, and returns the writer.
    pub fn finish(mut self) -> Result<W> {
        self.out.flush().map_err(Error::io(&self.path))?;
        if let Some(partial) = self.partial.take() {
            std::fs::rename(&partial, &self.path).map_err(Error::io(&self.path))?;
        }
        Ok(self.out)
    }
}

/// Writes a whole numeric table to `path`: `header`, then `rows` (each as long as `header`).
pub fn write_table(path: impl AsRef<Path>, header: &[&str], rows: &[Vec<f64>]) -> Result<()> {
    let mut w = CsvWriter::create(path, header)?;
    for r in rows {
        w.write_row(r)?;
    }
    w.finish().map(drop)
}

/// Writes columns of equal length as a table (`columns[j][i]` is row i, column j).
pub fn write_columns(path: impl AsRef<Path>, header: &[&str], columns: &[&[f64]]) -> Result<()> {
    let path = path.as_ref();
    if columns.len() != header.len() {
        return Err(Error::InvalidInput(format!(
            "{}: {} columns but {} header names",
            path.display(),
            columns.len(),
            header.len()
        )));
    }
    let n = columns.first().map_or(0, |c| c.len());
    if let Some((j, c)) = columns.iter().enumerate().find(|(_, c)| c.len() != n) {
        return Err(Error::InvalidInput(format!(
            "{}: column `{}` has {} values, expected {n}",
            path.display(),
            header[j],
            c.len()
        )));
    }
    let mut w = CsvWriter::create(path, header)?;
    let mut row = vec![0.0; columns.len()];
    for i in 0..n {
        for (r, c) in row.iter_mut().zip(columns) {
            *r = c[i];
        }
        w.write_row(&row)?;
    }
    w.finish().map(drop)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn awkward_floats() -> Vec<f64> {
        let mut v = vec![
            0.0,
            -0.0,
            0.1,
            1.0 / 3.0,
            -2.5e-310, // subnormal
            f64::MIN_POSITIVE,
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            1e21,
            123_456_789.123_456_79,
            9.81,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        // A deterministic spread of bit patterns (xorshift), skipping NaNs.
        let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
        while v.len() < 500 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let x = f64::from_bits(s);
            if !x.is_nan() {
                v.push(x);
            }
        }
        v
    }

    #[test]
    fn floats_round_trip_bit_identical() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        let vals = awkward_floats();
        let rows: Vec<Vec<f64>> = vals.chunks(2).map(|c| c.to_vec()).collect();
        write_table(&path, &["a", "b"], &rows).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("a,b"));
        let back: Vec<f64> = lines
            .flat_map(|l| l.split(',').map(|c| c.parse::<f64>().unwrap()))
            .collect();
        assert_eq!(back.len(), vals.len());
        for (a, b) in vals.iter().zip(&back) {
            assert_eq!(a.to_bits(), b.to_bits(), "{a:?} came back as {b:?}");
        }
    }

    /// A streamed table appears under its name only when finished (issue 13): a run killed
    /// while writing leaves `NAME.partial`, never half a `NAME`.
    #[test]
    fn a_table_is_under_its_name_only_when_complete() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        std::fs::write(&path, "old,run\n1,2\n").unwrap();
        let partial = crate::rundir::partial_path(&path);
        let mut w = CsvWriter::create(&path, &["a"]).unwrap();
        w.write_row(&[1.0]).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old,run\n1,2\n");
        assert!(partial.exists());
        w.finish().unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "a\n1.0\n");
        assert!(!partial.exists());
        // Dropped unfinished (an error path): the partial file stays, the name is untouched.
        let mut w = CsvWriter::create(&path, &["b"]).unwrap();
        w.write_row(&[2.0]).unwrap();
        drop(w);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "a\n1.0\n");
        assert!(partial.exists());
    }

    #[test]
    fn nan_is_written_and_parses_back() {
        let mut w = CsvWriter::new(Vec::new(), &["x"]).unwrap();
        w.write_row(&[f64::NAN]).unwrap();
        let text = String::from_utf8(w.finish().unwrap()).unwrap();
        assert_eq!(text, "x\nNaN\n");
        assert!("NaN".parse::<f64>().unwrap().is_nan());
    }

    #[test]
    fn strings_are_quoted_only_when_needed() {
        let mut w = CsvWriter::new(Vec::new(), &["name", "value", "n"]).unwrap();
        w.write_cells(&[Cell::Str("plain"), Cell::Num(0.5), Cell::Int(3)])
            .unwrap();
        w.write_cells(&["a,b".into(), Cell::Num(1.0), Cell::Int(-1)])
            .unwrap();
        w.write_cells(&["say \"hi\"".into(), Cell::Num(2.0), Cell::Int(0)])
            .unwrap();
        let text = String::from_utf8(w.finish().unwrap()).unwrap();
        assert_eq!(
            text,
            "name,value,n\nplain,0.5,3\n\"a,b\",1.0,-1\n\"say \"\"hi\"\"\",2.0,0\n"
        );
    }

    #[test]
    fn row_length_mismatch_is_an_error() {
        let mut w = CsvWriter::new(Vec::new(), &["a", "b"]).unwrap();
        let err = w.write_row(&[1.0]).unwrap_err();
        assert!(err.to_string().contains("1 cells"), "{err}");
    }

    #[test]
    fn columns_must_have_equal_length() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("c.csv");
        let err = write_columns(&p, &["t", "z"], &[&[0.0, 1.0], &[5.0]]).unwrap_err();
        assert!(err.to_string().contains("column `z`"), "{err}");
        write_columns(&p, &["t", "z"], &[&[0.0, 1.0], &[5.0, 4.0]]).unwrap();
        assert_eq!(
            std::fs::read_to_string(&p).unwrap(),
            "t,z\n0.0,5.0\n1.0,4.0\n"
        );
    }
}

#[cfg(test)]
mod proptests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn any_float_round_trips(bits in any::<u64>()) {
            let x = f64::from_bits(bits);
            let back: f64 = format_f64(x).parse().unwrap();
            if x.is_nan() {
                prop_assert!(back.is_nan());
            } else {
                prop_assert_eq!(back.to_bits(), x.to_bits());
            }
        }
    }
}
