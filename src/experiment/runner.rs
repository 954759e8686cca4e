//! Running an experiment: runs execute in parallel, each deterministic; a run that blows up
//! is recorded as `unstable` with its reason and the sweep goes on; Ctrl-C stops every run
//! cleanly (rows written stay complete, recordings get their footer, the summary marks the
//! runs `interrupted`). A run whose folder holds a completed result with the same resolved
//! configuration is skipped unless `force` is set. With a [`Shard`] only that part of the
//! runs is run, and `summary.csv`, rebuilt from every run's `result.csv`, also holds the runs
//! other shards have finished.

use super::definition::{Colouring, RunConfig};
use super::summary::{self, Summary};
use super::{Experiment, RunSpec};
use crate::diagnostics::{self, Diagnostics};
use crate::output::csv::{self as table, fmt, write_table, RowWriter};
use crate::output::rerun as rr;
use crate::scene::Probe;
use crate::setup;
use crate::sim::evaluate::Compiled;
use crate::sim::method::{tag_of, Method, Precision};
use crate::sim::particles::Kind;
use crate::sim::real::Real;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// Set by the Ctrl-C handler: every run stops at its next step.
pub static STOP: AtomicBool = AtomicBool::new(false);

/// How to run.
#[derive(Clone, Debug)]
pub struct Options {
    /// Output root (`runs/` by default).
    pub out: PathBuf,
    /// Runs executed at once.
    pub jobs: usize,
    /// Threads in all; each run gets `threads / jobs` (at least one).
    pub threads: usize,
    /// Shorten every run to `run.quick_steps` steps.
    pub quick: bool,
    /// Redo runs that already finished (completed or unstable).
    pub force: bool,
    /// Also stream to a live viewer at this address.
    pub connect: Option<String>,
    /// Progress bars (a terminal) or plain lines.
    pub bars: bool,
    /// Run only this shard of the runs (`--shard K/N`).
    pub shard: Option<Shard>,
}

/// Shard `index` of `count` (`--shard K/N`, `0 <= K < N`): a fixed partition of the runs,
/// the same on every machine. The run ids are sorted (as bytes) and dealt out in turn, the
/// i-th id to shard `i mod N`, so that neighbouring runs of a sweep (similar costs) go to
/// different shards.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// K, from 0.
    pub index: usize,
    /// N, at least 1.
    pub count: usize,
}

impl Shard {
    /// The runs of this shard, in run order.
    pub fn select<'a>(&self, runs: &'a [RunSpec]) -> Vec<&'a RunSpec> {
        let mut ids: Vec<&str> = runs.iter().map(|r| r.id.as_str()).collect();
        ids.sort_unstable();
        runs.iter()
            .filter(|r| {
                let position = ids.binary_search(&r.id.as_str()).unwrap_or(0);
                position % self.count == self.index
            })
            .collect()
    }
}

impl std::str::FromStr for Shard {
    type Err = String;

