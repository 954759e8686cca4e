//! Checks of what a run will build, made before any run starts or any folder is created
//! (`sphlab check`, `list` and `run` all make them). The definition checks each key's range;
//! these check the numbers that follow from the keys together, and the built scene:
//!
//! 1. Derived numbers: the spacing, smoothing length, kernel support, sound speed, particle
//!    mass, pressure scale, squared density, hydrostatic pressure and largest time step must
//!    be finite and positive (a spacing of 1e308 makes the support infinite, and with it the
//!    number of wall layers).
//! 2. Size, estimated before anything is allocated: fluid particles `A / dx²` (A the fluid
//!    area, or `n_particles`; in 3-D the volume over `dx³`), wall particles
//!    `layers (2 (W + H) / dx + 8 layers)` (W, H the container, `layers = ceil(support / dx)`;
//!    in 3-D the layers over the six faces of the W x H x B box, its edges and corners) and
//!    grid cells of one support radius over the container with its wall layers and headroom. Particles and cells are indexed by 32-bit
//!    integers, and the estimated memory (see [`bytes_per_particle`]) must fit in this
//!    machine's physical memory.
//! 3. Steps: the fewest steps the run can take, `end_time / dt_max` (`dt_max` the fixed step,
//!    or the CFL bound `courant h / c0` with the viscous and `max_dt` bounds), at most
//!    [`MAX_STEPS`] unless forced (`--force`); with `--quick`, `run.quick_steps` caps it.
//! 4. The built scene: at least one fluid particle, at least one kernel support radius
//!    across every length its diagnostics measure (the fluid's width and height, the column
//!    of a dam break, each layer of a two-fluid scene, the salt layer of down-building, the
//!    depth of a hydrostatic tank), and the exact grid within the limits of 2.
//!
//! A refusal names one key: of the numbers a failing quantity is made of, the one farthest
//! from 1 in order of magnitude ([`blame`]); a length far smaller than the container before
//! the spacing.

use super::definition::RunConfig;
use crate::scene::{Built, Probe};
use crate::setup;
use crate::sim::eos::EquationOfState;
use crate::sim::method::{Boundary, Eos, Integrator, TimeStep, Viscosity};
use crate::sim::stokes;

/// Most steps a run may take without `--force`: ten million, a hundred times the most any
/// shipped definition needs (at least 1.1e5 steps, `sphlab check`'s estimate).
pub const MAX_STEPS: u64 = 10_000_000;

/// Most particles, and most grid cells, of a run: both are indexed by `u32`.
pub const MAX_COUNT: f64 = u32::MAX as f64;

/// Physical memory assumed where `/proc/meminfo` cannot be read (bytes): 16 GiB.
const ASSUMED_MEMORY: f64 = 16.0 * GIB;

const GIB: f64 = 1024.0 * 1024.0 * 1024.0;

/// How the runs will be run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Checks {
    /// Allow more than [`MAX_STEPS`] steps (`sphlab run --force`).
    pub force: bool,
    /// Runs stop after `run.quick_steps` steps (`--quick`).
    pub quick: bool,
}

/// What a run builds, counted on the built scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Size {
    /// Fluid particles.
    pub n_fluid: usize,
    /// Fluid and wall particles.
    pub n_particles: usize,
    /// Cells of the neighbour grid.
    pub cells: u64,
    /// The fewest steps the run can take (with `--quick`, at most `run.quick_steps`).
    pub min_steps: u64,
}

/// A refused run: the key at fault and why.
#[derive(Clone, Debug, PartialEq)]
pub struct Refusal {
    /// The key to change.
    pub key: String,
    /// What is wrong, with the numbers.
    pub message: String,
}

fn refuse(key: &str, message: String) -> Refusal {
    Refusal {
        key: key.to_string(),
        message,
    }
}

/// Estimated memory of a run per particle (bytes): 400 for the explicit methods (the
/// particle arrays twice, for the sort, and the step's buffers; measured: 319, the growth of
/// the peak resident size of a quick box run from 1.0e5 to 4.1e5 particles); the
/// creeping-flow solver adds 500 per neighbour within its search radius (neighbour lists,
/// matrix and preconditioner blocks), with `pi (radius / dx)^2` neighbours (measured the
/// same way on `van_keken`: 15 kB a particle at 31 neighbours, 38 kB at 113, i.e. 490 and
/// 330 per neighbour).
pub fn bytes_per_particle(cfg: &RunConfig, radius: f64, dx: f64) -> f64 {
    let base = 400.0;
    if cfg.method.integrator != Integrator::Stokes {
        return base;
    }
    let r = radius / dx;
    let neighbours = match cfg.scene.dim() {
        3 => 4.0 / 3.0 * std::f64::consts::PI * r.powi(3),
        _ => std::f64::consts::PI * r.powi(2),
    };
    base + 500.0 * neighbours
}

