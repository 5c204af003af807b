//! Python arguments to engine values: modes, grids, algorithm names, `--set` values.

use crate::error::{Error, Result};
use cablespace_feasibility::{DEFAULT_ALGORITHM, by_name};
use cablespace_model::{Grid, Mode, Robot, parse_divisions};
use pyo3::prelude::*;
use pyo3::types::{PyList, PyString, PyTuple};

/// `mode`: `None` (the config's), `"hybrid"` or `"platform"`.
pub fn mode(robot: &Robot, mode: Option<&str>) -> Result<Mode> {
    match mode {
        None => Ok(robot.workspace.mode),
        Some(m) => m
            .parse::<Mode>()
            .map_err(|e| Error::value(format!("mode: {e}"))),
    }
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
        return parse_divisions(&s)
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

/// The config's grid box with `divisions` (or the config's grid).
pub fn grid(robot: &Robot, div: Option<[u32; 3]>) -> Result<Grid> {
    let g = &robot.workspace.grid;
    match div {
        None => Ok(g.clone()),
        Some(d) => Grid::new(g.min, g.max, d).map_err(|m| Error::value(format!("divisions: {m}"))),
    }
}

/// The algorithm name (default [`DEFAULT_ALGORITHM`]), checked against the registry.
pub fn algorithm(name: Option<&str>) -> Result<String> {
    let name = name.unwrap_or(DEFAULT_ALGORITHM);
    by_name(name).map_err(|e| Error::value(format!("algorithm: {e}")))?;
    Ok(name.to_string())
}

/// The algorithm name for `mode`: in equilibrium mode a tilt solver (default
/// `cablespace_equilibrium::DEFAULT_SOLVER`), else a feasibility algorithm ([`algorithm`]).
pub fn algorithm_for(mode: Mode, name: Option<&str>) -> Result<String> {
    if mode != Mode::Equilibrium {
        return algorithm(name);
    }
    let name = name.unwrap_or(cablespace_equilibrium::DEFAULT_SOLVER);
    cablespace_equilibrium::solver_by_name(name)
        .map_err(|e| Error::value(format!("algorithm: {e}")))?;
    Ok(name.to_string())
}

/// A tolerance: finite and ≥ 0.
pub fn tol(tol: f64) -> Result<f64> {
    if tol.is_finite() && tol >= 0.0 {
        Ok(tol)
    } else {
        Err(Error::value(format!(
            "tol: must be a finite number ≥ 0, got {tol}"
        )))
    }
}

/// A positive count (`top`, `threads`).
pub fn positive(name: &str, v: Option<i64>) -> Result<Option<usize>> {
    match v {
        None => Ok(None),
        Some(k) if k >= 1 => usize::try_from(k)
            .map(Some)
            .map_err(|_| Error::value(format!("{name}: {k} is too large"))),
        Some(k) => Err(Error::value(format!(
            "{name}: must be a positive integer, got {k}"
        ))),
    }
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