    /// `K/N` with `0 <= K < N`.
    fn from_str(s: &str) -> Result<Shard, String> {
        let bad = || format!("`{s}` is not a shard K/N with 0 <= K < N (e.g. 0/4)");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            k.trim().parse::<usize>().map_err(|_| bad())?,
            n.trim().parse::<usize>().map_err(|_| bad())?,
        );
        if index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

pub use super::summary::{Outcome, Status};

/// A short method label for grouping runs: `pressure/density/integrator` tags, with `/f32`
/// appended for `precision = "f32"`.
pub fn method_label(m: &Method) -> String {
    match m.integrator {
        crate::sim::method::Integrator::Stokes => return "stokes".into(),
        crate::sim::method::Integrator::Dfsph => return "dfsph".into(),
        _ => {}
    }
    let label = format!(
        "{}/{}/{}",
        tag_of(&m.pressure),
        tag_of(&m.density),
        tag_of(&m.integrator)
    );
    match m.precision {
        Precision::F64 => label,
        Precision::F32 => format!("{label}/f32"),
    }
}

/// Runs the runs of `exp` (those of `opts.shard`, or all) and writes the output layout;
/// `summary.csv` is rebuilt from every run's `result.csv` after each run, so it holds the runs
/// of other shards too. Returns the outcomes of the runs run or skipped, in run order.
pub fn run(exp: &Experiment, opts: &Options) -> std::io::Result<Vec<Outcome>> {
    let root = opts.out.join(&exp.header.name);
    std::fs::create_dir_all(root.join("runs"))?;
    table::write_atomic(&root.join("experiment.toml"), exp.text.as_bytes())?;
    write_columns(&root)?;
    let selected = match opts.shard {
        Some(shard) => shard.select(&exp.runs),
        None => exp.runs.iter().collect(),
    };
    let outcomes: Mutex<Vec<Option<Outcome>>> = Mutex::new(vec![None; exp.runs.len()]);
    let mut todo = Vec::new();
    for &spec in &selected {
        match previous(&root, spec, opts) {
            Some(o) => outcomes.lock().unwrap()[spec.index] = Some(o),
            None => todo.push(spec),
        }
    }
    let skipped = selected.len() - todo.len();
    let progress = Progress::new(opts.bars, selected.len(), skipped);
    let jobs = opts.jobs.clamp(1, todo.len().max(1));
    let per_run = (opts.threads / jobs).max(1);
    // `jobs` plain threads take runs in order from a shared counter; each runs one at a time
    // inside its own rayon pool of `per_run` threads. (Nesting rayon pools would let a
    // blocked worker start further runs, so that every run progressed at once.)
    let next = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..jobs {
            s.spawn(|| {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(per_run).build();
                loop {
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    let Some(spec) = todo.get(k) else { break };
                    let outcome = match &pool {
                        Ok(pool) => pool.install(|| execute(exp, spec, &root, opts, &progress)),
                        Err(e) => error_outcome(spec, &e.to_string()),
                    };
                    let dir = root.join("runs").join(&spec.id);
                    let _ = std::fs::create_dir_all(&dir);
                    let _ = summary::write_result(&dir, &outcome);
                    progress.finish(&outcome);
                    outcomes.lock().unwrap()[spec.index] = Some(outcome);
                    let _ = summary::rebuild(&root, exp);
                }
            });
        }
    });
    progress.close();
    summary::rebuild(&root, exp)?;
    Ok(outcomes
        .into_inner()
        .unwrap()
        .into_iter()
        .flatten()
        .collect())
}

/// The stored outcome of a finished run (completed, or unstable: runs are deterministic, so
/// it would fail the same way again) with the same configuration, unless forced.
fn previous(root: &Path, spec: &RunSpec, opts: &Options) -> Option<Outcome> {
    if opts.force {
        return None;
    }
    let dir = root.join("runs").join(&spec.id);
    let config = std::fs::read_to_string(dir.join("config.toml")).ok()?;
    if config != toml::to_string(&spec.config).ok()? {
        return None;
    }
    let outcome = summary::read_result(&dir.join(summary::RESULT_FILE), &spec.id).ok()?;
    // A run stopped by its wall-time limit may finish on a second try.
    let finished = match outcome.status {
        Status::Completed => true,
        Status::Unstable => !outcome.get("failure_reason").starts_with(WALL_TIME),
        _ => false,
    };
    (finished && outcome.get("quick") == opts.quick.to_string()).then_some(outcome)
}

fn error_outcome(spec: &RunSpec, message: &str) -> Outcome {
    let config = &spec.config;
    let mut s = Summary::new(
        config.scene.tag(),
        &method_label(&config.method),
        Status::Error,
    );
    s.failure_reason = message.into();
    Outcome::new(&spec.id, &s)
}

/// Writes `columns.csv`: the type, unit and definition of every column of `diagnostics.csv`
/// and `summary.csv` (`result.csv` has the summary's columns), for the analysis.
fn write_columns(root: &Path) -> std::io::Result<()> {
    let mut rows = table::describe("diagnostics.csv", diagnostics::COLUMNS);
    rows.extend(table::describe("summary.csv", summary::COLUMNS));
    let header = table::DESCRIBE_HEADER.map(String::from);
    write_table(&root.join("columns.csv"), &header, &rows)
}

