//! The `cablespace` command-line interface.
//!
//! Exit codes: 0 success, 1 a failure of the engine or the machine (an I/O error, a solver
//! that gave no verdict), 2 bad input (config, flags, results directory), 130 interrupted.
#![deny(missing_docs)]

/// `println!` for the commands' stdout, without the standard macro's panic when stdout
/// cannot be written ([`stdout_write`]).
macro_rules! println {
    ($($arg:tt)*) => {
        $crate::stdout_write(format_args!("{}\n", format_args!($($arg)*)))
    };
}

/// `print!` likewise.
macro_rules! print {
    ($($arg:tt)*) => {
        $crate::stdout_write(format_args!($($arg)*))
    };
}

mod bench;
mod bench_tilt;
mod commands;
mod mcap_out;
mod trajectory_cmd;

use cablespace_model::Mode;
use cablespace_search::settings;
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// A failure with its exit code.
#[derive(Debug)]
pub struct Failure {
    /// Exit code.
    pub code: i32,
    /// Message for stderr.
    pub message: String,
}

impl Failure {
    /// Bad input: exit code 2.
    pub fn input(message: impl std::fmt::Display) -> Failure {
        Failure {
            code: 2,
            message: message.to_string(),
        }
    }

    /// An engine or I/O failure: exit code 1.
    pub fn runtime(message: impl std::fmt::Display) -> Failure {
        Failure {
            code: 1,
            message: message.to_string(),
        }
    }
}

/// Result of a command.
pub type CmdResult = Result<(), Failure>;

const ABOUT: &str = "Finds the best cable arrangement of a cable-driven parallel robot (CDPR) \
whose top plate carries a parallel spherical wrist driven by three cable loops.

For every arrangement (which anchor point of the plate goes to which exit point of the frame) \
it decides, at each point of a grid, whether the plate can be held in static equilibrium with \
cable tensions within [tension_min, tension_max], and ranks the arrangements by their \
workspace ratio R_S = N_S / number of grid points.";

const AFTER: &str = "Physics knobs (config keys, change them with --set KEY=VALUE):
  cables.tension_min, cables.tension_max   tension bounds t_min, t_max (N); cables only pull
  cables.singles                            n_SC, number of single-actuated cables
  cables.single_candidates                  anchors allowed for singles (the paper: [\"R1\",\"R6\",\"R11\"])
  wrist.moment_tolerance                    μ (N m): moment the wrist holds by static friction; with
                                            μ = 0 the 9-equation statics holds almost nowhere (see README)
  wrist.external_moment                     m_e, the moment applied to the sphere (F1, N m)
  platform.mass, platform.center_of_mass    the gravity wrench w_g
  platform.orientation_zyx_deg              the fixed plate orientation of the workspace
  workspace.mode                            platform (6 plate equations), hybrid (plate + wrist band) or
                                            equilibrium (frictionless wrist: the plate tilts to balance)
  workspace.tilt_max_deg                    θ_max (degrees, default 10): equilibrium mode counts a point
                                            when its least admissible tilt θ* is at most θ_max
  workspace.min, .max, .divisions           the grid: (n_x+1)(n_y+1)(n_z+1) points, ends included

Exit codes: 0 ok, 1 engine/I-O failure, 2 bad input, 130 interrupted.";

/// Command line.
#[derive(Debug, Parser)]
#[command(name = "cablespace", version, about = ABOUT, after_help = AFTER, max_term_width = 100)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The robot config: a file or the built-in robot, plus overrides.
#[derive(Debug, Args, Clone)]
pub struct ConfigArgs {
    /// Robot config (TOML, see `cablespace preset`). Default: the built-in robot ls2n-psw.
    #[arg(long, short = 'c', value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Overrides of config keys (`KEY=VALUE`, VALUE in TOML syntax), applied before
    /// validation; the help text below gives examples.
    #[arg(
        long = "set",
        value_name = "KEY=VALUE",
        help = "Override a config key before validation, VALUE in TOML syntax; repeatable. \
                E.g. --set wrist.moment_tolerance=0.05 --set \
                'cables.single_candidates=[\"R1\",\"R6\",\"R11\"]' \
                --set 'workspace.mode=\"platform\"' --set 'exit[0].position=[1.7,1.75,3.8]'."
    )]
    pub set: Vec<String>,
}

