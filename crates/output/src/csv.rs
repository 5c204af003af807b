//! CSV helpers for the `workspace` and `search` outputs.
//!
//! Numbers are written in the shortest form that parses back to the same `f64` (Rust's
//! `Display`, switching to exponent notation for very large or very small magnitudes),
//! infinities as `inf` / `-inf`. NaN is never written: it is an error, because a NaN in an
//! output file always hides a bug upstream.

use std::borrow::Cow;
use std::io::{self, Write};
use std::path::Path;

use crate::OutputError;
use crate::atomic::AtomicFile;

/// The header line of a workspace CSV file (without the line break).
pub const WORKSPACE_HEADER: &str = "x,y,z,feasible,margin";

/// The error of formatting a NaN.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("NaN cannot be written")]
pub struct NanError;

/// Formats `x` in its shortest round-trip form.
///
/// Magnitudes in `[1e-5, 1e16)` and zero are written in positional notation (`0.25`,
/// `-3`, `1e-5` as `0.00001`), others in exponent notation (`1e-7`, `1.5e20`); both are
/// the shortest digits that parse back to exactly `x`. Infinities give `inf` and `-inf`,
/// which Python's `float()` and numpy read. NaN is an error.
///
/// ```
/// use cablespace_output::csv::fmt_f64;
/// assert_eq!(fmt_f64(0.1).unwrap(), "0.1");
/// assert_eq!(fmt_f64(-2.0).unwrap(), "-2");
/// assert_eq!(fmt_f64(1e-7).unwrap(), "1e-7");
/// assert_eq!(fmt_f64(f64::NEG_INFINITY).unwrap(), "-inf");
/// assert!(fmt_f64(f64::NAN).is_err());
/// ```
pub fn fmt_f64(x: f64) -> Result<String, NanError> {
    let mut s = String::new();
    push_f64(&mut s, x)?;
    Ok(s)
}

/// Appends [`fmt_f64`]`(x)` to `out`.
pub fn push_f64(out: &mut String, x: f64) -> Result<(), NanError> {
    use std::fmt::Write as _;
    if x.is_nan() {
        return Err(NanError);
    }
    let a = x.abs();
    // Writing to a String cannot fail.
    if x == 0.0 || !x.is_finite() || (1e-5..1e16).contains(&a) {
        let _ = write!(out, "{x}");
    } else {
        let _ = write!(out, "{x:e}");
    }
    Ok(())
}

/// Writes [`fmt_f64`]`(x)` to `w`; a NaN gives an [`io::ErrorKind::InvalidData`] error.
pub fn write_f64<W: Write + ?Sized>(w: &mut W, x: f64) -> io::Result<()> {
    let mut s = String::with_capacity(24);
    push_f64(&mut s, x).map_err(|e| io::Error::new(io::ErrorKind::InvalidData, e))?;
    w.write_all(s.as_bytes())
}

/// Quotes a CSV field if it holds a comma, a double quote or a line break (RFC 4180).
///
/// ```
/// use cablespace_output::csv::escape_field;
/// assert_eq!(escape_field("R1"), "R1");
/// assert_eq!(escape_field("a,b"), "\"a,b\"");
/// assert_eq!(escape_field("say \"hi\""), "\"say \"\"hi\"\"\"");
/// ```
pub fn escape_field(field: &str) -> Cow<'_, str> {
    if field.contains([',', '"', '\n', '\r']) {
        Cow::Owned(format!("\"{}\"", field.replace('"', "\"\"")))
    } else {
        Cow::Borrowed(field)
    }
}

/// Writes one CSV record: the fields, escaped with [`escape_field`], joined by commas,
/// and a `\n`.
pub fn write_record<W, I, S>(w: &mut W, fields: I) -> io::Result<()>
where
    W: Write + ?Sized,
    I: IntoIterator<Item = S>,
    S: AsRef<str>,
{
    let mut line = String::new();
    for (i, f) in fields.into_iter().enumerate() {
        if i > 0 {
            line.push(',');
        }
        line.push_str(&escape_field(f.as_ref()));
    }
    line.push('\n');
    w.write_all(line.as_bytes())
}