/// Executes one run; never panics out (a panic becomes an `error` outcome).
fn execute(
    exp: &Experiment,
    spec: &RunSpec,
    root: &Path,
    opts: &Options,
    progress: &Progress,
) -> Outcome {
    let dir = root.join("runs").join(&spec.id);
    // The run is redone: its earlier result no longer stands (nor counts in the summary).
    let _ = std::fs::remove_file(dir.join(summary::RESULT_FILE));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        match spec.config.scene.dim() {
            3 => match spec.config.method.precision {
                Precision::F64 => simulate::<3, f64>(exp, spec, &dir, opts, progress),
                Precision::F32 => simulate::<3, f32>(exp, spec, &dir, opts, progress),
            },
            _ => match spec.config.method.precision {
                Precision::F64 => simulate::<2, f64>(exp, spec, &dir, opts, progress),
                Precision::F32 => simulate::<2, f32>(exp, spec, &dir, opts, progress),
            },
        }
    }));
    let outcome = match result {
        Ok(Ok(o)) => o,
        Ok(Err(e)) => error_outcome(spec, &e.to_string()),
        Err(panic) => {
            let msg = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "panic".into());
            error_outcome(spec, &format!("panic: {msg}"))
        }
    };
    outcome
}

/// Particle kind names and colours.
fn kind_styles(n_kinds: usize) -> Vec<rr::KindStyle> {
    let names: &[(&str, [u8; 4])] = if n_kinds > 1 {
        &[
            ("light", [235, 235, 220, 255]),
            ("heavy", [60, 60, 70, 255]),
        ]
    } else {
        &[("water", [40, 120, 230, 255])]
    };
    names
        .iter()
        .take(n_kinds.max(1))
        .enumerate()
        .map(|(i, (n, c))| rr::KindStyle {
            name: n.to_string(),
            class_id: i as u16,
            color: *c,
        })
        .collect()
}

/// Diagnostics logged to the recording as time series.
const LOGGED: [&str; 9] = [
    "mean_density_error",
    "kinetic_energy",
    "max_speed",
    "dt",
    "interface_height",
    "interface_max",
    "front",
    "bottom_pressure_error",
    "velocity_l2_error",
];

