//! Run settings: the one place that turns what a caller asks for (the CLI's flags, the
//! Python arguments) into checked values — mode, grid divisions, algorithm, tolerance,
//! threads, `top` and shard.
//!
//! The parsers of single values ([`parse_mode`], [`parse_divisions`], [`parse_algorithm`],
//! [`parse_tol`], [`parse_positive`], [`parse_shard`]) are what the CLI's clap flags use as
//! `value_parser`s; [`Requested::resolve`] checks the values together against a robot.
//! An error says which [`Setting`] it is about, so that the CLI can name the flag
//! (`--divisions`) and Python the argument (`divisions`).

use crate::search::Shard;
use cablespace_equilibrium::{DEFAULT_SOLVER, solver_by_name};
use cablespace_feasibility::{DEFAULT_ALGORITHM, DEFAULT_TOL, by_name};
use cablespace_model::{Grid, Mode, Robot};

/// A setting of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Setting {
    /// Statics mode.
    Mode,
    /// Grid divisions.
    Divisions,
    /// Feasibility algorithm.
    Algorithm,
    /// Boundary tolerance.
    Tol,
    /// Worker threads.
    Threads,
    /// Keep the K best.
    Top,
    /// Part of the search.
    Shard,
}

impl Setting {
    /// The name of the setting as an argument (Python): `mode`, `divisions`, ….
    pub fn name(self) -> &'static str {
        match self {
            Setting::Mode => "mode",
            Setting::Divisions => "divisions",
            Setting::Algorithm => "algorithm",
            Setting::Tol => "tol",
            Setting::Threads => "threads",
            Setting::Top => "top",
            Setting::Shard => "shard",
        }
    }

    /// The command-line flag of the setting: `--mode`, `--divisions`, ….
    pub fn flag(self) -> String {
        format!("--{}", self.name())
    }
}

/// A bad setting: which one, and why (the message does not repeat the setting's name).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}: {message}", setting.name())]
pub struct SettingError {
    /// The setting.
    pub setting: Setting,
    /// Why it is refused.
    pub message: String,
}

impl SettingError {
    fn new(setting: Setting, message: impl Into<String>) -> SettingError {
        SettingError {
            setting,
            message: message.into(),
        }
    }
}

/// A mode name: `platform`, `hybrid` or `equilibrium`.
pub fn parse_mode(s: &str) -> Result<Mode, String> {
    s.parse()
}

/// Divisions `N` (all axes) or `NX,NY,NZ`.
pub fn parse_divisions(s: &str) -> Result<[u32; 3], String> {
    cablespace_model::parse_divisions(s)
}

/// A feasibility algorithm name (or alias) of the registry, returned as its name (an
/// alias such as `seidel2-reuse` becomes `seidel-2d-n8-reuse`: one run, one hash).
pub fn parse_algorithm(s: &str) -> Result<String, String> {
    by_name(s).map_err(|e| e.to_string())?;
    Ok(cablespace_feasibility::canonical_name(s)
        .unwrap_or(s)
        .to_string())
}

/// The algorithm of a run in `mode`, by its name: in equilibrium mode a tilt solver
/// (default [`DEFAULT_SOLVER`]), in the others a feasibility algorithm (default
/// [`DEFAULT_ALGORITHM`]).
pub fn algorithm_for(mode: Mode, name: Option<&str>) -> Result<String, String> {
    if mode == Mode::Equilibrium {
        let name = name.unwrap_or(DEFAULT_SOLVER);
        solver_by_name(name).map_err(|e| e.to_string())?;
        Ok(name.to_string())
    } else {
        parse_algorithm(name.unwrap_or(DEFAULT_ALGORITHM))
    }
}

/// The largest boundary tolerance of a workspace or a search, as a fraction of t_max: the
/// band |s*| < tol·t_max is for rounding; a wider one would count clearly infeasible points
/// (tensions newtons beyond their bounds) as feasible.
pub const MAX_TOL: f64 = 1e-3;

/// The boundary tolerance of a workspace or a search (`--tol`, a fraction of t_max): a
/// finite number in [0, [`MAX_TOL`]].
pub fn parse_tol(s: &str) -> Result<f64, String> {
    let tol: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number"))?;
    check_boundary_tol(tol)
}