/// Checks that a workspace row can be written; on failure returns what is wrong and the
/// value.
fn check_row(index: u64, point: [f64; 3], margin: f64) -> Result<(), (String, f64)> {
    for (axis, &c) in ["x", "y", "z"].iter().zip(&point) {
        if c.is_nan() {
            return Err((format!("{axis} of grid point {index}"), c));
        }
    }
    if margin.is_nan() {
        return Err((format!("margin of grid point {index}"), margin));
    }
    Ok(())
}

/// A streaming writer of workspace CSV: header [`WORKSPACE_HEADER`], one row per grid
/// point, `feasible` as `1`/`0`, numbers as [`fmt_f64`].
///
/// ```
/// use cablespace_output::csv::WorkspaceCsvWriter;
/// let mut w = WorkspaceCsvWriter::new(Vec::new()).unwrap();
/// w.write_row([0.0, 0.5, 1.0], true, 0.25).unwrap();
/// w.write_row([1.0, 0.5, 1.0], false, -3.0).unwrap();
/// let text = String::from_utf8(w.into_inner()).unwrap();
/// assert_eq!(text, "x,y,z,feasible,margin\n0,0.5,1,1,0.25\n1,0.5,1,0,-3\n");
/// ```
#[derive(Debug)]
pub struct WorkspaceCsvWriter<W: Write> {
    w: W,
    rows: u64,
    line: String,
}

impl<W: Write> WorkspaceCsvWriter<W> {
    /// Writes the header to `w`.
    pub fn new(mut w: W) -> io::Result<Self> {
        w.write_all(WORKSPACE_HEADER.as_bytes())?;
        w.write_all(b"\n")?;
        Ok(WorkspaceCsvWriter {
            w,
            rows: 0,
            line: String::with_capacity(96),
        })
    }

    /// Writes one row. A NaN coordinate or margin is an [`io::ErrorKind::InvalidData`]
    /// error naming the row (rows count from 0, like grid point indices) and nothing is
    /// written.
    pub fn write_row(&mut self, point: [f64; 3], feasible: bool, margin: f64) -> io::Result<()> {
        check_row(self.rows, point, margin).map_err(|(what, value)| {
            io::Error::new(
                io::ErrorKind::InvalidData,
                format!("{what} is {value}, which cannot be written"),
            )
        })?;
        self.line.clear();
        for c in point {
            // Cannot fail: checked above.
            let _ = push_f64(&mut self.line, c);
            self.line.push(',');
        }
        self.line.push_str(if feasible { "1," } else { "0," });
        let _ = push_f64(&mut self.line, margin);
        self.line.push('\n');
        self.w.write_all(self.line.as_bytes())?;
        self.rows += 1;
        Ok(())
    }

    /// The number of rows written so far (without the header).
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Returns the underlying writer (not flushed).
    pub fn into_inner(self) -> W {
        self.w
    }
}

/// Writes a whole workspace CSV (header and rows) to `w`; returns the number of rows.
pub fn write_workspace_csv<W, I>(w: W, rows: I) -> io::Result<u64>
where
    W: Write,
    I: IntoIterator<Item = ([f64; 3], bool, f64)>,
{
    let mut csv = WorkspaceCsvWriter::new(w)?;
    for (point, feasible, margin) in rows {
        csv.write_row(point, feasible, margin)?;
    }
    let n = csv.rows();
    csv.into_inner().flush()?;
    Ok(n)
}