/// Mode, grid, algorithm: the knobs of a workspace evaluation.
#[derive(Debug, Args, Clone)]
pub struct EvalArgs {
    /// Statics to satisfy: `platform` (W_TP t + w_g = 0, the loops' strands act as plain
    /// cables), `hybrid` (plate equilibrium and |W_SW t + m_e|_k ≤ μ: the wrist holds at
    /// most μ by friction) or `equilibrium` (frictionless wrist: each loop circulates, the
    /// plate hangs on 3 + cables.singles effective cables — 5 for the built-in robot — and
    /// tilts until it balances; a point counts when some stable equilibrium with tensions in
    /// bounds has a tilt ≤ workspace.tilt_max_deg; with 6 to 8 effective cables the tilt is
    /// 0 where the level plate balances, else the least tilt of the region that does).
    /// Default: the config's workspace.mode.
    #[arg(long, value_name = "MODE", value_parser = settings::parse_mode)]
    pub mode: Option<Mode>,
    /// Grid divisions: N (all axes) or NX,NY,NZ; (n_x+1)(n_y+1)(n_z+1) points, ends
    /// included; 0 on an axis gives a single layer at workspace.min. Default: the config's.
    #[arg(long, value_name = "N|NX,NY,NZ", allow_hyphen_values = true,
          value_parser = settings::parse_divisions)]
    pub divisions: Option<[u32; 3]>,
    /// Feasibility algorithm (see `cablespace bench feasibility`); `reference` is the clarabel
    /// LP. Default: the fastest exact one. In equilibrium mode: `screen-sqp` (default: sound
    /// screen, SQP, coarse global scan), `screen-sqp-proof` (the same answers, and a deeper
    /// branch and bound proves most of the scan's infeasible ones; about 2× the time) or
    /// `reference` (dense global scan of the tilt ball).
    #[arg(long, value_name = "NAME")]
    pub algorithm: Option<String>,
    /// Boundary tolerance on the margin s*, as a fraction of cables.tension_max (the
    /// default 2e-7 is 1e-5 N for the built-in robot): points with |s*| < tol·t_max are
    /// boundary points, where two exact algorithms may disagree. A point counts as
    /// feasible when s* > −tol·t_max.
    #[arg(long, value_name = "FRACTION", default_value_t = cablespace_feasibility::DEFAULT_TOL,
          value_parser = settings::parse_tol, allow_hyphen_values = true)]
    pub tol: f64,
}