/// Checks the boundary tolerance of a workspace or a search: [`check_tol`], and at most
/// [`MAX_TOL`].
pub fn check_boundary_tol(tol: f64) -> Result<f64, String> {
    let tol = check_tol(tol)?;
    if tol > MAX_TOL {
        return Err(format!(
            "must be at most {MAX_TOL} (a fraction of cables.tension_max: the band is for \
             rounding, and a wider one counts points with tensions beyond their bounds as \
             feasible), got {tol}"
        ));
    }
    Ok(tol)
}

/// Checks a tolerance: finite and ≥ 0.
pub fn check_tol(tol: f64) -> Result<f64, String> {
    if tol.is_finite() && tol >= 0.0 {
        Ok(tol)
    } else {
        Err(format!("must be a finite number ≥ 0, got {tol}"))
    }
}

/// A positive integer (`top`, `threads`) written as text.
pub fn parse_positive(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(0) | Err(_) => Err(format!("`{s}` is not a positive integer")),
        Ok(k) => Ok(k),
    }
}

/// A positive integer (`top`, `threads`) given as a signed integer (Python's `int`).
pub fn check_positive(k: i64) -> Result<usize, String> {
    if k < 1 {
        return Err(format!("must be a positive integer, got {k}"));
    }
    usize::try_from(k).map_err(|_| format!("{k} is too large"))
}

/// Most worker threads a run accepts: four per core of this machine, and at least 16. Each
/// search thread keeps its own certificate pools (about 80 MB on the default grid, up to
/// 256 MB on huge ones), so thousands of threads would exhaust the memory, and threads
/// beyond the cores add no speed.
pub fn max_threads() -> usize {
    std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .saturating_mul(4)
        .max(16)
}

/// Checks a thread count: 1 to [`max_threads`].
pub fn check_threads(n: usize) -> Result<usize, String> {
    let max = max_threads();
    if n == 0 {
        Err("must be a positive integer, got 0".into())
    } else if n > max {
        Err(format!(
            "{n} threads are more than this machine can use: at most {max} (4 per core, at \
             least 16); each search thread keeps its own certificate pools, about 80 MB on the \
             default grid"
        ))
    } else {
        Ok(n)
    }
}

/// A shard `I/N`, 0 ≤ I < N.
pub fn parse_shard(s: &str) -> Result<Shard, String> {
    s.parse()
}

/// Checks a shard given by its numbers: 0 ≤ index < count.
pub fn check_shard(shard: Shard) -> Result<Shard, String> {
    if shard.count == 0 || shard.index >= shard.count {
        return Err(format!(
            "shard {shard}: expected I/N with 0 ≤ I < N (index < count)"
        ));
    }
    Ok(shard)
}

/// What a caller asks for; `None` takes the default: the config's mode and grid, the
/// fastest exact algorithm of the mode ([`algorithm_for`]), [`DEFAULT_TOL`], all cores,
/// every arrangement, the whole search.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Requested {
    /// Statics mode.
    pub mode: Option<Mode>,
    /// Grid divisions (the config's box).
    pub divisions: Option<[u32; 3]>,
    /// Algorithm name or alias.
    pub algorithm: Option<String>,
    /// Boundary tolerance (a fraction of t_max).
    pub tol: Option<f64>,
    /// Worker threads.
    pub threads: Option<usize>,
    /// Keep the K best.
    pub top: Option<usize>,
    /// Part of the search.
    pub shard: Option<Shard>,
}

/// Checked settings of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSettings {
    /// Statics mode.
    pub mode: Mode,
    /// The grid.
    pub grid: Grid,
    /// Algorithm name, as requested (it enters the run key).
    pub algorithm: String,
    /// Boundary tolerance (a fraction of t_max).
    pub tol: f64,
    /// Worker threads (`None`: all cores).
    pub threads: Option<usize>,
    /// Keep the K best (`None`: rank all).
    pub top: Option<usize>,
    /// Part of the search (`0/1`: all of it).
    pub shard: Shard,
}

