//! What a run reports: its [`Summary`], written as the run's `result.csv` and as its row of
//! the experiment's `summary.csv`. The columns are declared once, in [`COLUMNS`]; the
//! writer, the documentation and the analysis take them from there. Adding a column: a
//! field of [`Summary`] where the value is not already there (the first and last diagnostics
//! rows are), its value in the runner, and one line in [`COLUMNS`].
//!
//! `summary.csv` is always rebuilt from the runs' `result.csv` files ([`rebuild`]), so the
//! shards of a sweep (`sphlab run --shard K/N`, on as many machines) and `sphlab summary`
//! after an interrupted sweep all give the same file.

use super::regime::{self, Regime};
use super::sweep::render;
use super::Experiment;
use crate::diagnostics::Diagnostics;
use crate::output::csv::{self as table, clock, number, text, Column};
use std::path::{Path, PathBuf};

/// Status of a finished run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// Reached its end.
    Completed,
    /// Stopped by the stability monitor.
    Unstable,
    /// Stopped by Ctrl-C.
    Interrupted,
    /// Failed for another reason (I/O, a panic).
    Error,
}

impl Status {
    /// Every status.
    pub const ALL: [Status; 4] = [
        Status::Completed,
        Status::Unstable,
        Status::Interrupted,
        Status::Error,
    ];

    /// The word used in `summary.csv`.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Completed => "completed",
            Status::Unstable => "unstable",
            Status::Interrupted => "interrupted",
            Status::Error => "error",
        }
    }

    /// The status a word of `summary.csv` names.
    pub fn parse(word: &str) -> Option<Status> {
        Status::ALL.into_iter().find(|s| s.as_str() == word)
    }
}

/// The values of one run's summary row.
#[derive(Clone, Debug)]
pub struct Summary {
    /// Scene kind.
    pub scene: String,
    /// Method label ([`super::runner::method_label`]).
    pub method: String,
    /// How the run ended.
    pub status: Status,
    /// All particles, walls included.
    pub n_particles: Option<usize>,
    /// Fluid particles.
    pub n_fluid: Option<usize>,
    /// Steps taken.
    pub steps: Option<u64>,
    /// Simulated time reached (s).
    pub sim_time: Option<f64>,
    /// Wall-clock time of the step loop (s).
    pub wall_time_s: Option<f64>,
    /// Step at which the monitor fired.
    pub failure_step: Option<u64>,
    /// Simulated time of the failure (s).
    pub failure_time: Option<f64>,
    /// Why the run failed (empty when it did not).
    pub failure_reason: String,
    /// Run with `--quick`.
    pub quick: Option<bool>,
    /// The first diagnostics row.
    pub first: Option<Diagnostics>,
    /// The last diagnostics row.
    pub last: Option<Diagnostics>,
    /// Largest `mean_density_error` over the diagnostics rows.
    pub max_mean_density_error: Option<f64>,
    /// Growth rate of the tallest light column (1/s).
    pub growth_rate: Option<f64>,
    /// First time the light fluid reaches the lid (s).
    pub time_to_lid: Option<f64>,
    /// Atwood number of the two fluids.
    pub atwood: Option<f64>,
    /// Creeping flow: the initial growth rate `d ln vrms / dt` (1/s).
    pub vrms_growth_rate: Option<f64>,
    /// The linear theory's growth rate of the scene's interface mode (1/s).
    pub linear_growth_rate: Option<f64>,
    /// The growth rate of `a0 cosh(σ t)` fitted to the interface's early rise (1/s).
    pub cosh_growth_rate: Option<f64>,
    /// The growth rate of `a0 cosh(σ t)` fitted to the seeded mode's amplitude (1/s).
    pub mode_growth_rate: Option<f64>,
    /// The regime check of the run's configuration.
    pub regime: Option<Regime>,
}

impl Summary {
    /// A summary with only the scene, method and status known.
    pub fn new(scene: &str, method: &str, status: Status) -> Summary {
        Summary {
            scene: scene.into(),
            method: method.into(),
            status,
            n_particles: None,
            n_fluid: None,
            steps: None,
            sim_time: None,
            wall_time_s: None,
            failure_step: None,
            failure_time: None,
            failure_reason: String::new(),
            quick: None,
            first: None,
            last: None,
            max_mean_density_error: None,
            growth_rate: None,
            time_to_lid: None,
            atwood: None,
            vrms_growth_rate: None,
            linear_growth_rate: None,
            cosh_growth_rate: None,
            mode_growth_rate: None,
            regime: None,
        }
    }