/// This machine's physical memory (bytes), from `MemTotal` in `/proc/meminfo`.
fn physical_memory() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024.0)
}

/// A number and the key it comes from, for [`blame`].
type Factor = (String, f64);

fn factor(key: &str, value: f64) -> Factor {
    (key.to_string(), value)
}

/// Checks the run of `cfg` (already validated key by key) and returns its size.
pub fn check(cfg: &RunConfig, checks: &Checks) -> Result<Size, Refusal> {
    let (scene, method, physics) = (&cfg.scene, &cfg.method, &cfg.physics);
    let fields = toml::Value::try_from(scene).ok();
    let field = |k: &str| fields.as_ref().and_then(|t| t.get(k)).cloned();
    // The scene key holding the length `v`, if one does.
    let length = |v: f64| -> Option<Factor> {
        let table = fields.as_ref()?.as_table()?;
        table.iter().find_map(|(k, x)| {
            let x = x.as_float()?;
            let same = v != 0.0 && (x - v).abs() <= 1e-12 * v.abs();
            (k != "spacing" && same).then(|| (format!("scene.{k}"), v))
        })
    };
    let sizing = if field("spacing").is_some() {
        "scene.spacing"
    } else {
        "scene.n_particles"
    };

    // 1. Derived numbers, each with the factors it is made of. The spacing is given, or
    // follows from the fluid region and the particle count as `sqrt(A / n)`.
    let dx = scene.spacing();
    let dim = scene.dim() as i32;
    // The fluid's cross-section (m^2) and its volume (m^3 in 3-D; the area in 2-D).
    let area = scene.kind().fluid_area();
    let volume = scene.fluid_volume();
    let fluid_height = scene.fluid_height();
    let fluid_width = area / fluid_height;
    let given = field("n_particles")
        .and_then(|v| v.as_integer())
        .unwrap_or(0) as f64;
    let dx_factors: Vec<Factor> = if field("spacing").is_some() {
        vec![factor(sizing, dx)]
    } else {
        let count = (volume / dx.powi(dim)).max(given);
        [fluid_width, fluid_height]
            .into_iter()
            .filter_map(length)
            .chain([factor(sizing, count.powf(1.0 / f64::from(dim)))])
            .collect()
    };
    let h = method.h.unwrap_or(method.h_factor * dx);
    // `h_factors`: what sets h over dx; `h_all`: everything h is made of.
    let h_factors = match method.h {
        Some(h) => vec![factor("method.h", h)],
        None => vec![factor("method.h_factor", method.h_factor)],
    };
    let h_all = match method.h {
        Some(_) => h_factors.clone(),
        None => [&h_factors[..], &dx_factors].concat(),
    };
    let support = method.kernel.support_factor() * h;
    let c0 = setup::sound_speed(scene, physics);
    let g = physics.gravity.iter().map(|x| x * x).sum::<f64>().sqrt();
    let c0_factors = match physics.sound_speed {
        Some(c) => vec![factor("physics.sound_speed", c)],
        None => vec![
            factor("physics.sound_speed_factor", physics.sound_speed_factor),
            factor("physics.gravity", g),
        ],
    };
    let eos = EquationOfState::new(&method.eos, c0);
    let k = eos_k(eos);
    let k_factors = match method.eos {
        Eos::Linear { k: Some(k) } => vec![factor("method.eos.linear.k", k)],
        Eos::Tait { k: Some(k), .. } => vec![factor("method.eos.tait.k", k)],
        _ => c0_factors.clone(),
    };
    let ratio = field("density_ratio")
        .and_then(|v| v.as_float())
        .unwrap_or(1.0)
        .max(1.0);
    let rho0 = physics.rest_density;
    let size = scene.container_size();
    let (width, height) = (size[0], size[1]);
    // The breadth along `z`, in 3-D only.
    let breadth = size.get(2).copied();
    // A container side that is no key of its own (the sloped bed's rise) is the scene's.
    let container: Vec<Factor> = size
        .iter()
        .copied()
        .map(|v| length(v).unwrap_or_else(|| factor("scene", v)))
        .collect();
    let densities = [
        factor("physics.rest_density", rho0),
        factor("scene.density_ratio", ratio),
    ];
    let derived = [
        ("the particle spacing dx", dx, dx_factors.clone()),
        ("the smoothing length h", h, h_all.clone()),
        ("the kernel support radius", support, h_all.clone()),
        ("the sound speed c0", c0, c0_factors),
        (
            "the particle mass rho0 dx^dim",
            rho0 * dx.powi(dim),
            [&[factor("physics.rest_density", rho0)][..], &dx_factors].concat(),
        ),
        (
            "the pressure scale k rho0",
            k * rho0 * ratio,
            [&k_factors[..], &densities].concat(),
        ),
        (
            "the squared density rho^2 of the pressure force",
            (rho0 * ratio).powi(2),
            densities.to_vec(),
        ),
        (
            "the hydrostatic pressure rho0 g H",
            (rho0 * ratio * g * height).max(f64::MIN_POSITIVE),
            [&densities[..], &[factor("physics.gravity", g)], &container].concat(),
        ),
    ];
    for (what, v, factors) in derived {
        if !(v.is_finite() && v > 0.0) {
            return Err(refuse(
                blame(&factors),
                format!(
                    "{what} works out to {}, not a finite positive number (spacing {} m, h \
                     {} m, c0 {} m/s): the values are too large or too small for double \
                     precision",
                    num(v),
                    num(dx),
                    num(h),
                    num(c0)
                ),
            ));
        }
    }

    // 2. Size, estimated before allocating.
    let radius = if method.integrator == Integrator::Stokes {
        stokes::Solver::<2>::search_radius(&method.stokes_params(), support)
    } else {
        support
    };
    let layers = match method.boundary {
        Boundary::Liu2003 { .. } => 1.0,
        _ => (support / dx).ceil(),
    };
    let fluid = (volume / dx.powi(dim)).max(given);
    // Wall layers along the perimeter (2-D) or over the faces of the box (3-D), with the
    // corners the layers add.
    let walls = match breadth {
        None => layers * (2.0 * (width + height) / dx + 8.0 * layers),
        Some(b) => {
            let faces = 2.0 * (width * height + width * b + height * b) / (dx * dx);
            let edges = 4.0 * (width + height + b) / dx;
            layers * (faces + 2.0 * layers * edges + 8.0 * layers * layers)
        }
    };
    let thick = (layers + 1.0) * dx;
    let cells = ((width + 2.0 * thick) / radius).ceil().max(1.0)
        * ((1.5 * height + 2.0 * thick) / radius).ceil().max(1.0)
        * breadth.map_or(1.0, |b| ((b + 2.0 * thick) / radius).ceil().max(1.0));
    let memory = physical_memory().unwrap_or(ASSUMED_MEMORY);
    let per_particle = bytes_per_particle(cfg, radius, dx);
    // Fluid particles follow the spacing; wall layers and cells follow the spacing, the
    // support over it and the container; the creeping-flow solver's neighbours, the support
    // and its skin.
    let skin = 1.0 + method.stokes_params().skin;
    let size_factors = if per_particle > 1e5 && method.integrator == Integrator::Stokes {
        [&h_factors[..], &[factor("method.stokes.skin", skin)]].concat()
    } else if fluid >= walls && fluid * per_particle >= 8.0 * cells {
        dx_factors.clone()
    } else {
        [&dx_factors[..], &h_factors, &container].concat()
    };
    let describe = |fluid: f64, walls: f64, cells: f64| {
        format!(
            "{} fluid and {} wall particles at a spacing of {} m, {} grid cells of {} m",
            num(fluid),
            num(walls),
            num(dx),
            num(cells),
            num(radius)
        )
    };
    if !(fluid + walls <= MAX_COUNT && cells <= MAX_COUNT) {
        return Err(refuse(
            blame(&size_factors),
            format!(
                "the scene would hold {}: more than the {MAX_COUNT:.0} a run can index",
                describe(fluid, walls, cells)
            ),
        ));
    }
    let bytes = (fluid + walls) * per_particle + 8.0 * cells;
    if bytes > memory {
        return Err(refuse(
            blame(&size_factors),
            format!(
                "the scene would hold {}, about {} GiB, more than this machine's {} GiB \
                 of memory",
                describe(fluid, walls, cells),
                num(bytes / GIB),
                num(memory / GIB)
            ),
        ));
    }

    // 3. The fewest steps (before building: they need no particles).
    let (dt_max, dt_factors, dt_what) =
        largest_step(cfg, &[&h_all[..], &k_factors].concat(), h, c0, eos);
    if !(dt_max.is_finite() && dt_max > 0.0) {
        return Err(refuse(
            blame(&dt_factors),
            format!(
                "the largest time step works out to {} s ({dt_what})",
                num(dt_max)
            ),
        ));
    }
    let (steps, steps_factors) = match (cfg.run.steps, cfg.end_time()) {
        (Some(s), _) => (s as f64, vec![factor("run.steps", s as f64)]),
        (None, Some(t)) => (
            (t / dt_max).ceil(),
            [&[factor("run.end_time", t)][..], &dt_factors].concat(),
        ),
        (None, None) => (1.0, vec![factor("run.steps", 1.0)]),
    };
    let steps = if checks.quick {
        steps.min(cfg.run.quick_steps as f64)
    } else {
        steps
    };
    if steps > MAX_STEPS as f64 && !checks.force {
        let end = cfg.end_time().map_or(String::new(), |t| {
            format!("run.end_time = {} s in ", num(t))
        });
        return Err(refuse(
            blame(&steps_factors),
            format!(
                "{end}steps of at most {} s ({dt_what}) is at least {} steps, over the limit \
                 of {MAX_STEPS} steps: shorten the run, coarsen the spacing, or pass --force \
                 to run it anyway",
                num(dt_max),
                num(steps)
            ),
        ));
    }

    // 4. The built scene.
    let ctx = setup::context(scene, method, physics, cfg.run.seed);
    let built = match scene.dim() {
        3 => Counted::of(scene.build::<3>(&ctx)),
        _ => Counted::of(scene.build::<2>(&ctx)),
    };
    let (n_fluid, n_particles) = (built.n_fluid, built.n_particles);
    let span = width.max(height);
    // A length far smaller than the container is to blame, else an unusual h (or h over dx),
    // else the spacing.
    let blame_length = |l: f64| match length(l) {
        Some((key, _)) if l < 1e-3 * span => key,
        _ if method.h.is_some() => "method.h".to_string(),
        _ if !(0.1..=10.0).contains(&method.h_factor) => "method.h_factor".to_string(),
        _ => blame(&dx_factors).to_string(),
    };
    if n_fluid == 0 {
        return Err(refuse(
            &blame_length(fluid_width.min(fluid_height)),
            format!(
                "the scene builds no fluid particle: a spacing of {} m does not fit in the \
                 fluid region ({} m x {} m)",
                num(dx),
                num(fluid_width),
                num(fluid_height)
            ),
        ));
    }
    let bdx = built.spacing;
    let mut lengths = vec![
        ("the fluid's width", fluid_width),
        ("the fluid's height", fluid_height),
    ];
    match built.probe {
        Probe::DamBreak { a } => lengths.push(("the column's width", a)),
        Probe::Interface { y0, top, .. } => {
            lengths.push(("the layer below the interface", y0));
            lengths.push(("the layer above the interface", top - y0));
        }
        // The overburden is thin at first and grows with sedimentation.
        Probe::Surface { y0, .. } => lengths.push(("the salt layer", y0)),
        Probe::Hydrostatic { depth } => lengths.push(("the water depth", depth)),
        Probe::None => {}
    }
    for (what, l) in lengths {
        if l < support * (1.0 - 1e-9) {
            let named = length(l).map_or(String::new(), |(k, _)| format!(", {k}"));
            return Err(refuse(
                &blame_length(l),
                format!(
                    "{what} ({} m{named}) holds {:.2} fluid particles across, fewer than the \
                     {:.2} of one kernel support radius ({} m at a spacing of {} m): refine \
                     the spacing or shrink h",
                    num(l),
                    l / bdx,
                    support / bdx,
                    num(support),
                    num(bdx)
                ),
            ));
        }
    }
    let domain = &built.domain;
    let cell = radius * (1.0 + 1e-9);
    let mut cells = 1.0;
    for (axis, &periodic) in built.periodic.iter().enumerate() {
        let n = if periodic {
            (domain[axis] / cell).floor()
        } else {
            (domain[axis] / cell).ceil().max(1.0)
        };
        if periodic && n < 3.0 {
            let (key, what) = match axis {
                2 => ("scene.breadth", "breadth"),
                _ => ("scene.width", "width"),
            };
            return Err(refuse(
                key,
                format!(
                    "the periodic {what} ({} m) holds fewer than three neighbour radii \
                     ({} m): refine the spacing or shrink h",
                    num(domain[axis]),
                    num(radius)
                ),
            ));
        }
        cells *= n;
    }
    let bytes = n_particles as f64 * per_particle + 8.0 * cells;
    if cells > MAX_COUNT || bytes > memory {
        return Err(refuse(
            blame(&size_factors),
            format!(
                "the built scene holds {}, about {} GiB (this machine has {} GiB; at \
                 most {MAX_COUNT:.0} cells)",
                describe(n_fluid as f64, (n_particles - n_fluid) as f64, cells),
                num(bytes / GIB),
                num(memory / GIB)
            ),
        ));
    }
    Ok(Size {
        n_fluid,
        n_particles,
        cells: cells as u64,
        min_steps: steps as u64,
    })
}

