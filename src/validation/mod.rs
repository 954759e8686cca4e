//! Validation against published references (`sphlab validate`).
//!
//! Each case is an ordinary experiment definition in `experiments/validation/` with a
//! `[validation]` table naming the case (the metric) and its quick form; its variants are the
//! method families and its sweep over `scene.spacing` the resolutions. A case's 3-D form
//! (`scene.dim = 3`) is a definition of its own named `<case>_3d`, measured by the same
//! metrics (in 3-D: the front and column along the tank, over its breadth; pressures over the
//! whole floor), with rows of that name in `validation.csv`. The runs go through the
//! same runner and output layout as `sphlab run`; the metrics are then computed from each
//! run's `diagnostics.csv` and written to `validation.csv`, one row per run, and to
//! `<case>/comparison.csv` (simulated curves beside the reference points).
//!
//! The cases (each metric's definition is its column in [`COLUMNS`], from which the
//! documentation of `validation.csv` is generated; errors are relative, and an RMS error is
//! taken over the reference points inside the run's time span):
//! - `hydrostatic` (Adami et al. 2012 tank): the hydrostatic diagnostics averaged over the
//!   last third of the run. Primary: bottom-pressure error.
//! - `dam_break` (n^2 = 2 column): the surge front against Martin & Moyce (1952) and
//!   Koshizuka & Oka (1996), the residual column against Martin & Moyce. Primary: the front
//!   against Martin & Moyce.
//! - `rayleigh_taylor` (He et al. 1999): the bubble and spike against He et al.; errors of the
//!   displacement from the interface, so that a flat interface scores 100 %, not the few per
//!   cent a comparison of heights would give it; the early growth rate against the viscous
//!   linear theory. Primary: the larger of bubble and spike error.
//! - `conservation` (the dam-break tank, 3 m walls, open top): energy drift and mass lost
//!   (particle masses are constant, so mass is lost only through or over the walls).
//!   Primary: energy drift.
//! - `van_keken` (van Keken et al. 1997, Stokes-regime Rayleigh-Taylor, case 1a and the
//!   viscosity contrasts 1b, 1c): the peak of `vrms`, its time and the initial growth rate
//!   (measured values and errors); for the isoviscous case only, errors against the
//!   benchmark's peak and the whole curve (the reference data hold no peaks for 1b and 1c,
//!   whose rows carry the measured values). Primary: the largest of the peak, peak-time and
//!   growth-rate errors.
//! - `taylor_green` (Taylor & Green 1937, the decaying vortex in a doubly periodic square):
//!   the velocity's relative L2 error against the analytical field at the end of the run.
//!   Primary: that error.
//!
//! Adding a metric: a field of [`Metrics`], its computation in the case's arm of
//! `evaluate`, and one line in [`COLUMNS`].

pub mod reference;

pub use crate::experiment::definition::{Case, Quick, Section};

pub use crate::experiment::runner::fit_initial_growth;
use crate::experiment::runner::{self, Options, Outcome, Status};
use crate::experiment::{sweep, DefinitionError, Experiment, RunSpec};
use crate::output::csv::{
    self as table, clock, fmt, number, read_table, text, write_table, Column,
};
use crate::scene::Scene;
use std::path::{Path, PathBuf};
use toml::{Table, Value};

impl Case {
    /// The columns whose largest value is the headline metric (`primary_error`).
    pub fn primary(self) -> &'static [&'static str] {
        match self {
            Case::Hydrostatic => &["bottom_pressure_error"],
            Case::DamBreak => &["front_rms_error"],
            Case::RayleighTaylor => &["bubble_error", "spike_error"],
            Case::Conservation => &["energy_drift_error"],
            Case::VanKeken => &["vrms_peak_error", "t_peak_error", "growth_rate_error"],
            Case::TaylorGreen => &["velocity_l2_error"],
        }
    }

    /// The scene kind the case's metrics are written for.
    fn scene(self) -> &'static str {
        match self {
            Case::Hydrostatic => "hydrostatic",
            Case::DamBreak | Case::Conservation => "dam_break",
            Case::RayleighTaylor => "rayleigh_taylor",
            Case::VanKeken => "van_keken",
            Case::TaylorGreen => "taylor_green",
        }
    }
}

