//! `sphlab bench`: speed figures written to CSV, measured side by side in one process.
//!
//! Cases (the dam break of Martin & Moyce, column 1 m x 2 m in a 4 m tank; 2-D unless named):
//! - `wcsph`: Wendland C2 (h = 1.3 dx), continuity density with δ-SPH 0.1, Tait γ = 7,
//!   Monaghan (1992) pressure and artificial viscosity α = 0.01, Adami walls, symplectic
//!   position Verlet, CFL 0.2;
//! - `wcsph_f32` (in `scaling`): `wcsph` with `precision = "f32"`, the particle state and the
//!   step's arithmetic in single precision;
//! - `report`: the report's method (poly6 density by summation with h = 3.2 dx, linear EOS,
//!   Clavet force with near-pressure, Clavet viscosity, Lennard-Jones walls, forward Euler at
//!   dt = 1e-4 s) with the constants calibrated in `experiments/dam_break.toml`; it becomes
//!   unstable within a few hundred steps at 1e5 particles and more, and the rate is then per
//!   step taken;
//! - `cell_grid` against `all_pairs`: one density summation with each neighbour search
//!   (the report measured the cell list 5x faster);
//! - `wcsph` with a recording (frame every 50 steps) against without, twice, alternating;
//! - `standard`: the dam break at spacing 0.01 m (about 20,000 fluid particles; 0.04 m with
//!   `--quick`) with WCSPH, and with DFSPH (`method = "dfsph"`, [`DFSPH`] with the physics
//!   [`DFSPH_PHYSICS`]; and as `dfsph_peer_tolerance`, [`DFSPH_PEER_TOLERANCE`], at the
//!   tolerances of SPlisHSPlasH's own dam-break scene), on 2 threads from
//!   rest to t = 0.3 s: `sim_seconds_per_hour`, the
//!   figure that compares explicit and implicit solvers, and `front_rms_error`, the surge
//!   front against Martin & Moyce (1952) at their points up to the time reached (as
//!   `sphlab validate` measures it).
//!
//! - `stokes`: the creeping-flow integrator on van Keken et al. (1997) case 1a
//!   (`experiments/validation/van_keken.toml`, h = 2 dx) at 20, 40, 60 and 80 particles per height
//!   (20 and 30 with `--quick`), on 2 threads, 10 steps after the first solve: the solver's
//!   wall time and pressure iterations per step, its unknowns and stored matrix entries against
//!   N, and as its accuracy `vrms0_error`, the first solve's vrms against linear theory's
//!   1.853027e-4 (`analysis/van_keken_linear.py`).
//!
//! - `scaling_3d`: `wcsph` on the 3-D dam break (the 2-D tank extruded over a periodic
//!   breadth of 0.5 m, which the column spans; 1.5 m below 1e4 fluid particles) at 1e4, 1e5 and
//!   1e6 fluid particles (1e3 and 1e4 with `--quick`), on 1 and 2 threads, beside the 2-D
//!   `scaling` rows.
//!
//! Columns beyond the rate: `ns_per_pair`, the time per particle-step over the mean neighbour
//! count (the cost of one neighbour pair, comparable across dimensions: a 3-D support holds
//! about 75 neighbours at `h = 1.3 dx`, a 2-D one 21), and, for the `scaling` cases,
//! `bytes_per_particle`, the resident memory the case added (its particles, cell grid and
//! buffers) over its particles, walls included.
//!
//! The `case` column names which of these a row belongs to: `scaling`, `scaling_3d`, `search`,
//! `recording`, `standard` or `stokes`; `sphlab bench --case NAME` (repeatable) runs only
//! those.
//!
//! Each case warms up, then times a fixed number of steps. Figures depend on the machine and
//! its load: compare rows of one run, not across runs.

use crate::output::csv::{clock, fixed, number, text, Column};
use crate::output::rerun as rr;
use crate::physics::Physics;
use crate::scene::Scene;
use crate::setup;
use crate::sim::evaluate::Compiled;
use crate::sim::method::{Method, Precision};
use crate::sim::neighbours::all_pairs;
use crate::sim::stability::Limits;
use crate::validation::{reference, rms_relative_error};
use std::io::Write;
use std::path::Path;
use std::time::Instant;

