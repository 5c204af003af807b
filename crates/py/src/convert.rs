//! Python arguments to engine values: modes, divisions, algorithm names, `--set` values;
//! the run settings are checked in [`cablespace_search::settings`], as the CLI's are.

use crate::error::{Error, Result};
use cablespace_feasibility::DEFAULT_ALGORITHM;
use cablespace_model::{Mode, Robot};
use cablespace_search::settings::{self, Requested, RunSettings};
use pyo3::prelude::*;
use pyo3::types::{PyList, PyString, PyTuple};

/// `mode`: `None` (the config's), `"hybrid"`, `"platform"` or `"equilibrium"`.
pub fn mode(mode: Option<&str>) -> Result<Option<Mode>> {
    mode.map(|m| settings::parse_mode(m).map_err(|e| Error::value(format!("mode: {e}"))))
        .transpose()
}

/// The run settings of a call, checked in [`cablespace_search::settings`] (as the CLI's
/// flags are); an error names the argument.
pub fn settings(robot: &Robot, requested: Requested) -> Result<RunSettings> {
    requested
        .resolve(robot)
        .map_err(|e| Error::value(e.to_string()))
}

/// `divisions`: `None` (the config's), an int N, a string `"N"` / `"NX,NY,NZ"`, or a
/// sequence of three ints.
pub fn divisions(obj: Option<&Bound<'_, PyAny>>) -> Result<Option<[u32; 3]>> {
    let Some(obj) = obj else { return Ok(None) };
    if obj.is_none() {
        return Ok(None);
    }
    let bad = || {
        Error::value(format!(
            "divisions: expected an int N ≥ 0, three ints (NX, NY, NZ) or a string \
             \"N\"/\"NX,NY,NZ\", got {}",
            obj.repr()
                .map_or_else(|_| "?".to_string(), |r| r.to_string())
        ))
    };
    if let Ok(s) = obj.downcast::<PyString>() {
        let s = s.to_cow()?;
        return settings::parse_divisions(&s)
            .map(Some)
            .map_err(|m| Error::value(format!("divisions: {m}")));
    }
    if obj.extract::<bool>().is_ok() {
        return Err(bad());
    }
    if let Ok(n) = obj.extract::<i64>() {
        let n = u32::try_from(n).map_err(|_| bad())?;
        return Ok(Some([n, n, n]));
    }
    let v: Vec<i64> = obj.extract().map_err(|_| bad())?;
    match v.as_slice() {
        [x, y, z] => {
            let c = |n: i64| u32::try_from(n).map_err(|_| bad());
            Ok(Some([c(*x)?, c(*y)?, c(*z)?]))
        }
        _ => Err(bad()),
    }
}

/// The algorithm name (default [`DEFAULT_ALGORITHM`]), checked against the registry.
pub fn algorithm(name: Option<&str>) -> Result<String> {
    settings::parse_algorithm(name.unwrap_or(DEFAULT_ALGORITHM))
        .map_err(|e| Error::value(format!("algorithm: {e}")))
}

/// A tolerance: finite and ≥ 0.
pub fn tol(tol: f64) -> Result<f64> {
    settings::check_tol(tol).map_err(|e| Error::value(format!("tol: {e}")))
}

/// A positive count (`top`, `threads`).
pub fn positive(name: &str, v: Option<i64>) -> Result<Option<usize>> {
    v.map(|k| settings::check_positive(k).map_err(|e| Error::value(format!("{name}: {e}"))))
        .transpose()
}

/// `threads`: a positive count up to [`settings::max_threads`].
pub fn threads(v: Option<i64>) -> Result<Option<usize>> {
    positive("threads", v)?
        .map(|n| settings::check_threads(n).map_err(|e| Error::value(format!("threads: {e}"))))
        .transpose()
}

/// A TOML string literal.
pub fn toml_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            '\r' => out.push_str("\\r"),
            c if c.is_control() => out.push_str(&format!("\\u{:04X}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn toml_float(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        // `{:?}` always has a `.` or an exponent, both valid TOML floats.
        format!("{x:?}")
    }
}

/// The value of `with_set` as TOML text. A `str` at the top is TOML syntax, as the CLI's
/// `--set KEY=VALUE` takes it; bools, ints, floats and sequences (lists, tuples, numpy
/// arrays) are converted, and a `str` inside a sequence is a TOML string.
pub fn toml_value(obj: &Bound<'_, PyAny>, top: bool) -> Result<String> {
    if let Ok(s) = obj.downcast::<PyString>() {
        let s = s.to_cow()?;
        return Ok(if top { s.to_string() } else { toml_string(&s) });
    }
    if let Ok(b) = obj.extract::<bool>() {
        return Ok(b.to_string());
    }
    if let Ok(i) = obj.extract::<i64>() {
        return Ok(i.to_string());
    }
    if let Ok(x) = obj.extract::<f64>() {
        return Ok(toml_float(x));
    }
    // numpy arrays and other sequences.
    let seq = if obj.hasattr("tolist")? && !obj.is_instance_of::<PyList>() {
        obj.call_method0("tolist")?
    } else {
        obj.clone()
    };
    if seq.is_instance_of::<PyList>() || seq.is_instance_of::<PyTuple>() {
        let items: Vec<String> = seq
            .try_iter()?
            .map(|it| toml_value(&it?, false))
            .collect::<Result<_>>()?;
        return Ok(format!("[{}]", items.join(", ")));
    }
    if !std::ptr::eq(seq.as_ptr(), obj.as_ptr()) {
        // `tolist()` of a 0-d array gives a scalar.
        return toml_value(&seq, top);
    }
    Err(Error::value(format!(
        "value: cannot express a {} in TOML (use a str in TOML syntax, a bool, an int, a \
         float or a list of these)",
        obj.get_type().name()?
    )))
}