/// Runs one run in `D` dimensions (the scene's), with the particle state in `R` (the
/// method's precision).
fn simulate<const D: usize, R: Compiled>(
    exp: &Experiment,
    spec: &RunSpec,
    dir: &Path,
    opts: &Options,
    progress: &Progress,
) -> std::io::Result<Outcome> {
    let cfg: &RunConfig = &spec.config;
    let watch = Watch {
        begun: Instant::now(),
        limit: cfg.run.max_wall_time,
    };
    std::fs::create_dir_all(dir)?;
    let config_text = toml::to_string(cfg).map_err(std::io::Error::other)?;
    std::fs::write(dir.join("config.toml"), &config_text)?;
    let mut setup = setup::build_in::<D, R>(
        &cfg.scene,
        &cfg.method,
        &cfg.physics,
        &cfg.run.stability,
        cfg.run.seed,
    );
    let n_kinds = setup.sim.params.rest_density.len();
    let mut diag_out = RowWriter::create(&dir.join("diagnostics.csv"), diagnostics::COLUMNS)?;
    let logged: Vec<&str> = LOGGED
        .iter()
        .copied()
        .filter(|name| applies(name, &setup.probe))
        .collect();
    let target = match (&opts.connect, cfg.output.recording) {
        (Some(url), true) => Some(rr::Target::Both(dir.join("recording.rrd"), url.clone())),
        (Some(url), false) => Some(rr::Target::Connect(url.clone())),
        (None, true) => Some(rr::Target::File(dir.join("recording.rrd"))),
        (None, false) => None,
    };
    let colouring = match cfg.output.colouring {
        Colouring::Kind => rr::Colouring::Kind,
        Colouring::Density => rr::Colouring::Density,
        Colouring::Speed => rr::Colouring::Speed,
    };
    let sink = match &target {
        Some(t) => Some(
            rr::RerunSink::create(
                &format!("sphlab/{}", exp.header.name),
                &spec.id,
                t,
                &config_text,
                &kind_styles(n_kinds),
                &logged,
                colouring,
                D,
            )
            .map_err(std::io::Error::other)?,
        ),
        None => None,
    };
    let radius = 0.5 * setup.sim.params.spacing as f32;
    let mut frame = FrameBuffers::new(n_kinds);
    if let Some(s) = &sink {
        let p = setup.sim.state_f64();
        let walls: Vec<[f32; D]> = (0..p.len())
            .filter(|&i| !p.kind[i].is_fluid())
            .map(|i| p.pos[i].0.map(|c| c as f32))
            .collect();
        s.log_boundary(&walls, radius)
            .map_err(std::io::Error::other)?;
    }
    let end_time = cfg.end_time();
    let max_steps = match (opts.quick, cfg.run.steps) {
        (true, Some(s)) => Some(s.min(cfg.run.quick_steps)),
        (true, None) => Some(cfg.run.quick_steps),
        (false, s) => s,
    };
    let start = Instant::now();
    let mut status = Status::Completed;
    let mut failure = None;
    let mut first: Option<Diagnostics> = None;
    let mut last = Diagnostics::default();
    let mut max_err = 0.0f64;
    let mut growth = Vec::new();
    let mut mode = Vec::new();
    let mut vrms = Vec::new();
    let mut record = |sim: &crate::sim::step::Simulation<D, R>, last: &mut Diagnostics| {
        let mut d = diagnostics::measure(sim, &setup.probe);
        d.wall_time = start.elapsed().as_secs_f64();
        max_err = max_err.max(d.mean_density_error);
        if let Some(h) = d.interface_max {
            growth.push((d.time, h));
        }
        if let Some(a) = d.interface_mode {
            mode.push((d.time, a));
        }
        vrms.push((d.time, d.vrms));
        if let Some(s) = &sink {
            let values: Vec<(&str, f64)> = logged
                .iter()
                .filter_map(|&n| d.get(n).map(|v| (n, v)))
                .collect();
            let _ = s.log_diagnostics(d.step, d.time, &values);
        }
        let r = diag_out.write(&d);
        if first.is_none() {
            first = Some(d.clone());
        }
        *last = d;
        r
    };
    loop {
        let sim = &setup.sim;
        let due_diag = sim.step.is_multiple_of(cfg.run.diagnostics_every);
        if due_diag {
            record(sim, &mut last)?;
        }
        if sim.step.is_multiple_of(cfg.run.frame_every) {
            if let Some(s) = &sink {
                frame.fill(sim, colouring);
                let kinds = frame.kinds();
                s.log_frame(sim.step, sim.time, &kinds, radius, frame.range)
                    .map_err(std::io::Error::other)?;
            }
        }
        let done = end_time.is_some_and(|t| sim.time >= t - 1e-12)
            || max_steps.is_some_and(|s| sim.step >= s);
        if done {
            break;
        }
        if STOP.load(Ordering::Relaxed) {
            status = Status::Interrupted;
            break;
        }
        if let Err(f) = setup.sim.advance() {
            status = Status::Unstable;
            failure = Some((f.step, f.time, f.reason.to_string()));
            break;
        }
        let sim = &setup.sim;
        if let Some(reason) = watch.check(sim.step, sim.time, end_time, max_steps) {
            status = Status::Unstable;
            failure = Some((sim.step, sim.time, reason));
            break;
        }
        progress.tick(spec, &setup.sim, end_time, max_steps);
    }
    if last.step != setup.sim.step {
        record(&setup.sim, &mut last)?;
    }
    let wall = start.elapsed().as_secs_f64();
    if let Some(s) = sink {
        s.close().map_err(std::io::Error::other)?;
    }
    let sim = &setup.sim;
    let (growth_rate, time_to_lid, atwood, cosh_growth_rate) = match setup.probe {
        Probe::Interface { y0, top, .. } | Probe::Surface { y0, top, .. } => {
            let rho = &sim.params.rest_density;
            let atwood = (rho[1] - rho[0]) / (rho[1] + rho[0]);
            let (rate, lid) = fit_growth(&growth, y0, top, sim.params.spacing);
            let rise: Vec<(f64, f64)> = growth.iter().map(|&(t, h)| (t, h - y0)).collect();
            let cosh = crate::validation::fit_cosh_growth(&rise);
            (rate, lid, Some(atwood), cosh)
        }
        _ => (None, None, None, None),
    };
    let mut s = Summary::new(cfg.scene.tag(), &method_label(&cfg.method), status);
    s.n_particles = Some(sim.particles.len());
    s.n_fluid = Some(setup.n_fluid);
    s.steps = Some(sim.step);
    s.sim_time = Some(sim.time);
    s.wall_time_s = Some(wall);
    if let Some((step, time, reason)) = failure {
        s.failure_step = Some(step);
        s.failure_time = Some(time);
        s.failure_reason = reason;
    }
    s.quick = Some(opts.quick);
    s.first = first;
    s.last = Some(last);
    s.max_mean_density_error = Some(max_err);
    s.growth_rate = growth_rate;
    s.time_to_lid = time_to_lid;
    s.atwood = atwood;
    s.vrms_growth_rate = sim.stokes.as_ref().and_then(|_| fit_vrms_growth(&vrms));
    s.linear_growth_rate = cfg.scene.kind().reference_growth_rate(&cfg.physics);
    s.cosh_growth_rate = cosh_growth_rate;
    s.mode_growth_rate = sim
        .stokes
        .is_none()
        .then(|| crate::validation::fit_cosh_growth(&mode))
        .flatten();
    s.regime = Some(super::regime::assess(cfg));
    Ok(Outcome::new(&spec.id, &s))
}