/// The columns of the benchmark CSV, in order: the contract (names and order never change;
/// new columns are added).
pub const COLUMNS: &[Column<Row>] = &[
    text(
        "scene",
        "",
        "`dam_break`, or `van_keken` for the stokes case",
        |r| {
            if r.stokes.is_some() {
                "van_keken"
            } else {
                "dam_break"
            }
            .into()
        },
    ),
    text(
        "method",
        "",
        "`wcsph`, `wcsph_f32`, `report`, `cell_grid`, `all_pairs` or `stokes`",
        |r| r.method.clone(),
    ),
    text("dim", "", "dimension", |r| r.dim.to_string()),
    number(
        "n_particles",
        "count",
        "all particles, walls included",
        |r| Some(r.n_particles as f64),
    ),
    number("n_fluid", "count", "fluid particles", |r| {
        Some(r.n_fluid as f64)
    }),
    number("threads", "count", "threads", |r| Some(r.threads as f64)),
    number("steps", "count", "steps timed", |r| Some(r.steps as f64)),
    clock(fixed(
        "wall_s",
        "s",
        "wall time of the timed steps",
        6,
        |r| Some(r.wall_s),
    )),
    clock(fixed(
        "particle_steps_per_s",
        "particle-steps/s",
        "`n_fluid steps / wall_s`",
        0,
        |r| Some(r.rate()),
    )),
    clock(fixed(
        "ns_per_particle_step",
        "ns",
        "`1e9 / particle_steps_per_s`",
        1,
        |r| Some(1e9 / r.rate()),
    )),
    fixed("mean_neighbours", "count", "mean neighbour count", 2, |r| {
        Some(r.mean_neighbours)
    }),
    fixed(
        "peak_rss_mb",
        "MB",
        "resident memory after the case",
        1,
        |r| Some(r.rss_mb),
    ),
    text(
        "recording",
        "",
        "`true` when a recording was written",
        |r| r.recording.to_string(),
    ),
    clock(fixed(
        "sim_seconds_per_hour",
        "s/h",
        "simulated seconds per wall hour at the measured rate",
        2,
        |r| Some(r.sim_seconds_per_hour),
    )),
    text(
        "case",
        "",
        "`scaling`, `scaling_3d`, `search`, `recording`, `standard` or `stokes`",
        |r| r.case.into(),
    ),
    fixed(
        "front_rms_error",
        "relative",
        "standard: the surge front against Martin & Moyce (1952), as `sphlab validate` \
         measures it",
        4,
        |r| r.front_rms_error,
    ),
    clock(fixed(
        "solver_seconds_per_step",
        "s",
        "stokes: assembly, factorisation and solves per step",
        6,
        |r| r.stokes.map(|c| c.seconds_per_step),
    )),
    fixed(
        "solver_iterations_per_step",
        "count",
        "stokes: pressure iterations per step",
        2,
        |r| r.stokes.map(|c| c.iterations_per_step),
    ),
    number(
        "solver_unknowns",
        "count",
        "stokes: velocity unknowns",
        |r| r.stokes.map(|c| c.unknowns as f64),
    ),
    number(
        "solver_nonzeros",
        "count",
        "stokes: stored entries of the matrix's lower triangle",
        |r| r.stokes.map(|c| c.nonzeros as f64),
    ),
    fixed(
        "vrms0_error",
        "relative",
        "stokes: the first solve's vrms against linear theory's 1.853027e-4",
        4,
        |r| r.stokes.map(|c| c.vrms0_error),
    ),
    clock(fixed(
        "ns_per_pair",
        "ns",
        "`ns_per_particle_step / mean_neighbours`, the cost of one neighbour pair (comparable \
         across dimensions); empty for the stokes case",
        2,
        |r| {
            (r.mean_neighbours > 0.0 && r.stokes.is_none())
                .then(|| 1e9 / r.rate() / r.mean_neighbours)
        },
    )),
    fixed(
        "bytes_per_particle",
        "B",
        "scaling cases: the resident memory the case added (particles, cell grid, neighbour \
         lists, step buffers) over its particles",
        0,
        |r| r.bytes_per_particle,
    ),
    fixed(
        "accounted_bytes_per_particle",
        "B",
        "scaling cases: the bytes the particle fields, cell grid (with the sort's spares), \
         neighbour lists and evaluation buffers hold after the case (their lengths), over its \
         particles: what the engine uses, whatever the allocator reuses",
        0,
        |r| r.memory.map(|m| m.accounted),
    ),
    fixed(
        "list_bytes_per_particle",
        "B",
        "scaling cases: the neighbour lists' share of `accounted_bytes_per_particle`",
        0,
        |r| r.memory.map(|m| m.lists),
    ),
    number(
        "laps",
        "count",
        "scaling, scaling_3d and recording cases: the laps the timed steps were split into, \
         each timed on its own",
        |r| r.laps.map(|l| l.count as f64),
    ),
    clock(fixed(
        "lap_rate_median",
        "particle-steps/s",
        "the median over the laps of `n_fluid lap_steps / lap_wall_s`",
        0,
        |r| r.laps.map(|l| l.median),
    )),
    clock(fixed(
        "lap_rate_best",
        "particle-steps/s",
        "the fastest lap's rate: the one least slowed by other load on a shared machine",
        0,
        |r| r.laps.map(|l| l.best),
    )),
];