/// What step 4 reads of a built scene, in any dimension.
struct Counted {
    n_fluid: usize,
    n_particles: usize,
    spacing: f64,
    probe: Probe,
    /// The domain's extent along each axis (m).
    domain: Vec<f64>,
    /// Whether each axis is periodic.
    periodic: Vec<bool>,
}

impl Counted {
    fn of<const D: usize>(built: Built<D>) -> Counted {
        Counted {
            n_fluid: built.particles.n_fluid(),
            n_particles: built.particles.len(),
            spacing: built.spacing,
            probe: built.probe,
            domain: built.domain.size().0.to_vec(),
            periodic: built.domain.periodic.to_vec(),
        }
    }
}

/// The key among `factors` whose value is farthest from 1 in order of magnitude (a value
/// that is not finite counts as farthest): the likely cause of a product that overflows or
/// underflows, or of a count far too large.
fn blame(factors: &[Factor]) -> &str {
    factors
        .iter()
        .max_by(|a, b| {
            let m = |x: f64| {
                if x.is_finite() && x != 0.0 {
                    x.abs().ln().abs()
                } else {
                    f64::INFINITY
                }
            };
            m(a.1).total_cmp(&m(b.1))
        })
        .map_or("scene", |f| f.0.as_str())
}

/// A number for a message: plain from 1e-3 to 1e6, else in scientific notation.
fn num(x: f64) -> String {
    if x == 0.0 || (1e-3..1e6).contains(&x.abs()) {
        format!("{}", (x * 1e6).round() / 1e6)
    } else {
        format!("{x:.3e}")
    }
}