/// The tag of a run stopped by its wall-time limit (`failure_reason = "wall_time: ..."`).
pub const WALL_TIME: &str = "wall_time";

/// The wall-clock watch of a run, from the start of its set-up: `run.max_wall_time`, and the
/// pace of the run so far.
struct Watch {
    begun: Instant,
    /// `run.max_wall_time` (s).
    limit: f64,
}

impl Watch {
    /// Why the run must stop after `step` steps at simulated time `time`, if it must: it has
    /// run longer than the limit; or, once it has run a tenth of the limit (at most ten
    /// minutes), the share of its end reached so far (time over `end_time` or steps over
    /// `max_steps`, whichever is nearer) shows that it would take more than twice the limit.
    fn check(
        &self,
        step: u64,
        time: f64,
        end_time: Option<f64>,
        max_steps: Option<u64>,
    ) -> Option<String> {
        let elapsed = self.begun.elapsed().as_secs_f64();
        let rate = step as f64 / elapsed.max(1e-9);
        if elapsed > self.limit {
            return Some(format!(
                "{WALL_TIME}: the run passed run.max_wall_time = {} s at step {step}, t = {} s \
                 ({rate:.3} steps/s)",
                self.limit,
                fmt(time)
            ));
        }
        if elapsed < (0.1 * self.limit).min(600.0) {
            return None;
        }
        let done = end_time
            .map_or(0.0, |t| time / t)
            .max(max_steps.map_or(0.0, |s| step as f64 / s as f64));
        let projected = elapsed / done;
        (projected > 2.0 * self.limit).then(|| {
            format!(
                "{WALL_TIME}: at its pace so far ({rate:.3} steps/s, {:.3} % of the run in \
                 {elapsed:.1} s) the run would take about {projected:.3e} s, more than twice \
                 run.max_wall_time = {} s (stopped at step {step}, t = {} s)",
                100.0 * done,
                self.limit,
                fmt(time)
            )
        })
    }
}

/// True when diagnostic `name` is defined for the scene's probe.
fn applies(name: &str, probe: &Probe) -> bool {
    match name {
        "interface_height" | "interface_max" | "interface_mode" => {
            matches!(probe, Probe::Interface { .. } | Probe::Surface { .. })
        }
        "front" => matches!(probe, Probe::DamBreak { .. }),
        "bottom_pressure_error" => matches!(probe, Probe::Hydrostatic { .. }),
        "velocity_l2_error" => matches!(probe, Probe::TaylorGreen { .. }),
        _ => true,
    }
}

/// Growth rate of the tallest light-fluid column: a least-squares fit of `ln(a)` against t,
/// `a = interface_max - y0`, over the early exponential phase (from the first time a passes
/// 1.25 times its initial value, or `dx`, until it reaches half the distance to the lid); and the
/// first time the light fluid reaches the lid (`interface_max >= top - 1.5 dx`).
pub fn fit_growth(series: &[(f64, f64)], y0: f64, top: f64, dx: f64) -> (Option<f64>, Option<f64>) {
    let lid = series
        .iter()
        .find(|(_, h)| *h >= top - 1.5 * dx)
        .map(|(t, _)| *t);
    let a0 = series.first().map(|(_, h)| (h - y0).max(dx)).unwrap_or(dx);
    let lo = 1.25 * a0;
    let hi = 0.5 * (top - y0);
    let pts: Vec<(f64, f64)> = series
        .iter()
        .map(|&(t, h)| (t, h - y0))
        .skip_while(|(_, a)| *a < lo)
        .take_while(|(_, a)| *a <= hi)
        .map(|(t, a)| (t, a.ln()))
        .collect();
    (least_squares_slope(&pts), lid)
}