/// One measured row.
#[derive(Clone, Debug)]
pub struct Row {
    /// Method name (`wcsph`, `wcsph_f32`, `report`, `cell_grid`, `all_pairs`).
    pub method: String,
    /// Dimension, 2 or 3.
    pub dim: usize,
    /// All particles, walls included.
    pub n_particles: usize,
    /// Fluid particles.
    pub n_fluid: usize,
    /// Threads.
    pub threads: usize,
    /// Steps timed.
    pub steps: u64,
    /// Wall time of the timed steps (s).
    pub wall_s: f64,
    /// Mean neighbour count.
    pub mean_neighbours: f64,
    /// Resident memory after the case (MB).
    pub rss_mb: f64,
    /// Resident memory the case added (its particles, grid and buffers) over all its
    /// particles, walls included (bytes; `scaling` cases only).
    pub bytes_per_particle: Option<f64>,
    /// Whether a recording was written.
    pub recording: bool,
    /// Simulated seconds per wall hour at the measured rate.
    pub sim_seconds_per_hour: f64,
    /// Which case: `scaling`, `scaling_3d`, `search`, `recording`, `standard` or `stokes`.
    pub case: &'static str,
    /// Surge front against Martin & Moyce (standard case only).
    pub front_rms_error: Option<f64>,
    /// The creeping-flow solver's cost and accuracy (stokes case only).
    pub stokes: Option<StokesCost>,
    /// The engine's buffers, counted (`scaling` cases only).
    pub memory: Option<Accounted>,
    /// The rates of the laps of the timed steps (`scaling` and `recording` cases only).
    pub laps: Option<Laps>,
}

/// The timed steps of a case split into [`LAPS`] laps, each timed on its own: on a shared
/// machine a burst of other load slows some laps and not others, so the median and the best
/// lap tell the code's speed apart from the machine's load better than the whole.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Laps {
    /// Laps with at least one step (fewer than [`LAPS`] when a blow-up ended the steps).
    pub count: usize,
    /// The median lap rate (fluid particle-steps/s; of an even count, the mean of the middle
    /// two).
    pub median: f64,
    /// The fastest lap's rate (fluid particle-steps/s).
    pub best: f64,
}

/// Laps a timed case is split into.
pub const LAPS: u64 = 5;

impl Laps {
    /// The laps of `rates` (fluid particle-steps/s, one per lap with a step), or none.
    fn of(mut rates: Vec<f64>) -> Option<Laps> {
        if rates.is_empty() {
            return None;
        }
        rates.sort_by(f64::total_cmp);
        let n = rates.len();
        Some(Laps {
            count: n,
            median: 0.5 * (rates[(n - 1) / 2] + rates[n / 2]),
            best: rates[n - 1],
        })
    }
}

/// Bytes per particle (walls included) the engine's buffers hold, from their lengths.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Accounted {
    /// Particle fields, cell grid with the sort's spares, neighbour lists and evaluation
    /// buffers.
    pub accounted: f64,
    /// The neighbour lists alone (list starts, words, positions of the last build).
    pub lists: f64,
}

impl Row {
    /// Fluid particle-steps per second.
    fn rate(&self) -> f64 {
        self.n_fluid as f64 * self.steps as f64 / self.wall_s.max(1e-12)
    }
}

/// What a `stokes` row adds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StokesCost {
    /// Assembly, factorisation and solves per step (s).
    pub seconds_per_step: f64,
    /// Pressure iterations per step.
    pub iterations_per_step: f64,
    /// Velocity unknowns.
    pub unknowns: usize,
    /// Stored entries of the matrix's lower triangle.
    pub nonzeros: usize,
    /// Relative error of the first solve's vrms against linear theory.
    pub vrms0_error: f64,
}