/// The metrics of one run: empty where the case does not define them, or the run did not
/// complete. Definitions: the columns of the same names in [`COLUMNS`].
#[derive(Clone, Debug, Default, PartialEq)]
#[allow(missing_docs)]
pub struct Metrics {
    pub bottom_pressure_error: Option<f64>,
    pub pressure_rms_error: Option<f64>,
    pub density_error: Option<f64>,
    pub front_rms_error: Option<f64>,
    pub koshizuka_front_rms_error: Option<f64>,
    pub residual_height_rms_error: Option<f64>,
    pub bubble_error: Option<f64>,
    pub spike_error: Option<f64>,
    pub growth_rate_error: Option<f64>,
    pub mass_error: Option<f64>,
    pub energy_drift_error: Option<f64>,
    pub vrms_peak_error: Option<f64>,
    pub t_peak_error: Option<f64>,
    pub vrms_curve_error: Option<f64>,
    pub vrms_peak: Option<f64>,
    pub t_peak: Option<f64>,
    pub growth_rate: Option<f64>,
    pub front_speed_error: Option<f64>,
    pub velocity_l2_error: Option<f64>,
    pub front_median_rms_error: Option<f64>,
}

/// One row of `validation.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Case name: the case (`hydrostatic`, ...), or `<case>_3d` for its 3-D form.
    pub case: String,
    /// Method family (the variant's name).
    pub method: String,
    /// Particles across the case's length (depth, column width or box width).
    pub resolution: f64,
    /// Fluid particles.
    pub n_particles: Option<f64>,
    /// The case's metrics.
    pub metrics: Metrics,
    /// The case's headline metric.
    pub primary_error: Option<f64>,
    /// Wall time (s).
    pub wall_time_s: Option<f64>,
    /// Fluid particle-steps per second.
    pub particle_steps_per_s: Option<f64>,
    /// Run id.
    pub run_id: String,
    /// Run status.
    pub status: String,
    /// Particle spacing (m).
    pub spacing: f64,
    /// From `--quick`.
    pub quick: bool,
}