    /// `(E_last - E_first) / |E_first| / sim_time` with `E` kinetic + potential + internal
    /// energy; 0 when `sim_time = 0` or `E_first = 0`.
    fn energy_drift(&self) -> Option<f64> {
        let energy = |d: &Diagnostics| d.kinetic_energy + d.potential_energy + d.internal_energy;
        let (e0, e1) = (energy(self.first.as_ref()?), energy(self.last.as_ref()?));
        let t = self.sim_time?;
        Some(if t > 0.0 && e0 != 0.0 {
            (e1 - e0) / e0.abs() / t
        } else {
            0.0
        })
    }
}

/// The columns of `result.csv` after `run_id`, and of `summary.csv` after `run_id` and the
/// swept keys, in order: the contract (names and order never change; new columns are added).
pub const COLUMNS: &[Column<Summary>] = &[
    text("scene", "", "scene kind", |s| s.scene.clone()),
    text(
        "method",
        "",
        "`pressure/density/integrator` tags, e.g. `monaghan1992/continuity/symplectic` \
         (`stokes` for the creeping-flow integrator)",
        |s| s.method.clone(),
    ),
    number(
        "n_particles",
        "count",
        "all particles, wall particles included",
        |s| s.n_particles.map(|n| n as f64),
    ),
    number("n_fluid", "count", "fluid particles", |s| {
        s.n_fluid.map(|n| n as f64)
    }),
    number("steps", "count", "steps taken", |s| {
        s.steps.map(|n| n as f64)
    }),
    number("sim_time", "s", "simulated time reached", |s| s.sim_time),
    clock(number(
        "wall_time_s",
        "s",
        "wall-clock time of the step loop (diagnostics and recording included)",
        |s| s.wall_time_s,
    )),
    clock(number(
        "particle_steps_per_s",
        "particle-steps/s",
        "`n_fluid steps / wall_time_s`",
        |s| Some(s.n_fluid? as f64 * s.steps? as f64 / s.wall_time_s?.max(1e-9)),
    )),
    text(
        "status",
        "",
        "`completed`, `unstable`, `interrupted` or `error`",
        |s| s.status.as_str().into(),
    ),
    number(
        "failure_step",
        "step",
        "step at which the monitor fired (unstable runs)",
        |s| s.failure_step.map(|n| n as f64),
    ),
    number("failure_time", "s", "simulated time of the failure", |s| {
        s.failure_time
    }),
    text(
        "failure_reason",
        "",
        "`<tag>: <message>` of the monitor; for `error` runs the error message",
        |s| s.failure_reason.replace(['\n', '\r'], " "),
    ),
    text("quick", "", "`true` when run with `--quick`", |s| {
        s.quick.map(|q| q.to_string()).unwrap_or_default()
    }),
    number(
        "final_mean_density_error",
        "relative",
        "`mean_density_error` of the last diagnostics row",
        |s| Some(s.last.as_ref()?.mean_density_error),
    ),
    number(
        "max_mean_density_error",
        "relative",
        "largest `mean_density_error` over the diagnostics rows",
        |s| s.max_mean_density_error,
    ),
    number(
        "final_kinetic_energy",
        "J/m",
        "`kinetic_energy` of the last row",
        |s| Some(s.last.as_ref()?.kinetic_energy),
    ),
    number(
        "energy_drift",
        "1/s",
        "`(E_last - E_first) / |E_first| / sim_time`, `E = kinetic + potential + internal` of \
         the first and last rows; 0 when `sim_time = 0` or `E_first = 0`",
        Summary::energy_drift,
    ),
    number(
        "growth_rate",
        "1/s",
        "layered, rayleigh_taylor, downbuilding: least-squares slope of `ln a` against `t`, \
         with `a = interface_max - y0`, over the rows from the first with `a >= 1.25 a0` \
         (`a0 = max(a(0), dx)`) while `a <= (top - y0)/2`; empty with fewer than 3 rows",
        |s| s.growth_rate,
    ),
    number(
        "time_to_lid",
        "s",
        "layered, rayleigh_taylor, downbuilding (the top of the box): first row time with \
         `interface_max >= top - 1.5 dx`, `top` the lid or top wall height",
        |s| s.time_to_lid,
    ),
    number(
        "atwood",
        "",
        "layered, rayleigh_taylor, downbuilding: `(ρ0_heavy - ρ0_light) / (ρ0_heavy + \
         ρ0_light)`",
        |s| s.atwood,
    ),
    number(
        "surface_diapirs",
        "count",
        "downbuilding: `surface_diapirs` of the last diagnostics row",
        |s| s.last.as_ref()?.surface_diapirs,
    ),
    number(
        "diapir_spacing",
        "m",
        "downbuilding: `diapir_spacing` of the last diagnostics row",
        |s| s.last.as_ref()?.diapir_spacing,
    ),
    number(
        "buried_fraction",
        "fraction",
        "downbuilding: `buried_fraction` of the last diagnostics row",
        |s| s.last.as_ref()?.buried_fraction,
    ),
    number(
        "vrms_growth_rate",
        "1/s",
        "`integrator = \"stokes\"`: the initial growth rate `d ln vrms / dt` at t = 0, the \
         linear coefficient of a least-squares quadratic through `ln vrms` over the rows until \
         vrms first exceeds twice its initial value (the linear phase), or all rows; empty \
         with fewer than 4 rows",
        |s| s.vrms_growth_rate,
    ),
    number(
        "linear_growth_rate",
        "1/s",
        "van_keken with a lid: the growth rate of its interface mode by the two-layer linear \
         theory (no-slip floor and lid, `k = π sqrt((modes/width)² + (modes_z/breadth)²)`, the \
         second term in 3-D; `analysis/van_keken_linear.py`, `src/scene/van_keken.rs`), in \
         the run's units: times `Δρ g height / η_dense`; layered with a lid: the finite-depth \
         inertial theory `σ_i² = g k (ρ_h − ρ_l) / (ρ_h coth(k d_h) + ρ_l coth(k d_l))`, \
         `σ = sqrt(σ_i² + ν² k⁴) − ν k²` (`k = 2π sqrt(1/width² + (modes_z/breadth)²)`, ν the \
         density-weighted mean of the two fluids' kinematic viscosities; \
         `src/scene/layered.rs`)",
        |s| s.linear_growth_rate,
    ),
    number(
        "cosh_growth_rate",
        "1/s",
        "layered, rayleigh_taylor, downbuilding: σ of `a = a0 cosh(σ t)` (the linear solution \
         from rest), `a = interface_max - y0`, fitted by least squares on `ln a` over the rows \
         until `a` first exceeds `2 a0`; compare with `linear_growth_rate` (`growth_rate`'s \
         straight line gives 0.83 σ on an exact cosh from `1.25 a0` to `3 a0`); empty when `a` never \
         doubles or with fewer than 3 rows before",
        |s| s.cosh_growth_rate,
    ),
    number(
        "mode_growth_rate",
        "1/s",
        "layered, rayleigh_taylor (not with `integrator = \"stokes\"`): σ of \
         `a = a0 cosh(σ t)` fitted as `cosh_growth_rate` but to `a = interface_mode`, the \
         amplitude of the seeded mode itself, the quantity the linear theory \
         (`linear_growth_rate`) describes",
        |s| s.mode_growth_rate,
    ),
    number(
        "flow_speed",
        "m/s",
        "the regime check's expected flow speed `U` (from the scene: the free fall \
         `sqrt(2 g H)`, the buoyant rise `sqrt(A g λ)`, the Stokes speed `Δρ g b²/μ`, the \
         vortex amplitude, ...)",
        |s| Some(s.regime.as_ref()?.velocity),
    ),
    number(
        "reynolds",
        "",
        "`U L / ν`, `L` the scene's length, `ν` the viscosity that sets `U` (the least viscous \
         fluid's for an inertial flow, the more viscous one's for a Stokes flow); empty \
         without viscosity",
        |s| s.regime.as_ref()?.reynolds,
    ),
    number(
        "froude",
        "",
        "`U / sqrt(g L)`; empty without gravity",
        |s| s.regime.as_ref()?.froude,
    ),
    number(
        "mach",
        "",
        "`U / c`, `c` the model's sound speed (`sqrt(k)` of the equation of state; for the \
         `clavet2005` pressure `sqrt(k R / (4 dx⁴))`); empty for the creeping-flow and \
         Clavet relaxation integrators",
        |s| s.regime.as_ref()?.mach,
    ),
    number(
        "bond",
        "",
        "the Bond number, once a method has surface tension (none has: empty)",
        |s| s.regime.as_ref()?.bond,
    ),
    number(
        "smallest_length_particles",
        "count",
        "the smallest length the scene asks about (a layer, the column, a vortex) over the \
         spacing",
        |s| Some(s.regime.as_ref()?.smallest_particles),
    ),
    number(
        "support_particles",
        "count",
        "the kernel's support radius over the spacing",
        |s| Some(s.regime.as_ref()?.support_particles),
    ),
    text(
        "regime_notes",
        "",
        "where the method models more or less than the scene needs: `more: ...` or \
         `less: ...`, one line each with the alternative, joined by ` | ` (the regime check, \
         `src/experiment/regime.rs`)",
        |s| {
            s.regime
                .as_ref()
                .map(regime::notes_cell)
                .unwrap_or_default()
        },
    ),
];