/// vrms of van Keken case 1a at t = 0 by linear theory (`analysis/van_keken_linear.py`).
const VRMS_LINEAR: f64 = 1.853027e-4;

/// The DFSPH dam-break definition with the `[method.dfsph]` table `$dfsph` (an inline TOML
/// table): [`DFSPH`] and [`DFSPH_PEER_TOLERANCE`] differ in their tolerances only.
macro_rules! dfsph_dam_break {
    ($dfsph:literal) => {
        concat!(
            "integrator = \"dfsph\"\n",
            "h_factor = 1.0\n",
            "viscosity = \"morris1997\"\n",
            "time_step = { cfl = { courant = 0.6, max_dt = 0.002 } }\n",
            "dfsph = ",
            $dfsph,
            "\n"
        )
    };
}

/// DFSPH as `validation/dam_break.toml` runs it: the default tolerances, a support of two
/// spacings (`h = dx`, as SPlisHSPlasH's), Courant number 0.6, steps of at most 2 ms, the
/// Chebyshev acceleration tuned for this case (spectral radius 0.98, docs/dfsph.md) and
/// Morris et al.'s (1997) explicit viscosity with no-slip walls, at [`DFSPH_PHYSICS`]'s
/// viscosity.
pub const DFSPH: &str = dfsph_dam_break!("{ spectral_radius = 0.98 }");

/// The physics of the DFSPH dam break (`validation/dam_break.toml`'s `dfsph` variant and
/// the `dfsph` row of the standard case): a kinematic viscosity of 1e-3 m²/s, the
/// dissipation that WCSPH's artificial viscosity carries on this case, `ν = α c0 h/(2(d+2))`
/// (Monaghan 2005) with α = 0.01, c0 = 62.6 m/s and h = 0.013 m at dx = 0.01: 1.02e-3.
/// Inviscid (water's 1e-6 acts as none at this resolution), DFSPH's surge front ran
/// further from Martin & Moyce than WCSPH's (docs/dfsph.md, "The dam-break front").
pub const DFSPH_PHYSICS: &str = "viscosity = 1e-3";

/// [`DFSPH`] at the peer's tolerances: SPlisHSPlasH 2.19's own 2-D dam-break scene
/// (`DamBreakModel_2D.json`, the scene of the comparison in docs/dfsph.md) stops its density
/// solve at a mean compression of 0.1 % (`maxError = 0.1`, in per cent) and its
/// divergence-free solve at 0.1 % (`maxErrorV`); [`Dfsph`](crate::sim::dfsph::Dfsph)'s
/// defaults are 0.01 % and 0.1 %. The row `dfsph_peer_tolerance` compares the two codes at
/// the same accuracy.
pub const DFSPH_PEER_TOLERANCE: &str = dfsph_dam_break!(
    "{ spectral_radius = 0.98, density_tolerance = 1e-3, divergence_tolerance = 1e-3 }"
);

const WCSPH: &str = r#"
kernel = "wendland_c2"
h_factor = 1.3
density = "continuity"
density_diffusion = { molteni_colagrossi2009 = { delta = 0.1 } }
eos = { tait = { gamma = 7 } }
pressure = "monaghan1992"
viscosity = { monaghan1992 = { alpha = 0.01 } }
boundary = "adami2012"
integrator = "symplectic"
time_step = { cfl = { courant = 0.2 } }
"#;

const REPORT: &str = r#"
kernel = "poly6"
h_factor = 3.2
density = "summation"
eos = { linear = { k = 2e-3 } }
pressure = { clavet2005 = { k_near = 1e-10 } }
viscosity = { clavet2005 = { sigma = 4e-3, beta = 0.0 } }
boundary = { liu2003 = { d = 100.0 } }
integrator = "forward_euler"
time_step = { fixed = { dt = 1e-4 } }
"#;

fn method(text: &str) -> Method {
    toml::from_str(text).expect("built-in benchmark method parses")
}

fn dam_break(n_fluid: usize) -> Scene {
    // Column 1 m x 2 m: n = 2 / dx^2.
    let dx = (2.0 / n_fluid as f64).sqrt();
    toml::from_str(&format!("kind = \"dam_break\"\nspacing = {dx}")).expect("scene parses")
}