/// The stiffness `k` of a resolved equation of state (m^2/s^2).
fn eos_k(eos: EquationOfState) -> f64 {
    match eos {
        EquationOfState::Linear { k } | EquationOfState::Tait { k, .. } => k,
    }
}

/// The largest step the method can take (s), the factors it is made of and how it follows:
/// the fixed step; the creeping-flow `max_dt`; or the explicit CFL bound at rest,
/// `courant h / max(sqrt(k), c0)`, with the viscous bound `viscous h^2 / nu` for a physical
/// viscosity and `max_dt`. `made_of`: the factors of h and c.
fn largest_step(
    cfg: &RunConfig,
    made_of: &[Factor],
    h: f64,
    c0: f64,
    eos: EquationOfState,
) -> (f64, Vec<Factor>, String) {
    let m = &cfg.method;
    match m.time_step {
        TimeStep::Fixed { dt } => (
            dt,
            vec![factor("method.time_step.fixed.dt", dt)],
            "the fixed step".into(),
        ),
        TimeStep::Cfl { max_dt, .. } if m.integrator == Integrator::Stokes => {
            let dt = max_dt.unwrap_or(f64::INFINITY);
            (
                dt,
                vec![factor("method.time_step.cfl.max_dt", dt)],
                "the creeping-flow step's max_dt".into(),
            )
        }
        TimeStep::Cfl {
            courant,
            viscous,
            max_dt,
            ..
        } => {
            let c = eos.sound_speed().max(c0);
            let mut dt = courant * h / c;
            let mut factors = [
                &[factor("method.time_step.cfl.courant", courant)][..],
                made_of,
            ]
            .concat();
            let mut what = format!(
                "courant h / c0 = {} x {} m / {} m/s",
                num(courant),
                num(h),
                num(c)
            );
            let nu = cfg.physics.viscosity * cfg.physics.viscosity_ratio.max(1.0);
            let physical = m.viscosity.as_ref().is_some_and(Viscosity::physical);
            if physical && nu > 0.0 && viscous * h * h / nu < dt {
                dt = viscous * h * h / nu;
                what = format!(
                    "the viscous limit {viscous} h^2 / nu, nu = {} m^2/s",
                    num(nu)
                );
                factors = [
                    &[
                        factor("method.time_step.cfl.viscous", viscous),
                        factor("physics.viscosity", nu),
                    ][..],
                    made_of,
                ]
                .concat();
            }
            if let Some(cap) = max_dt.filter(|&cap| cap < dt) {
                dt = cap;
                what = "method.time_step.cfl.max_dt".into();
                factors = vec![factor("method.time_step.cfl.max_dt", cap)];
            }
            (dt, factors, what)
        }
    }
}