/// The columns of `validation.csv`, in order: the contract (names and order never change;
/// new columns are added). `analysis/validation.py` treats every column ending in `_error`
/// as an error column.
pub const COLUMNS: &[Column<Row>] = &[
    text("case", "", "validation case", |r| r.case.clone()),
    text("method", "", "method family (the variant's name)", |r| {
        r.method.clone()
    }),
    number(
        "resolution",
        "count",
        "particles across the case's length (depth H, column width a, box width W or height)",
        |r| Some(r.resolution),
    ),
    number("n_particles", "count", "fluid particles", |r| r.n_particles),
    number(
        "bottom_pressure_error",
        "relative",
        "hydrostatic: the `bottom_pressure_error` diagnostic, averaged over the last third of \
         the run",
        |r| r.metrics.bottom_pressure_error,
    ),
    number(
        "pressure_rms_error",
        "relative",
        "hydrostatic: the `pressure_rms_error` diagnostic, averaged over the last third",
        |r| r.metrics.pressure_rms_error,
    ),
    number(
        "density_error",
        "relative",
        "hydrostatic: the `density_rms_error` diagnostic, averaged over the last third",
        |r| r.metrics.density_error,
    ),
    number(
        "front_rms_error",
        "relative",
        "dam_break: RMS of `(Z - Z_ref)/Z_ref` at Martin & Moyce's (1952) points with \
         `T = t sqrt(2g/a) <= 3`, `Z` = front / a",
        |r| r.metrics.front_rms_error,
    ),
    number(
        "koshizuka_front_rms_error",
        "relative",
        "dam_break: the same against Koshizuka & Oka (1996)",
        |r| r.metrics.koshizuka_front_rms_error,
    ),
    number(
        "residual_height_rms_error",
        "relative",
        "dam_break: RMS relative error against Martin & Moyce's residual column \
         `H = η / (n^2 a)` at `τ = t sqrt(g/a)`",
        |r| r.metrics.residual_height_rms_error,
    ),
    number(
        "bubble_error",
        "relative",
        "rayleigh_taylor: RMS of `(y - y_ref)/(y_ref - y0)` of the top of the light fluid \
         on the bubble's axis (`bubble_axis`, where the colour field is one half, as He et \
         al. track the phase field's contour; heights over the box height, y0 the mean \
         interface) at He et al.'s (1999) points with `t* = t sqrt(g/W) <= 4`",
        |r| r.metrics.bubble_error,
    ),
    number(
        "spike_error",
        "relative",
        "rayleigh_taylor: the same of the bottom of the heavy fluid on the spike's axis \
         (`spike_axis`)",
        |r| r.metrics.spike_error,
    ),
    number(
        "growth_rate_error",
        "relative",
        "rayleigh_taylor: the early growth rate σ fitted to `a(t) = a0 cosh(σ t)` (a = half the distance from \
         `spike_axis` to `bubble_axis`, until `a` first exceeds `2 a0`) against the viscous \
         linear theory `σ = sqrt(A g k + ν² k⁴) - ν k²`, `k = 2π/W`, for equal kinematic \
         viscosities (after Chandrasekhar 1961); van_keken: `growth_rate` against the \
         two-layer linear theory (`analysis/van_keken_linear.py`: 0.01094019 for 1a, \
         0.04705484 for 1b, 0.10383462 for 1c)",
        |r| r.metrics.growth_rate_error,
    ),
    number(
        "mass_error",
        "fraction",
        "conservation: the largest fraction of fluid outside the tank",
        |r| r.metrics.mass_error,
    ),
    number(
        "energy_drift_error",
        "relative",
        "conservation: `|E(T) - E(0)|` over the initial potential energy per unit of \
         `τ = t sqrt(g/a)`, `E` kinetic + potential + internal (compression) energy",
        |r| r.metrics.energy_drift_error,
    ),
    number(
        "vrms_peak_error",
        "relative",
        "van_keken, isoviscous: `vrms_peak` against the benchmark's 0.0030916 (its finest \
         code, HS 81x81)",
        |r| r.metrics.vrms_peak_error,
    ),
    number(
        "t_peak_error",
        "relative",
        "van_keken, isoviscous: `t_peak` against the benchmark's 208.99",
        |r| r.metrics.t_peak_error,
    ),
    number(
        "vrms_curve_error",
        "relative",
        "van_keken, isoviscous: RMS relative error of `vrms(t)` against the reference \
         solution of `analysis/van_keken_reference.py` (t <= 320)",
        |r| r.metrics.vrms_curve_error,
    ),
    number(
        "vrms_peak",
        "",
        "van_keken: the peak of the `vrms` diagnostic (its largest value, when `vrms` later \
         falls below 90 % of it, so that the initial transient does not count), refined by \
         a parabola through the three points around it",
        |r| r.metrics.vrms_peak,
    ),
    number("t_peak", "", "van_keken: the time of that peak", |r| {
        r.metrics.t_peak
    }),
    number(
        "growth_rate",
        "",
        "van_keken: the initial growth rate `d ln vrms / dt` at t = 0, from a quadratic \
         least-squares fit of `ln vrms` over `t <= t_peak / 4`",
        |r| r.metrics.growth_rate,
    ),
    number(
        "primary_error",
        "relative",
        "the case's headline metric: the largest of its primary errors",
        |r| r.primary_error,
    ),
    clock(number("wall_time_s", "s", "the run's `wall_time_s`", |r| {
        r.wall_time_s
    })),
    clock(number(
        "particle_steps_per_s",
        "particle-steps/s",
        "the run's `particle_steps_per_s`",
        |r| r.particle_steps_per_s,
    )),
    text("run_id", "", "the run's id", |r| r.run_id.clone()),
    text("status", "", "the run's status", |r| r.status.clone()),
    number("spacing", "m", "particle spacing", |r| Some(r.spacing)),
    text("quick", "", "`true` with `sphlab validate --quick`", |r| {
        r.quick.to_string()
    }),
    number(
        "front_speed_error",
        "relative",
        "dam_break: the late front speed, the least-squares slope `dZ/dT` over `2 <= T <= 3`, \
         against Martin & Moyce's (1952) over their points there (1.34): unlike the front's \
         position, it does not carry the experiment's gate opening (README, Validation)",
        |r| r.metrics.front_speed_error,
    ),
    number(
        "velocity_l2_error",
        "relative",
        "taylor_green: the `velocity_l2_error` diagnostic at the end of the run, the \
         velocity's relative L2 error against the analytical decaying field",
        |r| r.metrics.velocity_l2_error,
    ),
    number(
        "front_median_rms_error",
        "relative",
        "dam_break: `front_rms_error` of the `front_median` diagnostic, the median over the \
         breadth's lattice planes of each plane's front (in 2-D the same as `front_rms_error`)",
        |r| r.metrics.front_median_rms_error,
    ),
];

/// A point of `comparison.csv`: the simulated value, and the reference where it has one.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// The comparison (`front_martin_moyce`, ...).
    pub series: &'static str,
    /// Dimensionless time.
    pub x: f64,
    /// Reference value, at the reference's points.
    pub reference: Option<f64>,
    /// Simulated value.
    pub simulated: Option<f64>,
}

/// A loaded case: its section and the experiment to run.
pub struct Loaded {
    /// The case's `[validation]`.
    pub section: Section,
    /// The experiment (with the quick form applied when asked).
    pub experiment: Experiment,
}