/// The 3-D dam break: the 2-D tank extruded over a periodic breadth `b` (0.5 m, 1.5 m below
/// 1e4 fluid particles so that it holds three neighbour radii), the column spanning it:
/// n = 2 b / dx^3. Periodic, the tank has the 2-D walls (floor and two sides) at every plane
/// and no end walls, so its walls per fluid particle are the 2-D tank's at the same spacing.
fn dam_break_3d(n_fluid: usize) -> Scene {
    let b = if n_fluid < 10_000 { 1.5 } else { 0.5 };
    let dx = (2.0 * b / n_fluid as f64).cbrt();
    toml::from_str(&format!(
        "kind = \"dam_break\"\ndim = 3\nbreadth = {b}\nends = \"periodic\"\nspacing = {dx}"
    ))
    .expect("scene parses")
}

/// Resident set size of this process (MB), from /proc (0 where unavailable).
fn rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmRSS:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<f64>().ok())
        })
        .map_or(0.0, |kb| kb / 1024.0)
}

/// The CPU model, from /proc/cpuinfo.
pub fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}

/// Times `steps` steps of a scene in `D` dimensions with the particle state in `R` after
/// `warm` warm-up steps, optionally recording.
fn time_steps<const D: usize, R: Compiled>(
    name: &str,
    scene: &Scene,
    m: &Method,
    threads: usize,
    warm: u64,
    steps: u64,
    record: Option<&Path>,
) -> Row {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    pool.install(|| {
        let rss_before = rss_mb();
        let mut s = setup::build_in::<D, R>(scene, m, &Physics::default(), &Limits::default(), 1);
        let sink = record.map(|path| {
            rr::RerunSink::create(
                "sphlab/bench",
                "bench",
                &rr::Target::File(path.to_path_buf()),
                "",
                &[rr::KindStyle {
                    name: "water".into(),
                    class_id: 0,
                    color: [40, 120, 230, 255],
                }],
                &["kinetic_energy"],
                rr::Colouring::Kind,
                D,
            )
            .expect("recording opens")
        });
        let mut frame: Vec<[f32; D]> = Vec::new();
        // Steps `n` steps; false when a blow-up ended them early (the rate is still per step
        // taken).
        let mut run = |s: &mut setup::Setup<D, R>, n: u64| -> bool {
            for _ in 0..n {
                if s.sim.advance().is_err() {
                    return false;
                }
                if let Some(sink) = &sink {
                    if s.sim.step.is_multiple_of(50) {
                        let p = &s.sim.particles;
                        frame.clear();
                        frame.extend(
                            (0..p.len())
                                .filter(|&i| p.kind[i].is_fluid())
                                .map(|i| p.pos[i].0.map(|c| c.f64() as f32)),
                        );
                        let kinds = [rr::FrameKind {
                            positions: &frame,
                            values: None,
                        }];
                        let _ = sink.log_frame(s.sim.step, s.sim.time, &kinds, 0.005, (0.0, 1.0));
                    }
                }
            }
            true
        };
        // After a blow-up in the warm-up the first lap still times its one step (as a whole
        // case timed in one piece did).
        run(&mut s, warm);
        let mut going = true;
        let (t0, step0) = (s.sim.time, s.sim.step);
        let (mut wall, mut rates) = (0.0, Vec::new());
        for lap in 0..LAPS {
            if !going {
                break;
            }
            let (first, start) = (s.sim.step, Instant::now());
            going = run(&mut s, steps * (lap + 1) / LAPS - steps * lap / LAPS);
            let lap_wall = start.elapsed().as_secs_f64();
            wall += lap_wall;
            let lap_steps = s.sim.step - first;
            if lap_steps > 0 {
                rates.push(s.n_fluid as f64 * lap_steps as f64 / lap_wall.max(1e-12));
            }
        }
        if let Some(sink) = sink {
            let _ = sink.close();
        }
        let taken = s.sim.step - step0;
        let added = (rss_mb() - rss_before).max(0.0) * 1024.0 * 1024.0;
        let w = &s.sim.work;
        let lists = w.list.heap_bytes();
        let real = std::mem::size_of::<R>();
        let buffers = real * (w.near.len() + w.scratch.len() + w.vol.len() + w.p_rho2.len())
            + 4 * w.neighbours.len();
        let all = s.sim.particles.heap_bytes() + w.grid.heap_bytes() + lists + buffers;
        let per = |b: usize| b as f64 / s.sim.particles.len() as f64;
        Row {
            method: name.into(),
            dim: D,
            bytes_per_particle: Some(added / s.sim.particles.len() as f64),
            n_particles: s.sim.particles.len(),
            n_fluid: s.n_fluid,
            threads,
            steps: taken,
            wall_s: wall,
            mean_neighbours: s.sim.mean_neighbours(),
            rss_mb: rss_mb(),
            recording: record.is_some(),
            sim_seconds_per_hour: (s.sim.time - t0) / wall.max(1e-12) * 3600.0,
            case: "scaling",
            front_rms_error: None,
            stokes: None,
            memory: Some(Accounted {
                accounted: per(all),
                lists: per(lists),
            }),
            laps: Laps::of(rates),
        }
    })
}