/// The output format of `workspace` and `trajectory` (each command's `--format` help says
/// what its rows hold).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Comma-separated values with a header row.
    Csv,
    /// One JSON object.
    Json,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print a built-in robot as commented TOML (a starting point for your own config).
    Preset {
        /// Preset name; without it, the list of presets.
        name: Option<String>,
    },
    /// Count exits N_e, anchor candidates N_a and arrangements N_CL (eq. 34); the last line is
    /// N_CL alone.
    Count {
        #[command(flatten)]
        config: ConfigArgs,
    },
    /// Show arrangement ID: for each cable, its anchor and its exit.
    Arrangement {
        /// Arrangement id, 0 ≤ ID < N_CL.
        id: String,
        #[command(flatten)]
        config: ConfigArgs,
        /// JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// The static workspace of arrangement ID: one row per grid point (x fastest), with the
    /// verdict and the margin s* (N); N_S and R_S on stderr.
    Workspace {
        /// Arrangement id.
        id: String,
        #[command(flatten)]
        config: ConfigArgs,
        #[command(flatten)]
        eval: EvalArgs,
        /// Output format: csv (one row per grid point; header x,y,z,feasible,margin, and in
        /// equilibrium mode x,y,z,feasible,margin,tilt_deg,rot_x,rot_y,rot_z then the tensions
        /// and the curvature) or json (the same fields).
        #[arg(long, value_enum, default_value_t = Format::Csv)]
        format: Format,
        /// Write to FILE (atomically) instead of stdout.
        #[arg(long, short = 'o', value_name = "FILE")]
        out: Option<PathBuf>,
        /// Also write a Foxglove scene of the arrangement and its workspace (MCAP).
        #[arg(long, value_name = "FILE")]
        mcap: Option<PathBuf>,
        /// Platform and hybrid modes: add the tensions `ten_<cable>` (N) of every feasible
        /// point (empty elsewhere), with the method of --distribution.
        #[arg(long)]
        tensions: bool,
        /// With --tensions: `max-margin` (the margin LP's tensions, default) or `min-norm`
        /// (the least 2-norm tensions within the bounds).
        #[arg(
            long,
            value_name = "METHOD",
            default_value = "max-margin",
            requires = "tensions"
        )]
        distribution: String,
    },
    /// Evaluate every arrangement in parallel and rank them by R_S; writes ranking.csv,
    /// summary.json and best_workspace.csv to DIR.
    Search(commands::SearchArgs),
    /// Merge shard directories (from `search --shard I/N`) into OUT: the same files one
    /// search writes.
    Merge {
        /// Output directory.
        out: PathBuf,
        /// Shard directories, all N of them.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
    },
    /// Benchmarks and agreement checks of the feasibility algorithms.
    #[command(subcommand)]
    Bench(bench::BenchCommand),
    /// Drive arrangement ID along a trajectory: per sample the commanded position, the
    /// wheel angles, the winch lengths computed for a level plate, and the pose the plate
    /// settles to under those commands (its tilt is the parasitic inclination), with the
    /// tensions and the stability there. Summary on stderr.
    Trajectory(trajectory_cmd::TrajectoryArgs),
}

/// Writes to stdout for [`println!`] and [`print!`]. A reader that closed the pipe chose to
/// stop reading: the process ends quietly with code 0. Any other write error (a full disk)
/// ends it with a message naming stdout and code 1, instead of a panic. Output files are
/// unaffected: they are written atomically elsewhere, never to stdout.
fn stdout_write(args: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let mut so = std::io::stdout().lock();
    if let Err(e) = so.write_fmt(args).and_then(|()| so.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        let _ = writeln!(std::io::stderr(), "error: stdout: {e}");
        std::process::exit(1);
    }
}

/// Runs the CLI on the process arguments; returns the exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    if let Err(e) = cablespace_cpu::Level::cap() {
        eprintln!("error: {e}");
        return 2;
    }
    match dispatch(cli) {
        Ok(()) => 0,
        Err(f) => {
            if !f.message.is_empty() {
                eprintln!("error: {}", f.message);
            }
            f.code
        }
    }
}

fn dispatch(cli: Cli) -> CmdResult {
    match cli.command {
        Command::Preset { name } => commands::preset(name.as_deref()),
        Command::Count { config } => commands::count(&config),
        Command::Arrangement { id, config, json } => commands::arrangement(&id, &config, json),
        Command::Workspace {
            id,
            config,
            eval,
            format,
            out,
            mcap,
            tensions,
            distribution,
        } => commands::workspace(
            &id,
            &config,
            &eval,
            format,
            out.as_deref(),
            mcap.as_deref(),
            tensions.then_some(distribution.as_str()),
        ),
        Command::Search(args) => commands::search(&args),
        Command::Merge { out, dirs } => commands::merge(&out, &dirs),
        Command::Bench(b) => bench::run(b),
        Command::Trajectory(t) => trajectory_cmd::run(&t),
    }
}