/// The creeping-flow growth rate `d ln vrms / dt` at t = 0 ([`fit_initial_growth`]) over the
/// linear phase: until vrms first exceeds twice its initial value, or the whole run.
pub fn fit_vrms_growth(vrms: &[(f64, f64)]) -> Option<f64> {
    let v0 = vrms.first()?.1;
    let end = vrms
        .iter()
        .find(|p| p.1 > 2.0 * v0)
        .map_or(f64::INFINITY, |p| p.0);
    fit_initial_growth(vrms, end)
}

/// Initial growth rate `σ0 = d ln y / dt` at the first point `t0`: the linear coefficient of
/// the least-squares quadratic `ln y ≈ c0 + σ0 (t - t0) + c2 (t - t0)²` over the points with
/// `t <= t_max` (at least four, all positive). The quadratic term takes up the acceleration
/// of a growth that is not purely exponential, which a straight line through `ln y` would
/// fold into its slope: on the reference solution of van Keken 1a
/// (`validation::reference::VAN_KEKEN_1A_CURVE`) over `t <= t_peak / 4` the straight line
/// gives 0.011384 (+4.1 % on linear theory's 0.01094019), this 0.010918 (-0.2 %).
pub fn fit_initial_growth(curve: &[(f64, f64)], t_max: f64) -> Option<f64> {
    let t0 = curve.first()?.0;
    let pts: Vec<(f64, f64)> = curve
        .iter()
        .filter(|p| p.0 <= t_max && p.1 > 0.0)
        .map(|&(t, y)| (t - t0, y.ln()))
        .collect();
    let span = pts.iter().map(|p| p.0).fold(0.0, f64::max);
    if pts.len() < 4 || !(span > 0.0) {
        return None;
    }
    // Normal equations in s = (t - t0) / span, for conditioning.
    let mut a = [[0.0f64; 3]; 3];
    let mut b = [0.0f64; 3];
    for &(t, ly) in &pts {
        let s = t / span;
        let basis = [1.0, s, s * s];
        for r in 0..3 {
            b[r] += basis[r] * ly;
            for c in 0..3 {
                a[r][c] += basis[r] * basis[c];
            }
        }
    }
    solve3(a, b).map(|c| c[1] / span)
}

/// The solution of the 3x3 system `a x = b` by Cramer's rule; `None` when `a` is singular.
fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(&a);
    if !(d.abs() > 0.0) {
        return None;
    }
    Some(std::array::from_fn(|c| {
        let mut m = a;
        for r in 0..3 {
            m[r][c] = b[r];
        }
        det(&m) / d
    }))
}

/// The least-squares slope of `y` against `t` through at least three points; `None` with fewer
/// or when every `t` is the same.
pub fn least_squares_slope(pts: &[(f64, f64)]) -> Option<f64> {
    if pts.len() < 3 {
        return None;
    }
    let n = pts.len() as f64;
    let (st, sy) = pts.iter().fold((0.0, 0.0), |(a, b), (t, y)| (a + t, b + y));
    let (mt, my) = (st / n, sy / n);
    let (num, den) = pts.iter().fold((0.0, 0.0), |(a, b), (t, y)| {
        (a + (t - mt) * (y - my), b + (t - mt) * (t - mt))
    });
    (den > 0.0).then(|| num / den)
}

/// Reused buffers of positions (and colour values) per kind for recording frames.
struct FrameBuffers<const D: usize> {
    pos: Vec<Vec<[f32; D]>>,
    val: Vec<Vec<f32>>,
    with_values: bool,
    range: (f32, f32),
}

impl<const D: usize> FrameBuffers<D> {
    fn new(n_kinds: usize) -> Self {
        FrameBuffers {
            pos: vec![Vec::new(); n_kinds.max(1)],
            val: vec![Vec::new(); n_kinds.max(1)],
            with_values: false,
            range: (0.0, 1.0),
        }
    }