/// The standard dam break at `spacing` with the method `definition` (labelled `label`) and
/// the physics `physics` (a `[physics]` table's keys, empty for the defaults) on 2 threads,
/// from rest to `end` s: the whole run is timed (the surge front is measured every 20 steps,
/// outside the timing).
fn standard(label: &str, definition: &str, physics: &str, spacing: f64, end: f64) -> Row {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("thread pool");
    pool.install(|| {
        let scene: Scene = toml::from_str(&format!("kind = \"dam_break\"\nspacing = {spacing}"))
            .expect("scene parses");
        let physics: Physics = toml::from_str(physics).expect("built-in benchmark physics parses");
        let mut s = setup::build::<2>(&scene, &method(definition), &physics, &Limits::default(), 1);
        let a = scene.length();
        let g = physics.gravity[1].abs();
        let mut front = Vec::new();
        let mut wall = 0.0;
        let mut failed = false;
        while s.sim.time < end {
            if s.sim.step.is_multiple_of(20) {
                let d = crate::diagnostics::measure(&s.sim, &s.probe);
                front.extend(d.front.map(|x| (d.time * (2.0 * g / a).sqrt(), x / a)));
            }
            let start = Instant::now();
            failed = s.sim.advance().is_err();
            wall += start.elapsed().as_secs_f64();
            if failed {
                break;
            }
        }
        let reference = reference::points(reference::MARTIN_MOYCE_FRONT, "T", "Z");
        Row {
            method: label.into(),
            dim: 2,
            bytes_per_particle: None,
            n_particles: s.sim.particles.len(),
            n_fluid: s.n_fluid,
            threads: 2,
            steps: s.sim.step,
            wall_s: wall,
            mean_neighbours: s.sim.mean_neighbours(),
            rss_mb: rss_mb(),
            recording: false,
            // A run that blew up has no figure to compare: both are left out (0 and empty).
            sim_seconds_per_hour: if failed {
                0.0
            } else {
                s.sim.time / wall.max(1e-12) * 3600.0
            },
            case: "standard",
            front_rms_error: rms_relative_error(&front, &reference, 3.0, 0.0).filter(|_| !failed),
            stokes: None,
            memory: None,
            laps: None,
        }
    })
}

/// The van Keken 1a box at `per_height` particles per height with the creeping-flow
/// integrator on 2 threads: 10 steps after the first solve.
fn stokes(per_height: usize) -> Row {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("thread pool");
    pool.install(|| {
        let spacing = 1.0 / per_height as f64;
        let scene: Scene = toml::from_str(&format!("kind = \"van_keken\"\nspacing = {spacing}"))
            .expect("scene parses");
        let m = method(
            "integrator = \"stokes\"\nh_factor = 2.0\n\
             time_step = { cfl = { courant = 0.2, max_dt = 2.0 } }",
        );
        let physics: Physics =
            toml::from_str("gravity = [0.0, -10.0]\nrest_density = 1000.0\nviscosity = 0.1")
                .expect("physics parses");
        let mut s = setup::build::<2>(&scene, &m, &physics, &Limits::default(), 1);
        let vrms0 = crate::diagnostics::measure(&s.sim, &s.probe).vrms;
        let steps = 10;
        let (mut solver_s, mut iterations, mut wall) = (0.0, 0.0, 0.0);
        let mut taken: u32 = 0;
        for _ in 0..steps {
            let start = Instant::now();
            let failed = s.sim.advance().is_err();
            wall += start.elapsed().as_secs_f64();
            if failed {
                break;
            }
            taken += 1;
            let st = s.sim.stokes.as_ref().expect("the stokes integrator").stats;
            solver_s += st.assemble_s + st.factor_s + st.solve_s;
            iterations += f64::from(st.iterations);
        }
        let st = s.sim.stokes.as_ref().expect("the stokes integrator").stats;
        let per = |x: f64| x / f64::from(taken.max(1));
        Row {
            method: "stokes".into(),
            dim: 2,
            bytes_per_particle: None,
            n_particles: s.sim.particles.len(),
            n_fluid: s.n_fluid,
            threads: 2,
            steps: u64::from(taken),
            wall_s: wall,
            mean_neighbours: s.sim.mean_neighbours(),
            rss_mb: rss_mb(),
            recording: false,
            sim_seconds_per_hour: s.sim.time / wall.max(1e-12) * 3600.0,
            case: "stokes",
            front_rms_error: None,
            stokes: Some(StokesCost {
                seconds_per_step: per(solver_s),
                iterations_per_step: per(iterations),
                unknowns: st.unknowns,
                nonzeros: st.nonzeros,
                vrms0_error: vrms0 / VRMS_LINEAR - 1.0,
            }),
            memory: None,
            laps: None,
        }
    })
}