/// The outcome of one run: its summary values as written, by column.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// Run id.
    pub id: String,
    /// Status.
    pub status: Status,
    /// The cells of [`COLUMNS`], in order.
    pub values: Vec<String>,
}

impl Outcome {
    /// The outcome of run `id` with these values.
    pub fn new(id: &str, summary: &Summary) -> Outcome {
        Outcome {
            id: id.into(),
            status: summary.status,
            values: table::row(COLUMNS, summary),
        }
    }

    /// The cell of column `name` (empty when it is not a column).
    pub fn get(&self, name: &str) -> &str {
        COLUMNS
            .iter()
            .position(|c| c.name == name)
            .and_then(|i| self.values.get(i))
            .map_or("", String::as_str)
    }
}

/// The file every run writes at its end: `run_id` and the [`COLUMNS`].
pub const RESULT_FILE: &str = "result.csv";

/// Writes run `dir`'s `result.csv` (atomically).
pub fn write_result(dir: &Path, outcome: &Outcome) -> std::io::Result<()> {
    let mut header = vec!["run_id".to_string()];
    header.extend(table::header(COLUMNS));
    let mut row = vec![outcome.id.clone()];
    row.extend(outcome.values.iter().cloned());
    table::write_table(&dir.join(RESULT_FILE), &header, &[row])
}