/// Writes a workspace CSV file atomically (see [`crate::atomic`]); returns the number of
/// rows. A NaN gives [`OutputError::InvalidValue`] and leaves any existing file untouched.
pub fn save_workspace_csv<I>(path: impl AsRef<Path>, rows: I) -> Result<u64, OutputError>
where
    I: IntoIterator<Item = ([f64; 3], bool, f64)>,
{
    let path = path.as_ref();
    let file = AtomicFile::create(path)?;
    let mut csv = WorkspaceCsvWriter::new(file).map_err(|e| OutputError::io("write", path, e))?;
    for (point, feasible, margin) in rows {
        if let Err((what, value)) = check_row(csv.rows(), point, margin) {
            return Err(OutputError::InvalidValue {
                path: path.to_path_buf(),
                what,
                value,
            });
        }
        csv.write_row(point, feasible, margin)
            .map_err(|e| OutputError::io("write", path, e))?;
    }
    let n = csv.rows();
    csv.into_inner().commit()?;
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shortest_round_trip() {
        let cases = [
            0.1,
            -0.0,
            1.0 / 3.0,
            2.5e-5,
            9.99e-6,
            1e15,
            1e16,
            1.7976931348623157e308,
            5e-324,
            -123.456,
            std::f64::consts::PI,
        ];
        for x in cases {
            let s = fmt_f64(x).unwrap();
            let back: f64 = s.parse().unwrap();
            assert_eq!(back.to_bits(), x.to_bits(), "{x} -> {s}");
            assert!(s.len() <= 24, "{s}");
        }
        assert_eq!(fmt_f64(0.0).unwrap(), "0");
        assert_eq!(fmt_f64(-0.0).unwrap(), "-0");
        assert_eq!(fmt_f64(1e16).unwrap(), "1e16");
        assert_eq!(fmt_f64(1.5e-7).unwrap(), "1.5e-7");
        assert_eq!(fmt_f64(0.00001).unwrap(), "0.00001");
        assert_eq!(fmt_f64(f64::INFINITY).unwrap(), "inf");
        assert_eq!(fmt_f64(f64::NEG_INFINITY).unwrap(), "-inf");
    }

    #[test]
    fn nan_is_an_error() {
        assert_eq!(fmt_f64(f64::NAN), Err(NanError));
        let mut v = Vec::new();
        let e = write_f64(&mut v, f64::NAN).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidData);
        assert!(v.is_empty());
    }

    #[test]
    fn workspace_rows() {
        let rows = vec![
            ([0.0, 0.0, 0.0], true, 0.5),
            ([0.1, 0.2, 0.3], false, f64::NEG_INFINITY),
        ];
        let mut out = Vec::new();
        assert_eq!(write_workspace_csv(&mut out, rows).unwrap(), 2);
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "x,y,z,feasible,margin\n0,0,0,1,0.5\n0.1,0.2,0.3,0,-inf\n"
        );
    }

    #[test]
    fn nan_rows_are_rejected_with_their_index() {
        let mut w = WorkspaceCsvWriter::new(Vec::new()).unwrap();
        w.write_row([0.0; 3], true, 1.0).unwrap();
        let e = w.write_row([0.0; 3], true, f64::NAN).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidData);
        assert!(e.to_string().contains("margin of grid point 1"), "{e}");
        let e = w.write_row([0.0, f64::NAN, 0.0], true, 1.0).unwrap_err();
        assert!(e.to_string().contains("y of grid point 1"), "{e}");
        assert_eq!(w.rows(), 1);
        let text = String::from_utf8(w.into_inner()).unwrap();
        assert_eq!(text.lines().count(), 2);
    }

    #[test]
    fn save_is_atomic_and_names_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("ws.csv");
        let n = save_workspace_csv(&path, [([1.0, 2.0, 3.0], true, 0.0)]).unwrap();
        assert_eq!(n, 1);
        let good = std::fs::read_to_string(&path).unwrap();
        assert_eq!(good, "x,y,z,feasible,margin\n1,2,3,1,0\n");
        let err = save_workspace_csv(
            &path,
            [([1.0, 2.0, 3.0], true, 0.0), ([0.0; 3], false, f64::NAN)],
        )
        .unwrap_err();
        match &err {
            OutputError::InvalidValue { path: p, what, .. } => {
                assert_eq!(p, &path);
                assert_eq!(what, "margin of grid point 1");
            }
            other => panic!("{other:?}"),
        }
        assert!(err.to_string().contains("ws.csv"));
        assert_eq!(std::fs::read_to_string(&path).unwrap(), good);
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn records_are_escaped() {
        let mut out = Vec::new();
        write_record(&mut out, ["rank", "exits"]).unwrap();
        write_record(&mut out, vec!["1".to_string(), "A1,A2".to_string()]).unwrap();
        assert_eq!(String::from_utf8(out).unwrap(), "rank,exits\n1,\"A1,A2\"\n");
    }
}