/// One density summation over all fluid particles with the all-pairs search against the
/// cell grid (sort included), repeated `reps` times.
fn search_pair(n_fluid: usize, reps: u64) -> [Row; 2] {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("thread pool");
    pool.install(|| {
        let m = method(WCSPH);
        let mut s = setup::build::<2>(
            &dam_break(n_fluid),
            &m,
            &Physics::default(),
            &Limits::default(),
            1,
        );
        let radius = s.sim.support();
        let domain = s.sim.domain;
        let n = s.sim.particles.len();
        let start = Instant::now();
        let mut sink = 0usize;
        for _ in 0..reps {
            let lists = all_pairs(&s.sim.particles.pos, &domain, radius);
            sink += lists.iter().map(Vec::len).sum::<usize>();
        }
        let brute = start.elapsed().as_secs_f64();
        let start = Instant::now();
        let mut grid = crate::sim::neighbours::CellGrid::new(&domain, radius);
        let mut found = 0usize;
        for _ in 0..reps {
            grid.sort(&mut s.sim.particles);
            let pos = &s.sim.particles.pos;
            for i in 0..n {
                grid.for_each_neighbour(pos, i, |_, _, _| found += 1);
            }
        }
        let cells = start.elapsed().as_secs_f64();
        assert_eq!(sink, found, "cell grid and all-pairs found the same pairs");
        let nb = found as f64 / (reps as f64 * n as f64) - 1.0;
        let row = |name: &str, wall: f64| Row {
            method: name.into(),
            dim: 2,
            bytes_per_particle: None,
            n_particles: n,
            n_fluid: s.n_fluid,
            threads: 1,
            steps: reps,
            wall_s: wall,
            mean_neighbours: nb,
            rss_mb: rss_mb(),
            recording: false,
            sim_seconds_per_hour: 0.0,
            case: "search",
            front_rms_error: None,
            stokes: None,
            memory: None,
            laps: None,
        };
        [row("all_pairs", brute), row("cell_grid", cells)]
    })
}

/// The cases, as the `case` column and `sphlab bench --case` name them.
pub const CASES: [&str; 6] = [
    "scaling",
    "scaling_3d",
    "search",
    "recording",
    "standard",
    "stokes",
];