/// Reads the `result.csv` of run `id`: its outcome, or why the file is not a result (empty,
/// truncated, ragged, another run's, without a known status); columns the file lacks (an
/// older version's) are empty, columns it has in addition are ignored.
pub fn read_result(path: &Path, id: &str) -> Result<Outcome, String> {
    let (header, rows) = table::read_table(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => "not found".to_string(),
        _ => format!("not a complete CSV table: {e}"),
    })?;
    let [row] = &rows[..] else {
        return Err(format!(
            "expected one row after the header, found {}",
            rows.len()
        ));
    };
    let get = |c: &str| header.iter().position(|h| h == c).map(|i| row[i].as_str());
    match get("run_id") {
        Some(r) if r == id => {}
        Some(r) => return Err(format!("the row is of run `{r}`, not `{id}`")),
        None => return Err("no `run_id` column".into()),
    }
    let word = get("status").ok_or("no `status` column")?;
    let status = Status::parse(word).ok_or_else(|| {
        let words: Vec<&str> = Status::ALL.iter().map(|s| s.as_str()).collect();
        format!("status `{word}` is not one of {}", words.join(", "))
    })?;
    Ok(Outcome {
        id: id.into(),
        status,
        values: COLUMNS
            .iter()
            .map(|c| get(c.name).unwrap_or_default().to_string())
            .collect(),
    })
}

/// What [`rebuild`] found.
#[derive(Debug, Default)]
pub struct Rebuilt {
    /// The outcomes written to `summary.csv`, in run order.
    pub outcomes: Vec<Outcome>,
    /// Runs without a `result.csv` (not finished, or not started), in run order.
    pub missing: Vec<String>,
    /// `result.csv` files that are not a result, and why (their runs count as missing).
    pub invalid: Vec<(PathBuf, String)>,
}

/// Rebuilds `root/summary.csv` from the `result.csv` files of the runs of `exp`, in run
/// order: complete once every run has finished, whichever process finished it. Writers are
/// serialised by a lock on `root/.summary.lock` (each reads every result after writing its
/// own, so the last to write sees them all) and the file is replaced atomically, so a reader
/// never sees half a file.
pub fn rebuild(root: &Path, exp: &Experiment) -> std::io::Result<Rebuilt> {
    let lock = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(root.join(".summary.lock"))?;
    lock.lock()?;
    let mut found = Rebuilt::default();
    for spec in &exp.runs {
        let path = root.join("runs").join(&spec.id).join(RESULT_FILE);
        if !path.exists() {
            found.missing.push(spec.id.clone());
            continue;
        }
        match read_result(&path, &spec.id) {
            Ok(o) => found.outcomes.push(o),
            Err(why) => {
                found.missing.push(spec.id.clone());
                found.invalid.push((path, why));
            }
        }
    }
    let mut header = vec!["run_id".to_string()];
    header.extend(exp.swept.iter().cloned());
    header.extend(table::header(COLUMNS));
    let rows: Vec<Vec<String>> = exp
        .runs
        .iter()
        .filter_map(|spec| {
            let o = found.outcomes.iter().find(|o| o.id == spec.id)?;
            let mut row = vec![o.id.clone()];
            for key in &exp.swept {
                let v = spec
                    .assignments
                    .iter()
                    .find(|(k, _)| k == key)
                    .map(|(_, v)| render(v))
                    .unwrap_or_default();
                row.push(v);
            }
            row.extend(o.values.iter().cloned());
            Some(row)
        })
        .collect();
    let written = table::write_table(&root.join("summary.csv"), &header, &rows);
    lock.unlock()?;
    written.map(|()| found)
}