/// Reads every `*.toml` in `dir` (sorted by name), keeping the cases named in `only` (all when
/// empty), with the quick form applied when `quick`. Every definition is checked before
/// anything runs.
pub fn load(dir: &Path, only: &[String], quick: bool) -> Result<Vec<Loaded>, DefinitionError> {
    let fail = |file: &Path, key: Option<&str>, message: String| DefinitionError {
        file: file.to_path_buf(),
        key: key.map(str::to_owned),
        message,
    };
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| fail(dir, None, format!("cannot read the case folder: {e}")))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    let mut cases = Vec::new();
    for file in files {
        let full = Experiment::load(&file, &[], &[])?;
        let Some(section) = full.header.validation.clone() else {
            return Err(fail(
                &file,
                Some("validation"),
                "a validation case needs a [validation] table (case, quick)".into(),
            ));
        };
        let dim = full.runs.first().map_or(2, |r| r.config.scene.dim());
        let label = match dim {
            3 => format!("{}_3d", section.case.name()),
            _ => section.case.name().to_string(),
        };
        if full.header.name != label {
            return Err(fail(
                &file,
                Some("name"),
                format!("a validation case is named after its case (in 3-D with `_3d`): `{label}`"),
            ));
        }
        if let Some(run) = full.runs.first() {
            if run.config.scene.tag() != section.case.scene() {
                return Err(fail(
                    &file,
                    Some("scene.kind"),
                    format!(
                        "case `{}` measures a `{}` scene, not `{}`",
                        section.case.name(),
                        section.case.scene(),
                        run.config.scene.tag()
                    ),
                ));
            }
        }
        if !full.swept.iter().any(|k| k == "scene.spacing") {
            return Err(fail(
                &file,
                Some("sweep"),
                "a validation case sweeps `scene.spacing` (its resolutions)".into(),
            ));
        }
        if !only.is_empty() && !only.iter().any(|c| *c == label || c == section.case.name()) {
            continue;
        }
        let experiment = if quick {
            let q = &section.quick;
            if !(q.end_time > 0.0) || q.spacing.is_empty() || q.spacing.iter().any(|&s| !(s > 0.0))
            {
                return Err(fail(
                    &file,
                    Some("validation.quick"),
                    "needs end_time > 0 and a non-empty list of spacings > 0".into(),
                ));
            }
            let mut table: Table = toml::from_str(&full.text).expect("the file parsed above");
            sweep::set_path(&mut table, "run.end_time", Value::Float(q.end_time))
                .map_err(|m| fail(&file, Some("run.end_time"), m))?;
            let spacing = Value::Array(q.spacing.iter().map(|&s| Value::Float(s)).collect());
            if let Some(Value::Table(sw)) = table.get_mut("sweep") {
                sw.insert("scene.spacing".into(), spacing);
            }
            let text = format!(
                "# {} in its quick form (sphlab validate --quick)\n{}",
                file.display(),
                toml::to_string(&table).map_err(|e| fail(&file, None, e.to_string()))?
            );
            Experiment::from_text(&file, text, &[], &[])?
        } else {
            full
        };
        cases.push(Loaded {
            section,
            experiment,
        });
    }
    for c in only {
        if !cases
            .iter()
            .any(|l| l.section.case.name() == c || l.experiment.header.name == *c)
        {
            let names: Vec<&str> = Case::ALL.iter().map(|c| c.name()).collect();
            return Err(fail(
                dir,
                None,
                format!("no case `{c}` in this folder (cases: {})", names.join(", ")),
            ));
        }
    }
    Ok(cases)
}

/// Runs the loaded cases with `opts` (the output root is `opts.out`), writes each case's
/// `comparison.csv` and merges the rows into `<out>/validation.csv` (rows of cases not run
/// now are kept). Returns the rows of the cases run now.
pub fn run(cases: &[Loaded], opts: &Options, quick: bool) -> std::io::Result<Vec<Row>> {
    let mut rows = Vec::new();
    for case in cases {
        let exp = &case.experiment;
        let outcomes = runner::run(exp, opts)?;
        let root = opts.out.join(&exp.header.name);
        let mut comparison = Vec::new();
        for outcome in &outcomes {
            let spec = exp
                .runs
                .iter()
                .find(|s| s.id == outcome.id)
                .expect("every outcome is of a run of the experiment");
            let diagnostics = root.join("runs").join(&spec.id).join("diagnostics.csv");
            let (mut row, points) =
                evaluate(case.section.case, spec, outcome, &diagnostics, quick)?;
            // The case's own name: `<case>`, or `<case>_3d` for its 3-D form.
            row.case.clone_from(&exp.header.name);
            for p in points {
                comparison.push(vec![
                    row.run_id.clone(),
                    row.method.clone(),
                    fmt(row.resolution),
                    p.series.to_string(),
                    fmt(p.x),
                    p.reference.map(fmt).unwrap_or_default(),
                    p.simulated.map(fmt).unwrap_or_default(),
                ]);
            }
            rows.push(row);
        }
        if !comparison.is_empty() {
            let header: Vec<String> = [
                "run_id",
                "method",
                "resolution",
                "series",
                "x",
                "reference",
                "simulated",
            ]
            .map(String::from)
            .to_vec();
            write_table(&root.join("comparison.csv"), &header, &comparison)?;
        }
    }
    write_validation_csv(&opts.out.join("validation.csv"), &rows)?;
    Ok(rows)
}