impl Requested {
    /// The checked settings for `robot`.
    pub fn resolve(&self, robot: &Robot) -> Result<RunSettings, SettingError> {
        let mode = self.mode.unwrap_or(robot.workspace.mode);
        let config_grid = &robot.workspace.grid;
        let grid = match self.divisions {
            None => config_grid.clone(),
            Some(d) => Grid::new(config_grid.min, config_grid.max, d)
                .map_err(|m| SettingError::new(Setting::Divisions, m))?,
        };
        let algorithm = algorithm_for(mode, self.algorithm.as_deref())
            .map_err(|m| SettingError::new(Setting::Algorithm, m))?;
        let tol = check_boundary_tol(self.tol.unwrap_or(DEFAULT_TOL))
            .map_err(|m| SettingError::new(Setting::Tol, m))?;
        let positive = |setting: Setting, v: Option<usize>| match v {
            Some(0) => Err(SettingError::new(
                setting,
                "must be a positive integer, got 0",
            )),
            v => Ok(v),
        };
        let threads = self
            .threads
            .map(check_threads)
            .transpose()
            .map_err(|m| SettingError::new(Setting::Threads, m))?;
        let top = positive(Setting::Top, self.top)?;
        let shard = check_shard(self.shard.unwrap_or_default())
            .map_err(|m| SettingError::new(Setting::Shard, m))?;
        Ok(RunSettings {
            mode,
            grid,
            algorithm,
            tol,
            threads,
            top,
            shard,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot() -> Robot {
        let text = cablespace_model::preset_text(cablespace_model::DEFAULT_PRESET).unwrap();
        Robot::from_toml_with(text, &[]).unwrap()
    }

    #[test]
    fn defaults_are_the_config_and_the_fastest_algorithm() {
        let r = robot();
        let s = Requested::default().resolve(&r).unwrap();
        assert_eq!(s.mode, r.workspace.mode);
        assert_eq!(s.grid, r.workspace.grid);
        assert_eq!(s.algorithm, DEFAULT_ALGORITHM);
        assert_eq!(s.tol, DEFAULT_TOL);
        assert_eq!((s.threads, s.top, s.shard), (None, None, Shard::default()));
    }

    #[test]
    fn each_bad_value_names_its_setting() {
        let r = robot();
        let bad = |q: Requested| q.resolve(&r).unwrap_err().setting;
        let q = Requested::default;
        assert_eq!(
            bad(Requested {
                algorithm: Some("simplex9".into()),
                ..q()
            }),
            Setting::Algorithm
        );
        assert_eq!(
            bad(Requested {
                tol: Some(f64::NAN),
                ..q()
            }),
            Setting::Tol
        );
        assert_eq!(
            bad(Requested {
                threads: Some(0),
                ..q()
            }),
            Setting::Threads
        );
        assert_eq!(
            bad(Requested {
                top: Some(0),
                ..q()
            }),
            Setting::Top
        );
        assert_eq!(
            bad(Requested {
                shard: Some(Shard { index: 2, count: 2 }),
                ..q()
            }),
            Setting::Shard
        );
        assert_eq!(
            bad(Requested {
                divisions: Some([u32::MAX; 3]),
                ..q()
            }),
            Setting::Divisions
        );
        let e = Requested {
            tol: Some(-1.0),
            ..q()
        }
        .resolve(&r)
        .unwrap_err();
        assert_eq!(e.to_string(), "tol: must be a finite number ≥ 0, got -1");
        assert_eq!(e.setting.flag(), "--tol");
    }

    #[test]
    fn text_parsers_refuse_what_they_should() {
        assert!(parse_mode("magic").unwrap_err().contains("magic"));
        assert_eq!(parse_divisions("2,1,0"), Ok([2, 1, 0]));
        assert!(parse_divisions("1,2").is_err());
        assert!(parse_tol("-1").is_err() && parse_tol("x").is_err());
        assert!(parse_tol("1e-3").is_ok() && parse_tol("0.0011").is_err());
        assert_eq!(parse_tol("1e-6"), Ok(1e-6));
        assert!(parse_positive("0").is_err() && parse_positive("-2").is_err());
        assert_eq!(parse_positive(" 3 "), Ok(3));
        assert!(check_positive(0).is_err() && check_positive(-1).is_err());
        assert!(parse_shard("3/2").is_err());
        assert_eq!(
            parse_algorithm("seidel2-reuse").as_deref(),
            Ok("seidel-2d-n8-reuse")
        );
        assert!(parse_algorithm("simplex9").is_err());
        assert_eq!(
            algorithm_for(Mode::Equilibrium, None).as_deref(),
            Ok(DEFAULT_SOLVER)
        );
        assert!(algorithm_for(Mode::Equilibrium, Some("seidel2-reuse")).is_err());
        assert!(algorithm_for(Mode::Hybrid, Some(DEFAULT_SOLVER)).is_err());
    }
}