    fn fill<R: Real>(
        &mut self,
        sim: &crate::sim::step::Simulation<D, R>,
        colouring: rr::Colouring,
    ) {
        let p = sim.state_f64();
        self.pos.iter_mut().for_each(Vec::clear);
        self.val.iter_mut().for_each(Vec::clear);
        self.with_values = !matches!(colouring, rr::Colouring::Kind);
        let (mut lo, mut hi) = (f32::MAX, f32::MIN);
        for i in 0..p.len() {
            let k = p.kind[i];
            if k == Kind::BOUNDARY {
                continue;
            }
            let b = k.index().min(self.pos.len() - 1);
            self.pos[b].push(p.pos[i].0.map(|c| c as f32));
            if self.with_values {
                let v = match colouring {
                    rr::Colouring::Density => p.rho[i] as f32,
                    _ => p.vel[i].norm() as f32,
                };
                lo = lo.min(v);
                hi = hi.max(v);
                self.val[b].push(v);
            }
        }
        self.range = if lo < hi { (lo, hi) } else { (lo, lo + 1.0) };
    }

    fn kinds(&self) -> Vec<rr::FrameKind<'_, D>> {
        self.pos
            .iter()
            .zip(&self.val)
            .map(|(p, v)| rr::FrameKind {
                positions: p,
                values: self.with_values.then_some(&v[..]),
            })
            .collect()
    }
}

/// Progress display: bars on a terminal, plain lines otherwise.
struct Progress {
    bars: Option<(indicatif::MultiProgress, indicatif::ProgressBar)>,
    total: usize,
    done: Mutex<usize>,
    active: Mutex<Vec<(String, indicatif::ProgressBar)>>,
}

impl Progress {
    fn new(bars: bool, total: usize, skipped: usize) -> Self {
        let bars = bars.then(|| {
            let mp = indicatif::MultiProgress::new();
            let pb = mp.add(indicatif::ProgressBar::new(total as u64));
            pb.set_style(
                indicatif::ProgressStyle::with_template(
                    "{prefix:>8} [{bar:30}] {pos}/{len} runs {msg}",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            pb.set_prefix("sweep");
            pb.set_position(skipped as u64);
            (mp, pb)
        });
        if skipped > 0 && bars.is_none() {
            eprintln!("{skipped} of {total} runs already finished: skipped (use --force to redo)");
        }
        Progress {
            bars,
            total,
            done: Mutex::new(skipped),
            active: Mutex::new(Vec::new()),
        }
    }

    fn tick<const D: usize, R: Real>(
        &self,
        spec: &RunSpec,
        sim: &crate::sim::step::Simulation<D, R>,
        end: Option<f64>,
        steps: Option<u64>,
    ) {
        let Some((mp, _)) = &self.bars else { return };
        if !sim.step.is_multiple_of(20) {
            return;
        }
        let frac = match (end, steps) {
            (_, Some(s)) => sim.step as f64 / s as f64,
            (Some(t), None) => sim.time / t,
            _ => 0.0,
        };
        let mut active = self.active.lock().unwrap();
        let pb = match active.iter().find(|(id, _)| *id == spec.id) {
            Some((_, pb)) => pb.clone(),
            None => {
                let pb = mp.add(indicatif::ProgressBar::new(1000));
                pb.set_style(
                    indicatif::ProgressStyle::with_template("{prefix:>8} [{bar:30}] {msg}")
                        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
                );
                pb.set_prefix("run");
                active.push((spec.id.clone(), pb.clone()));
                pb
            }
        };
        pb.set_position((frac.clamp(0.0, 1.0) * 1000.0) as u64);
        pb.set_message(format!("{} t={:.3}s step {}", spec.id, sim.time, sim.step));
    }

    fn finish(&self, o: &Outcome) {
        let mut done = self.done.lock().unwrap();
        *done += 1;
        let reason = o.get("failure_reason");
        let line = format!(
            "[{}/{}] {}: {}{}",
            *done,
            self.total,
            o.id,
            o.status.as_str(),
            if reason.is_empty() {
                String::new()
            } else {
                format!(" ({reason})")
            }
        );
        match &self.bars {
            Some((mp, pb)) => {
                let mut active = self.active.lock().unwrap();
                if let Some(i) = active.iter().position(|(id, _)| *id == o.id) {
                    let (_, bar) = active.remove(i);
                    bar.finish_and_clear();
                    mp.remove(&bar);
                }
                pb.inc(1);
                let _ = mp.println(line);
            }
            None => eprintln!("{line}"),
        }
    }

    fn close(&self) {
        if let Some((_, pb)) = &self.bars {
            pb.finish_and_clear();
        }
    }
}