/// The header of `validation.csv`.
pub fn columns() -> Vec<String> {
    table::header(COLUMNS)
}

/// Writes `rows` into `path`, keeping the rows of other cases already there.
fn write_validation_csv(path: &Path, rows: &[Row]) -> std::io::Result<()> {
    let header = columns();
    let mut cells: Vec<Vec<String>> = Vec::new();
    if let Ok((old_header, old_rows)) = read_table(path) {
        if old_header == header {
            cells.extend(
                old_rows
                    .into_iter()
                    .filter(|r| !rows.iter().any(|n| n.case == r[0])),
            );
        }
    }
    cells.extend(rows.iter().map(|r| table::row(COLUMNS, r)));
    write_table(path, &header, &cells)
}

/// The row and comparison points of one run: its metrics against the case's reference
/// (empty unless the run completed).
pub fn evaluate(
    case: Case,
    spec: &RunSpec,
    outcome: &Outcome,
    diagnostics: &Path,
    quick: bool,
) -> std::io::Result<(Row, Vec<Point>)> {
    let cfg = &spec.config;
    let spacing = cfg.scene.spacing();
    let method = spec
        .assignments
        .iter()
        .find(|(k, _)| k == "variant")
        .map(|(_, v)| v.as_str().unwrap_or_default().to_string())
        .unwrap_or_else(|| runner::method_label(&cfg.method));
    let mut row = Row {
        case: case.name().into(),
        method,
        resolution: cfg.scene.length() / spacing,
        n_particles: outcome.get("n_fluid").parse().ok(),
        metrics: Metrics::default(),
        primary_error: None,
        wall_time_s: outcome.get("wall_time_s").parse().ok(),
        particle_steps_per_s: outcome.get("particle_steps_per_s").parse().ok(),
        run_id: spec.id.clone(),
        status: outcome.status.as_str().into(),
        spacing,
        quick,
    };
    if outcome.status != Status::Completed {
        return Ok((row, Vec::new()));
    }
    let series = Series::read(diagnostics)?;
    let g = cfg
        .physics
        .gravity
        .iter()
        .map(|x| x * x)
        .sum::<f64>()
        .sqrt();
    let mut points = Vec::new();
    let m = &mut row.metrics;
    match (case, &cfg.scene) {
        (Case::Hydrostatic, _) => {
            let from = 2.0 / 3.0 * series.end_time();
            m.bottom_pressure_error = series.mean_after("bottom_pressure_error", from);
            m.pressure_rms_error = series.mean_after("pressure_rms_error", from);
            m.density_error = series.mean_after("density_rms_error", from);
        }
        (Case::DamBreak, Scene::DamBreak(scene)) => {
            let (a, column_height) = (scene.column_width, scene.column_height);
            let front_scale = (2.0 * g / a).sqrt();
            let z: Vec<(f64, f64)> = series
                .pairs("front")
                .map(|(t, x)| (t * front_scale, x / a))
                .collect();
            let tau_scale = (g / a).sqrt();
            let h: Vec<(f64, f64)> = series
                .pairs("column_height")
                .map(|(t, y)| (t * tau_scale, y / column_height))
                .collect();
            let mm = reference::points(reference::MARTIN_MOYCE_FRONT, "T", "Z");
            let ko = reference::points(reference::KOSHIZUKA_OKA_FRONT, "T", "Z");
            let res = reference::points(reference::MARTIN_MOYCE_RESIDUAL, "tau", "H");
            m.front_rms_error = compare("front_martin_moyce", &z, &mm, (3.0, 0.0), &mut points);
            m.koshizuka_front_rms_error =
                compare("front_koshizuka_oka", &z, &ko, (3.0, 0.0), &mut points);
            let z_median: Vec<(f64, f64)> = series
                .pairs("front_median")
                .map(|(t, x)| (t * front_scale, x / a))
                .collect();
            m.front_median_rms_error = rms_relative_error(&z_median, &mm, 3.0, 0.0);
            m.residual_height_rms_error = compare(
                "residual_height_martin_moyce",
                &h,
                &res,
                (f64::INFINITY, 0.0),
                &mut points,
            );
            let late = |p: &&(f64, f64)| (2.0..=3.0).contains(&p.0);
            let speed = |c: &[(f64, f64)]| {
                runner::least_squares_slope(&c.iter().filter(late).copied().collect::<Vec<_>>())
            };
            if let (Some(s), Some(r)) = (speed(&z), speed(&mm)) {
                m.front_speed_error = Some((s - r).abs() / r);
            }
        }
        (Case::RayleighTaylor, Scene::RayleighTaylor(scene)) => {
            let (width, height) = (scene.width, scene.height);
            let (interface, density_ratio) = (scene.interface, scene.density_ratio);
            let scale = (g / width).sqrt();
            let bubble: Vec<(f64, f64)> = series
                .pairs("bubble_axis")
                .map(|(t, y)| (t * scale, y / height))
                .collect();
            let spike: Vec<(f64, f64)> = series
                .pairs("spike_axis")
                .map(|(t, y)| (t * scale, y / height))
                .collect();
            let he_bubble = reference::points(reference::HE_1999, "t_star", "y_bubble");
            let he_spike = reference::points(reference::HE_1999, "t_star", "y_spike");
            // Errors of the displacement from the mean interface, y - y0: a flat interface
            // scores 100 %, not the few per cent a comparison of heights would give it.
            let y0 = interface / height;
            let b = compare("bubble_he1999", &bubble, &he_bubble, (4.0, y0), &mut points);
            let s = compare("spike_he1999", &spike, &he_spike, (4.0, y0), &mut points);
            m.bubble_error = b;
            m.spike_error = s;
            let amplitude: Vec<(f64, f64)> = series
                .rows()
                .filter_map(|r| {
                    let top = r.get("bubble_axis")?;
                    Some((r.get("time")?, 0.5 * (top - r.get("spike_axis")?)))
                })
                .collect();
            let atwood = (density_ratio - 1.0) / (density_ratio + 1.0);
            let k = 2.0 * std::f64::consts::PI / width;
            let nu = cfg.physics.viscosity;
            let theory = crate::scene::viscous_growth_rate(atwood * g * k, nu, k);
            m.growth_rate_error = fit_cosh_growth(&amplitude).map(|s| (s - theory).abs() / theory);
        }
        (Case::Conservation, Scene::DamBreak(scene)) => {
            let a = scene.column_width;
            let energy: Vec<(f64, f64)> = series
                .rows()
                .filter_map(|r| {
                    Some((
                        r.get("time")?,
                        r.get("kinetic_energy")?
                            + r.get("potential_energy")?
                            + r.get("internal_energy")?,
                    ))
                })
                .collect();
            let pe0 = series.pairs("potential_energy").next().map(|(_, e)| e);
            if let (Some(&(t0, e0)), Some(&(t1, e1)), Some(pe0)) =
                (energy.first(), energy.last(), pe0)
            {
                let tau = (t1 - t0) * (g / a).sqrt();
                if tau > 0.0 && pe0 != 0.0 {
                    m.energy_drift_error = Some((e1 - e0).abs() / pe0.abs() / tau);
                }
            }
            m.mass_error = series
                .pairs("leaked_fraction")
                .map(|(_, f)| f)
                .reduce(f64::max);
        }
        (Case::VanKeken, Scene::VanKeken(_)) => {
            let vrms: Vec<(f64, f64)> = series.pairs("vrms").collect();
            let peak = main_peak(&vrms);
            let growth = peak.and_then(|(t, _)| fit_initial_growth(&vrms, 0.25 * t));
            (m.vrms_peak, m.t_peak, m.growth_rate) = (peak.map(|p| p.1), peak.map(|p| p.0), growth);
            let r = reference::VAN_KEKEN_1A;
            let rel = |x: Option<f64>, r: f64| x.map(|x| (x - r).abs() / r);
            // The curve, with the benchmark's first peak and every tenth point of the
            // reference solution marked for 1a.
            let mut marked = Vec::new();
            if let Some(s) = reference::van_keken_linear_growth(cfg.physics.viscosity_ratio) {
                m.growth_rate_error = rel(growth, s);
            }
            if cfg.physics.viscosity_ratio == 1.0 {
                m.vrms_peak_error = rel(peak.map(|p| p.1), r.vrms_peak);
                m.t_peak_error = rel(peak.map(|p| p.0), r.t_peak);
                let curve = reference::points(reference::VAN_KEKEN_1A_CURVE, "t", "vrms");
                m.vrms_curve_error = rms_relative_error(&vrms, &curve, f64::INFINITY, 0.0);
                marked.extend(curve.iter().step_by(10));
                marked.push((r.t_peak, r.vrms_peak));
                marked.sort_by(|a, b| a.0.total_cmp(&b.0));
            }
            compare(
                "vrms_van_keken",
                &vrms,
                &marked,
                (f64::INFINITY, 0.0),
                &mut points,
            );
        }
        (Case::TaylorGreen, Scene::TaylorGreen(scene)) => {
            m.velocity_l2_error = series.pairs("velocity_l2_error").last().map(|(_, e)| e);
            // The decay of vrms against the analytical e^(-2νk²t), marked every tenth row.
            let k = 2.0 * std::f64::consts::PI / scene.length;
            let rate = 2.0 * cfg.physics.viscosity * k * k;
            let vrms: Vec<(f64, f64)> = series.pairs("vrms").collect();
            if let Some(&(_, v0)) = vrms.first().filter(|p| p.1 > 0.0) {
                let decay: Vec<(f64, f64)> = vrms.iter().map(|&(t, v)| (t, v / v0)).collect();
                let exact: Vec<(f64, f64)> = vrms
                    .iter()
                    .step_by(10)
                    .map(|&(t, _)| (t, (-rate * t).exp()))
                    .collect();
                compare(
                    "decay_taylor_green",
                    &decay,
                    &exact,
                    (f64::INFINITY, 0.0),
                    &mut points,
                );
            }
        }
        _ => {}
    }
    row.primary_error = case
        .primary()
        .iter()
        .map(|name| {
            table::find(COLUMNS, name)
                .expect("the primary metrics are columns")
                .number(&row)
        })
        .try_fold(0.0f64, |m, e| e.map(|e| m.max(e)));
    Ok((row, points))
}