/// Runs the benchmark's `cases` (all of them when empty) and writes `out` (CSV with a `#`
/// header comment naming the machine). Returns the rows.
pub fn run(out: &Path, quick: bool, cases: &[String]) -> std::io::Result<Vec<Row>> {
    let wanted = |case: &str| cases.is_empty() || cases.iter().any(|c| c == case);
    let sizes: &[usize] = if quick {
        &[1_000, 10_000]
    } else {
        &[1_000, 10_000, 100_000, 1_000_000]
    };
    // Aim for about 2e7 particle-steps per case (2e6 quick), at least 5 steps.
    let budget = if quick { 2e6 } else { 2e7 };
    let steps_for = |n: usize| ((budget / n as f64) as u64).clamp(5, 2000);
    let mut rows = Vec::new();
    for &n in sizes.iter().filter(|_| wanted("scaling")) {
        for threads in [1, 2] {
            for (name, text) in [("wcsph", WCSPH), ("wcsph_f32", WCSPH), ("report", REPORT)] {
                let steps = steps_for(n);
                let (scene, mut m) = (dam_break(n), method(text));
                rows.push(if name == "wcsph_f32" {
                    m.precision = Precision::F32;
                    time_steps::<2, f32>(name, &scene, &m, threads, 10, steps, None)
                } else {
                    time_steps::<2, f64>(name, &scene, &m, threads, 10, steps, None)
                });
                eprintln!("bench: {name} n={n} threads={threads} done");
            }
        }
    }
    // 3-D: WCSPH on the dam break over a periodic breadth, side by side with the 2-D
    // rows above (the report's method is calibrated in 2-D only).
    let sizes_3d: &[usize] = if quick {
        &[1_000, 10_000]
    } else {
        &[10_000, 100_000, 1_000_000]
    };
    for &n in sizes_3d.iter().filter(|_| wanted("scaling_3d")) {
        for threads in [1, 2] {
            let mut row = time_steps::<3, f64>(
                "wcsph",
                &dam_break_3d(n),
                &method(WCSPH),
                threads,
                10,
                steps_for(n),
                None,
            );
            row.case = "scaling_3d";
            rows.push(row);
            eprintln!("bench: wcsph 3-D n={n} threads={threads} done");
        }
    }
    if wanted("search") {
        let small = if quick { 1_000 } else { 2_000 };
        rows.extend(search_pair(small, if quick { 2 } else { 5 }));
    }
    if wanted("recording") {
        let rec_n = if quick { 10_000 } else { 100_000 };
        let tmp = std::env::temp_dir().join(format!("sphlab-bench-{}.rrd", std::process::id()));
        let steps = steps_for(rec_n).max(100);
        // Off and on twice, alternating, so a change in the machine's load shows as a
        // difference between the two pairs rather than as recording overhead.
        for record in [None, Some(tmp.as_path()), None, Some(tmp.as_path())] {
            let mut row = time_steps::<2, f64>(
                "wcsph",
                &dam_break(rec_n),
                &method(WCSPH),
                2,
                10,
                steps,
                record,
            );
            row.case = "recording";
            rows.push(row);
        }
        let _ = std::fs::remove_file(&tmp);
    }
    if wanted("standard") {
        let spacing = if quick { 0.04 } else { 0.01 };
        rows.push(standard("wcsph", WCSPH, "", spacing, 0.3));
        rows.push(standard("dfsph", DFSPH, DFSPH_PHYSICS, spacing, 0.3));
        rows.push(standard(
            "dfsph_peer_tolerance",
            DFSPH_PEER_TOLERANCE,
            DFSPH_PHYSICS,
            spacing,
            0.3,
        ));
        eprintln!("bench: standard dam break done");
    }
    let per_height: &[usize] = if quick { &[20, 30] } else { &[20, 40, 60, 80] };
    for &n in per_height.iter().filter(|_| wanted("stokes")) {
        rows.push(stokes(n));
        eprintln!("bench: stokes {n} per height done");
    }
    write(out, &rows)?;
    Ok(rows)
}

fn write(out: &Path, rows: &[Row]) -> std::io::Result<()> {
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let mut f = std::fs::File::create(out)?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    writeln!(
        f,
        "# sphlab bench: {} cores, {}; dam break (column 1 m x 2 m, tank 4 m; 3-D: 0.5 m broad, periodic across the breadth); stokes: van Keken 1a",
        cores,
        cpu_model()
    )?;
    let mut w = csv::Writer::from_writer(f);
    w.write_record(COLUMNS.iter().map(|c| c.name))?;
    for r in rows {
        w.write_record(crate::output::csv::row(COLUMNS, r))?;
    }
    w.flush()
}

/// A short table of the rows for the terminal.
pub fn table(rows: &[Row]) -> String {
    let mut s = format!(
        "{:<10} {:>9} {:>7} {:>6} {:>14} {:>14} {:>10} {:>8}\n",
        "method", "n_fluid", "threads", "rec", "p-steps/s", "best lap", "ns/p-step", "sim s/h"
    );
    for r in rows {
        let ps = r.rate();
        let best = r.laps.map_or("-".into(), |l| format!("{:.3e}", l.best));
        s += &format!(
            "{:<10} {:>9} {:>7} {:>6} {:>14.3e} {:>14} {:>10.1} {:>8.1}\n",
            r.method,
            r.n_fluid,
            r.threads,
            r.recording,
            ps,
            best,
            1e9 / ps,
            r.sim_seconds_per_hour
        );
    }
    s
}