/// The peak `(t, y)` of a curve that rises and falls: its largest value, provided the curve
/// later falls below 90 % of it (so a run that ends still rising has no peak), refined by the
/// parabola through it and its two neighbours. An early transient smaller than the peak does
/// not count as the peak.
pub fn main_peak(curve: &[(f64, f64)]) -> Option<(f64, f64)> {
    let best = (0..curve.len()).reduce(|a, b| if curve[b].1 > curve[a].1 { b } else { a })?;
    let (t1, y1) = curve[best];
    if !curve[best..].iter().any(|p| p.1 < 0.9 * y1) {
        return None;
    }
    if best == 0 {
        return Some((t1, y1));
    }
    let ((t0, y0), (t2, y2)) = (curve[best - 1], curve[best + 1]);
    // Vertex of the parabola through the three points.
    let d0 = (y1 - y0) / (t1 - t0);
    let d1 = (y2 - y1) / (t2 - t1);
    let curvature = (d1 - d0) / (t2 - t0);
    if !(curvature < 0.0) {
        return Some((t1, y1));
    }
    let tv = 0.5 * (t0 + t1) - d0 / (2.0 * curvature);
    let tv = tv.clamp(t0, t2);
    let yv = y1 + d0 * (tv - t1) + curvature * (tv - t0) * (tv - t1);
    Some((tv, yv.max(y1)))
}

/// [`rms_relative_error`] of `simulated` against `reference`; also appends the simulated
/// curve and the reference points (with the simulated value there) to `points`.
fn compare(
    series: &'static str,
    simulated: &[(f64, f64)],
    reference: &[(f64, f64)],
    (x_max, origin): (f64, f64),
    points: &mut Vec<Point>,
) -> Option<f64> {
    points.extend(simulated.iter().map(|&(x, y)| Point {
        series,
        x,
        reference: None,
        simulated: Some(y),
    }));
    for &(x, y_ref) in reference.iter().filter(|p| p.0 <= x_max) {
        points.push(Point {
            series,
            x,
            reference: Some(y_ref),
            simulated: interpolate(simulated, x),
        });
    }
    rms_relative_error(simulated, reference, x_max, origin)
}

/// RMS of `(y - y_ref) / (y_ref - origin)` of a simulated curve (linearly interpolated) at the
/// reference points with `x <= x_max` inside the simulated span: the relative error of `y`
/// measured from `origin`; `None` when no point is covered.
pub fn rms_relative_error(
    simulated: &[(f64, f64)],
    reference: &[(f64, f64)],
    x_max: f64,
    origin: f64,
) -> Option<f64> {
    let errors: Vec<f64> = reference
        .iter()
        .filter(|p| p.0 <= x_max)
        .filter_map(|&(x, y_ref)| Some((interpolate(simulated, x)? - y_ref) / (y_ref - origin)))
        .collect();
    (!errors.is_empty())
        .then(|| (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt())
}

/// Linear interpolation in a curve sorted by x; `None` outside its span.
pub fn interpolate(curve: &[(f64, f64)], x: f64) -> Option<f64> {
    let k = curve.partition_point(|p| p.0 < x);
    if k == curve.len() {
        return None;
    }
    let (x1, y1) = curve[k];
    if x1 == x {
        return Some(y1);
    }
    if k == 0 {
        return None;
    }
    let (x0, y0) = curve[k - 1];
    Some(y0 + (y1 - y0) * (x - x0) / (x1 - x0))
}

/// Growth rate σ (1/s) of `a(t) = a0 cosh(σ (t - t0))`, the linear solution from rest, fitted
/// by least squares on `ln a` over the points until `a` first exceeds `2 a0`. `None` when `a`
/// never exceeds `2 a0` (no growth phase seen) or with fewer than three points before it does.
pub fn fit_cosh_growth(amplitude: &[(f64, f64)]) -> Option<f64> {
    let &(t0, a0) = amplitude.first()?;
    if !(a0 > 0.0) {
        return None;
    }
    let end = amplitude.iter().position(|p| p.1 > 2.0 * a0)?;
    let window: Vec<(f64, f64)> = amplitude[..end]
        .iter()
        .filter(|p| p.1 > 0.0)
        .map(|&(t, a)| (t - t0, (a / a0).ln()))
        .collect();
    if window.len() < 3 {
        return None;
    }
    // ln cosh x = |x| + ln(1 + e^(-2|x|)) - ln 2, which does not overflow.
    let ln_cosh = |x: f64| x.abs() + (-2.0 * x.abs()).exp().ln_1p() - std::f64::consts::LN_2;
    let cost = |s: f64| -> f64 {
        window
            .iter()
            .map(|&(t, la)| (la - ln_cosh(s * t)).powi(2))
            .sum()
    };
    // ln cosh(σ t) grows monotonically with σ at every t > 0, so the cost is unimodal in σ.
    let (mut lo, mut hi) = (0.0f64, 1e3f64);
    for _ in 0..200 {
        let m1 = lo + (hi - lo) / 3.0;
        let m2 = hi - (hi - lo) / 3.0;
        if cost(m1) < cost(m2) {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    Some(0.5 * (lo + hi))
}

/// The diagnostics of one run, by column.
struct Series {
    header: Vec<String>,
    rows: Vec<Vec<Option<f64>>>,
}

/// One row of [`Series`].
struct SeriesRow<'a> {
    header: &'a [String],
    cells: &'a [Option<f64>],
}

impl SeriesRow<'_> {
    fn get(&self, name: &str) -> Option<f64> {
        let i = self.header.iter().position(|h| h == name)?;
        self.cells[i]
    }
}

impl Series {
    fn read(path: &Path) -> std::io::Result<Series> {
        let (header, rows) = read_table(path)
            .map_err(|e| std::io::Error::other(format!("{}: {e}", path.display())))?;
        let rows = rows
            .into_iter()
            .map(|r| r.iter().map(|c| c.parse::<f64>().ok()).collect())
            .collect();
        Ok(Series { header, rows })
    }

    fn rows(&self) -> impl Iterator<Item = SeriesRow<'_>> {
        self.rows.iter().map(|cells| SeriesRow {
            header: &self.header,
            cells,
        })
    }

    /// `(time, value)` of the rows where column `name` has a value.
    fn pairs<'a>(&'a self, name: &'a str) -> impl Iterator<Item = (f64, f64)> + 'a {
        self.rows()
            .filter_map(move |r| Some((r.get("time")?, r.get(name)?)))
    }

    fn end_time(&self) -> f64 {
        self.rows()
            .filter_map(|r| r.get("time"))
            .fold(0.0, f64::max)
    }

    /// Mean of column `name` over the rows with `time >= from`.
    fn mean_after(&self, name: &str, from: f64) -> Option<f64> {
        let v: Vec<f64> = self
            .pairs(name)
            .filter(|(t, _)| *t >= from)
            .map(|(_, v)| v)
            .collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    }
}
