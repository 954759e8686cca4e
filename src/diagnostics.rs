//! Diagnostics measured at each output step. Scene-specific ones (interface, surge front,
//! hydrostatic pressure) are `None` where the scene has no such thing, and are then not
//! computed at all.
//!
//! Every column of `diagnostics.csv` is declared once, in [`COLUMNS`]: its name, unit,
//! definition and how its value is read from a [`Diagnostics`] row. The writer, the
//! documentation (`docs/experiment-format.md`, the README) and the analysis (through
//! `columns.csv`) all take the columns from there. Adding a column: a field of
//! [`Diagnostics`], its measurement in [`measure`] (or the scene's probe), and one line in
//! [`COLUMNS`]; then regenerate the docs (`SPHLAB_BLESS=1 cargo test --release --test suite
//! contracts`).
//!
//! In 3-D (`scene.dim = 3`) `y` is up as in 2-D, `z` runs across the breadth: the vertical
//! bins and columns are squares of the horizontal `x`-`z` plane, the front is the largest `x`
//! over the breadth, an exposure is a connected patch of columns, and the units carry one
//! more metre (kg/m^3, J, kg m/s); `momentum_z` is not written.

use crate::output::csv::{clock, number, Column};
use crate::scene::{Probe, TaylorGreen};
use crate::sim::kernel::{Kernel, WendlandC2};
use crate::sim::real::Real;
use crate::sim::step::Simulation;
use crate::sim::vector::Vector;

/// One row of diagnostics.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Diagnostics {
    /// Step number.
    pub step: u64,
    /// Simulated time (s).
    pub time: f64,
    /// Last time step (s).
    pub dt: f64,
    /// Wall-clock time since the run's step loop started (s); set by the runner.
    pub wall_time: f64,
    /// Mean fluid density.
    pub mean_density: f64,
    /// Max `|ρ/ρ0 - 1|`.
    pub max_density_error: f64,
    /// Mean `|ρ/ρ0 - 1|`.
    pub mean_density_error: f64,
    /// Kinetic energy.
    pub kinetic_energy: f64,
    /// Potential energy.
    pub potential_energy: f64,
    /// Momentum, x.
    pub momentum_x: f64,
    /// Momentum, y.
    pub momentum_y: f64,
    /// Largest fluid speed (m/s).
    pub max_speed: f64,
    /// Mean neighbour count of fluid particles.
    pub mean_neighbours: f64,
    /// Mean height of the light fluid's upper boundary (m).
    pub interface_height: Option<f64>,
    /// Highest point of the light fluid's upper boundary (m).
    pub interface_max: Option<f64>,
    /// Amplitude of the seeded interface mode, from the light fluid's volume (m).
    pub interface_mode: Option<f64>,
    /// Lowest heavy particle (m).
    pub spike_height: Option<f64>,
    /// Mixing measure (fraction overturned).
    pub overturn: Option<f64>,
    /// Surge front (m).
    pub front: Option<f64>,
    /// Residual column height at the left wall (m).
    pub column_height: Option<f64>,
    /// RMS hydrostatic pressure error.
    pub pressure_rms_error: Option<f64>,
    /// Bottom-pressure relative error.
    pub bottom_pressure_error: Option<f64>,
    /// Compression energy of the fluid.
    pub internal_energy: f64,
    /// Fraction of fluid particles outside the container.
    pub leaked_fraction: f64,
    /// RMS hydrostatic density error.
    pub density_rms_error: Option<f64>,
    /// Root-mean-square speed over the fluid area (m/s).
    pub vrms: f64,
    /// Statistics of the creeping-flow solve of the step.
    pub solver: Option<crate::sim::stokes::SolveStats>,
    /// Statistics of the DFSPH solves of the step.
    pub dfsph: Option<crate::sim::dfsph::Stats>,
    /// Salt exposures at the surface (down-building).
    pub surface_diapirs: Option<f64>,
    /// Mean distance between neighbouring exposures (m).
    pub diapir_spacing: Option<f64>,
    /// Fraction of the salt with sediment above it.
    pub buried_fraction: Option<f64>,
    /// Mean height of the fluid's top surface (m).
    pub surface_height: Option<f64>,
    /// Relative L2 error of the velocity against the analytical Taylor-Green field.
    pub velocity_l2_error: Option<f64>,
    /// Surge front per lattice plane across the breadth, the median over the planes (m).
    pub front_median: Option<f64>,
    /// Top of the light fluid on the bubble's axis, where its colour field is one half (m).
    pub bubble_axis: Option<f64>,
    /// Bottom of the heavy fluid on the spike's axis, where its colour field is one half (m).
    pub spike_axis: Option<f64>,
}

impl Diagnostics {
    /// The numeric value of column `name` (`None` when empty or not a column).
    pub fn get(&self, name: &str) -> Option<f64> {
        crate::output::csv::find(COLUMNS, name)?.number(self)
    }
}

/// The columns of `diagnostics.csv`, in order: the contract (names and order never change;
/// new columns are added). Measured over fluid particles only; ρ0_i is the rest density of
/// particle i's fluid; scene-specific columns are empty for other scenes.
pub const COLUMNS: &[Column<Diagnostics>] = &[
    number("step", "", "step number", |d| Some(d.step as f64)),
    number("time", "s", "simulated time", |d| Some(d.time)),
    number("dt", "s", "the last step size (0 at step 0)", |d| {
        Some(d.dt)
    }),
    clock(number(
        "wall_time",
        "s",
        "wall-clock time since the run's step loop started",
        |d| Some(d.wall_time),
    )),
    number(
        "mean_density",
        "kg/m²",
        "mean ρ (2-D: mass per area)",
        |d| Some(d.mean_density),
    ),
    number(
        "max_density_error",
        "relative",
        "max of `|ρ_i/ρ0_i - 1|`",
        |d| Some(d.max_density_error),
    ),
    number(
        "mean_density_error",
        "relative",
        "mean of `|ρ_i/ρ0_i - 1|`",
        |d| Some(d.mean_density_error),
    ),
    number("kinetic_energy", "J/m", "`Σ m v^2 / 2`", |d| {
        Some(d.kinetic_energy)
    }),
    number(
        "potential_energy",
        "J/m",
        "`-Σ m g·x`, `x` from the origin (the tank's bottom-left corner)",
        |d| Some(d.potential_energy),
    ),
    number("momentum_x", "kg/s", "`Σ m v_x`", |d| Some(d.momentum_x)),
    number("momentum_y", "kg/s", "`Σ m v_y`", |d| Some(d.momentum_y)),
    number("max_speed", "m/s", "largest fluid speed", |d| {
        Some(d.max_speed)
    }),
    number(
        "mean_neighbours",
        "count",
        "mean count of SPH neighbours within the interaction radius, self excluded \
         (Lennard-Jones wall particles not counted)",
        |d| Some(d.mean_neighbours),
    ),
    number(
        "interface_height",
        "m",
        "layered, rayleigh_taylor, downbuilding: in vertical bins of width \
         `max(2 dx, width/200)` (squares of the floor in 3-D), the highest light particle; \
         the mean over the bins that hold one",
        |d| d.interface_height,
    ),
    number(
        "interface_max",
        "m",
        "the highest of those (the tip of the tallest diapir or bubble)",
        |d| d.interface_max,
    ),
    number(
        "spike_height",
        "m",
        "the lowest heavy particle (the Rayleigh-Taylor spike)",
        |d| d.spike_height,
    ),
    number(
        "overturn",
        "fraction",
        "fraction of fluid particles on the wrong side of the initial mean interface height \
         `y0` (light above, heavy below): 0 as layered, about 1 fully overturned",
        |d| d.overturn,
    ),
    number(
        "front",
        "m",
        "dam_break: largest `x` of the fluid inside the tank (surge front; in 3-D over the \
         tank's breadth); particles that left the tank are not counted",
        |d| d.front,
    ),
    number(
        "column_height",
        "m",
        "dam_break: highest fluid particle with `x < 2 dx` (residual column at the left \
         wall)",
        |d| d.column_height,
    ),
    number(
        "pressure_rms_error",
        "relative",
        "hydrostatic: RMS over the fluid of `(p - ρ0 g (H - y)) / (ρ0 g H)`",
        |d| d.pressure_rms_error,
    ),
    number(
        "bottom_pressure_error",
        "relative",
        "hydrostatic: `|p̄ - ρ0 g (H - ȳ)| / (ρ0 g (H - ȳ))` for the particles with \
         `y < 2 dx`, with `p̄`, `ȳ` their mean pressure and height",
        |d| d.bottom_pressure_error,
    ),
    number(
        "internal_energy",
        "J/m",
        "`Σ m e(ρ)`, the equation of state's compression energy `e = ∫ p/ρ^2 dρ` from ρ0 \
         (zero at rest density); kinetic + potential + internal is the total a conservative \
         scheme keeps",
        |d| Some(d.internal_energy),
    ),
    number(
        "leaked_fraction",
        "fraction",
        "fraction of fluid particles outside the container (through a wall or out of the \
         domain)",
        |d| Some(d.leaked_fraction),
    ),
    number(
        "density_rms_error",
        "relative",
        "hydrostatic: RMS over the fluid of `(ρ - ρ_h(y)) / ρ0`, `ρ_h` the equation of \
         state's density at `ρ0 g (H - y)` (dfsph: `ρ0`)",
        |d| d.density_rms_error,
    ),
    number(
        "vrms",
        "m/s",
        "RMS speed over the fluid area, `sqrt(Σ V |v|^2 / Σ V)`, `V = m/ρ` (van Keken et al. \
         1997)",
        |d| Some(d.vrms),
    ),
    number(
        "solver_iterations",
        "count",
        "stokes: pressure iterations of the step (one pair of triangular solves each)",
        |d| Some(f64::from(d.solver?.iterations)),
    ),
    clock(number(
        "solver_seconds",
        "s",
        "stokes: wall time of assembly, factorisation and solves of the step",
        |d| d.solver.map(|s| s.assemble_s + s.factor_s + s.solve_s),
    )),
    number(
        "divergence_error",
        "relative",
        "stokes: `rms(∇·v - ∇·(τ∇p)) h / |v|_max` after the last iteration",
        |d| Some(d.solver?.divergence),
    ),
    number(
        "solver_unknowns",
        "count",
        "stokes: velocity unknowns",
        |d| Some(d.solver?.unknowns as f64),
    ),
    number(
        "solver_nonzeros",
        "count",
        "stokes: stored entries of the matrix's lower triangle",
        |d| Some(d.solver?.nonzeros as f64),
    ),
    number(
        "symbolic_reused",
        "",
        "stokes: 1 when the step reused the symbolic factorisation",
        |d| Some(f64::from(u8::from(d.solver?.symbolic_reused))),
    ),
    number(
        "surface_height",
        "m",
        "downbuilding: mean over columns one spacing wide of the highest fluid particle, plus \
         half a spacing",
        |d| d.surface_height,
    ),
    number(
        "surface_diapirs",
        "count",
        "downbuilding: exposures, runs of neighbouring columns whose highest particle is salt \
         (a diapir that reaches the surface; Fernandez & Kaus 2015; in 3-D connected patches \
         of such columns)",
        |d| d.surface_diapirs,
    ),
    number(
        "diapir_spacing",
        "m",
        "downbuilding: mean distance between the centres of neighbouring exposures (in 3-D \
         from each exposure's centre to its nearest other; empty with fewer than two)",
        |d| d.diapir_spacing,
    ),
    number(
        "buried_fraction",
        "fraction",
        "downbuilding: fraction of the salt particles below the highest sediment particle of \
         their column (1 when a continuous cover buries all the salt)",
        |d| d.buried_fraction,
    ),
    number(
        "velocity_l2_error",
        "relative",
        "taylor_green: `sqrt(Σ V |v - v_a|² / Σ V |v_a|²)`, `V = m/ρ`, against the analytical \
         field `v_a = U e^(-2νk²t) (-cos kx sin ky, sin kx cos ky)`, `k = 2π/L` (Taylor & \
         Green 1937)",
        |d| d.velocity_l2_error,
    ),
    number(
        "density_iterations",
        "count",
        "dfsph: iterations of the step's constant-density solve",
        |d| Some(f64::from(d.dfsph?.density_iterations)),
    ),
    number(
        "divergence_iterations",
        "count",
        "dfsph: iterations of the step's divergence-free solve",
        |d| Some(f64::from(d.dfsph?.divergence_iterations)),
    ),
    number(
        "density_solve_error",
        "relative",
        "dfsph: mean over the fluid of the predicted compression `max(ρ*_i/ρ0_i - 1, 0)` \
         left by the constant-density solve (Bender & Koschier 2017)",
        |d| Some(d.dfsph?.density_error),
    ),
    number(
        "divergence_solve_error",
        "relative",
        "dfsph: mean over the fluid of the compression over one step `max(dt Dρ_i/Dt / ρ0_i, \
         0)` left by the divergence-free solve",
        |d| Some(d.dfsph?.divergence_error),
    ),
    number(
        "viscosity_iterations",
        "count",
        "dfsph: conjugate-gradient iterations of the implicit viscosity (empty without it)",
        |d| Some(f64::from(d.dfsph?.viscosity_iterations?)),
    ),
    number(
        "interface_mode",
        "m",
        "layered, rayleigh_taylor, van_keken: the amplitude `a` of the seeded mode \
         `η = a φ`, `φ = cos(k_x x)` (times `cos(k_z z)` in 3-D with `modes_z`), of the light \
         fluid's upper boundary, from its volume: `a = Σ_light V_i φ(x_i) / ∫ φ² dA`, \
         `V_i = m_i/ρ0_i`, the integral over the floor (`W/2`; `W B/2` or `W B/4` in 3-D); \
         the light layer's flat part and motion at other wavelengths do not enter, so the \
         linear theory's amplitude is compared with no tip noise",
        |d| d.interface_mode,
    ),
    number(
        "front_median",
        "m",
        "dam_break: the median over the breadth's lattice planes (`z` rounded to whole \
         spacings from the lowest fluid `z`) of each plane's largest `x` of the fluid inside \
         the tank: the surge's leading edge along the tank, which one particle of one plane \
         does not lead; in 2-D (one plane) the `front`",
        |d| d.front_median,
    ),
    number(
        "bubble_axis",
        "m",
        "rayleigh_taylor, layered, van_keken (a seeded mode): on the bubble's axis, the \
         vertical line through the mode's crest `x = 0` (at `z = 0` in 3-D), the highest \
         height where the heavy fluid's colour field `c(y) = Σ_j V_j c_j w_j / Σ_j V_j w_j` \
         is one half, `c_j` 1 for the heavy fluid and 0 for the light, `V_j = m_j/ρ0_j`, \
         `w_j` Wendland C2 of support `2 dx` (zero beyond), the top of the \
         highest sample with `c < 1/2` (samples every `dx/4`, crossing interpolated \
         linearly): the interface position He et al. (1999) track, the contour of the \
         phase field's mid value on the axis, where `interface_max` is the highest light \
         particle",
        |d| d.bubble_axis,
    ),
    number(
        "spike_axis",
        "m",
        "the same on the spike's axis, the line through the mode's trough `x = π/k_x`: \
         the lowest height where the colour field is one half, the bottom of the lowest \
         sample with `c > 1/2` (where `spike_height` is the lowest heavy particle)",
        |d| d.spike_axis,
    ),
];

/// The median over the lattice planes across the breadth (axis 2; plane `round((z - z_min)
/// / dx)`, `z_min` the lowest fluid `z`) of each plane's largest `x` of the fluid inside the
/// tank; the mean of the two middle planes' for an even count. Zero without fluid.
fn median_plane_front<const D: usize, R: Real>(sim: &Simulation<D, R>, dx: f64) -> f64 {
    let p = sim.state_f64();
    let inside = |i: usize| p.kind[i].is_fluid() && sim.monitor.inside(p.pos[i]);
    let z_min = (0..p.len())
        .filter(|&i| inside(i))
        .map(|i| p.pos[i][D - 1])
        .fold(f64::INFINITY, f64::min);
    if !z_min.is_finite() {
        return 0.0;
    }
    let mut fronts: Vec<f64> = Vec::new();
    for i in (0..p.len()).filter(|&i| inside(i)) {
        let plane = ((p.pos[i][D - 1] - z_min) / dx).round() as usize;
        if fronts.len() <= plane {
            fronts.resize(plane + 1, f64::NEG_INFINITY);
        }
        fronts[plane] = fronts[plane].max(p.pos[i][0]);
    }
    fronts.retain(|x| x.is_finite());
    fronts.sort_by(f64::total_cmp);
    let n = fronts.len();
    if n % 2 == 1 {
        fronts[n / 2]
    } else {
        0.5 * (fronts[n / 2 - 1] + fronts[n / 2])
    }
}

/// Measures the state of `sim`.
pub fn measure<const D: usize, R: Real>(sim: &Simulation<D, R>, probe: &Probe) -> Diagnostics {
    let p = sim.state_f64();
    let rest = &sim.params.rest_density;
    let g = sim.params.gravity;
    let mut d = Diagnostics {
        step: sim.step,
        time: sim.time,
        dt: sim.dt,
        mean_neighbours: sim.mean_neighbours(),
        ..Default::default()
    };
    let mut n = 0usize;
    let mut rho_sum = 0.0;
    let mut err_sum = 0.0;
    let mut v2max = 0.0f64;
    let (mut vol, mut vol_v2) = (0.0, 0.0);
    for i in 0..p.len() {
        if !p.kind[i].is_fluid() {
            continue;
        }
        n += 1;
        let m = p.mass[i];
        let v = p.vel[i];
        rho_sum += p.rho[i];
        let rho0 = rest[p.kind[i].index()];
        let err = (p.rho[i] / rho0 - 1.0).abs();
        d.internal_energy += m * sim.params.eos.internal_energy(p.rho[i], rho0);
        err_sum += err;
        d.max_density_error = d.max_density_error.max(err);
        d.kinetic_energy += 0.5 * m * v.norm2();
        d.potential_energy -= m * g.dot(p.pos[i]);
        d.momentum_x += m * v[0];
        d.momentum_y += m * v[1];
        v2max = v2max.max(v.norm2());
        let vi = m / p.rho[i];
        vol += vi;
        vol_v2 += vi * v.norm2();
    }
    if vol > 0.0 {
        d.vrms = (vol_v2 / vol).sqrt();
    }
    d.solver = sim.stokes.as_ref().map(|s| s.stats);
    d.dfsph = sim.dfsph.as_ref().map(|s| s.stats);
    if n > 0 {
        d.mean_density = rho_sum / n as f64;
        d.mean_density_error = err_sum / n as f64;
        d.leaked_fraction = sim.monitor.leaked(&*p) as f64 / n as f64;
    }
    d.max_speed = v2max.sqrt();
    match *probe {
        Probe::None => {}
        Probe::Interface {
            y0,
            bin,
            width,
            breadth,
            mode,
            top,
        } => {
            interface(sim, y0, bin, [width, breadth], mode, &mut d);
            if mode[0] != 0.0 {
                axes(sim, mode[0], top, &mut d);
            }
        }
        Probe::Surface {
            y0,
            bin,
            width,
            breadth,
            ..
        } => {
            interface(sim, y0, bin, [width, breadth], [0.0; 2], &mut d);
            surface(sim, bin, [width, breadth], &mut d);
        }
        Probe::DamBreak { .. } => {
            let dx = sim.params.spacing;
            let (mut front, mut column) = (0.0f64, 0.0f64);
            for i in 0..p.len() {
                if p.kind[i].is_fluid() && sim.monitor.inside(p.pos[i]) {
                    front = front.max(p.pos[i][0]);
                    if p.pos[i][0] < 2.0 * dx {
                        column = column.max(p.pos[i][1]);
                    }
                }
            }
            d.front = Some(front);
            d.column_height = Some(column);
            d.front_median = Some(if D == 3 {
                median_plane_front(sim, dx)
            } else {
                front
            });
        }
        Probe::TaylorGreen { length, velocity } => {
            let nu = sim.params.viscosity[0];
            let (mut err, mut norm) = (0.0, 0.0);
            for i in 0..p.len() {
                if p.kind[i].is_fluid() {
                    let exact = TaylorGreen::velocity_at(length, velocity, nu, p.pos[i], sim.time);
                    let vi = p.mass[i] / p.rho[i];
                    err += vi * (p.vel[i] - exact).norm2();
                    norm += vi * exact.norm2();
                }
            }
            d.velocity_l2_error = (norm > 0.0).then(|| (err / norm).sqrt());
        }
        Probe::Hydrostatic { depth } => {
            let dx = sim.params.spacing;
            let scale = rest[0] * g.norm() * depth;
            let (mut sq, mut sq_rho, mut nb, mut pb, mut yb) = (0.0, 0.0, 0usize, 0.0, 0.0);
            for i in 0..p.len() {
                if p.kind[i].is_fluid() {
                    let y = p.pos[i][1];
                    let reference = rest[0] * g.norm() * (depth - y);
                    sq += ((p.p[i] - reference) / scale).powi(2);
                    // DFSPH is incompressible: its hydrostatic density is the rest density.
                    let rho_h = match sim.dfsph {
                        Some(_) => rest[0],
                        None => sim.params.eos.density(reference, rest[0]),
                    };
                    sq_rho += ((p.rho[i] - rho_h) / rest[0]).powi(2);
                    if y < 2.0 * dx {
                        nb += 1;
                        pb += p.p[i];
                        yb += y;
                    }
                }
            }
            d.pressure_rms_error = Some((sq / n.max(1) as f64).sqrt());
            d.density_rms_error = Some((sq_rho / n.max(1) as f64).sqrt());
            if nb > 0 {
                let (pb, yb) = (pb / nb as f64, yb / nb as f64);
                let reference = rest[0] * g.norm() * (depth - yb);
                d.bottom_pressure_error = Some(((pb - reference) / reference).abs());
            }
        }
    }
    d
}

/// Columns of width `bin` over the floor `[x0, x0 + width]` (in 3-D times
/// `[z0, z0 + breadth]`), numbered `x` fastest.
struct Columns {
    origin: [f64; 2],
    bin: f64,
    n: [usize; 2],
}

impl Columns {
    /// `count` columns over each extent (`extent.len()` is 1 in 2-D, 2 in 3-D).
    fn new(origin: [f64; 2], bin: f64, extent: &[f64], count: impl Fn(f64) -> usize) -> Self {
        let n = std::array::from_fn(|a| extent.get(a).map_or(1, |&e| count(e).max(1)));
        Columns { origin, bin, n }
    }

    fn len(&self) -> usize {
        self.n[0] * self.n[1]
    }

    /// The column holding `x` (edge columns hold whatever lies beyond them).
    fn of<const D: usize>(&self, x: Vector<D>) -> usize {
        let along = |a: usize, v: f64| {
            (((v - self.origin[a]) / self.bin).floor().max(0.0) as usize).min(self.n[a] - 1)
        };
        let c = along(0, x[0]);
        if D == 3 {
            c + self.n[0] * along(1, x[D - 1])
        } else {
            c
        }
    }
}

/// The horizontal extents of a probe: the width, and in 3-D the breadth.
fn extents<const D: usize>([width, breadth]: [f64; 2]) -> Vec<f64> {
    if D == 3 {
        vec![width, breadth]
    } else {
        vec![width]
    }
}

fn interface<const D: usize, R: Real>(
    sim: &Simulation<D, R>,
    y0: f64,
    bin: f64,
    floor: [f64; 2],
    [kx, kz]: [f64; 2],
    d: &mut Diagnostics,
) {
    let kz = if D == 3 { kz } else { 0.0 };
    let phi = |x: Vector<D>| (kx * x[0]).cos() * if kz != 0.0 { (kz * x[2]).cos() } else { 1.0 };
    let floor = extents::<D>(floor);
    let norm = floor.iter().product::<f64>() / if kz != 0.0 { 4.0 } else { 2.0 };
    let mut moment = 0.0;
    let p = sim.state_f64();
    let origin = [sim.domain.lo[0].max(0.0), sim.domain.lo[D - 1].max(0.0)];
    let columns = Columns::new(origin, bin, &floor, |e| (e / bin).ceil() as usize);
    let mut top = vec![f64::NEG_INFINITY; columns.len()];
    let mut spike = f64::INFINITY;
    let (mut wrong, mut n) = (0usize, 0usize);
    for i in 0..p.len() {
        let k = p.kind[i];
        if !k.is_fluid() {
            continue;
        }
        n += 1;
        let x = p.pos[i];
        if k.index() == 0 {
            moment += p.mass[i] / sim.params.rest_density[0] * phi(x);
            let b = columns.of(x);
            top[b] = top[b].max(x[1]);
            if x[1] > y0 {
                wrong += 1;
            }
        } else {
            spike = spike.min(x[1]);
            if x[1] < y0 {
                wrong += 1;
            }
        }
    }
    let filled: Vec<f64> = top.into_iter().filter(|t| t.is_finite()).collect();
    if !filled.is_empty() {
        d.interface_height = Some(filled.iter().sum::<f64>() / filled.len() as f64);
        d.interface_max = Some(filled.iter().cloned().fold(f64::MIN, f64::max));
    }
    if spike.is_finite() {
        d.spike_height = Some(spike);
    }
    d.overturn = Some(wrong as f64 / n.max(1) as f64);
    if kx != 0.0 {
        d.interface_mode = Some(moment / norm);
    }
}

/// Radius of the colour field's kernel, in spacings.
const COLOUR_RADIUS: f64 = 2.0;
/// Samples of the colour field per spacing along an axis.
const COLOUR_SAMPLES: f64 = 4.0;

/// The heavy fluid's colour field on the vertical line through `axis` (its height
/// ignored), sampled every `dx / COLOUR_SAMPLES` from the floor of the domain (or 0) to
/// `top`: `(y, c)` at each sample with fluid within the kernel's radius, in order of height.
fn colour_profile<const D: usize, R: Real>(
    sim: &Simulation<D, R>,
    axis: Vector<D>,
    top: f64,
) -> Vec<(f64, f64)> {
    let p = sim.state_f64();
    let dx = sim.params.spacing;
    let (radius, step) = (COLOUR_RADIUS * dx, dx / COLOUR_SAMPLES);
    // Support `2h = radius`; its normalisation cancels in the ratio.
    let kernel = WendlandC2::new::<D>(0.5 * radius);
    let floor = sim.domain.lo[1].max(0.0);
    let n = ((top - floor) / step).ceil() as usize + 1;
    let (mut num, mut den) = (vec![0.0; n], vec![0.0; n]);
    for i in 0..p.len() {
        let k = p.kind[i];
        if !k.is_fluid() {
            continue;
        }
        let x = p.pos[i];
        let mut foot = axis;
        foot[1] = x[1];
        let across = sim.domain.delta(x, foot).norm2();
        if across >= radius * radius {
            continue;
        }
        let reach = (radius * radius - across).sqrt();
        let first = (((x[1] - reach - floor) / step).ceil().max(0.0)) as usize;
        let last = ((((x[1] + reach - floor) / step).floor().max(0.0)) as usize).min(n - 1);
        let volume = p.mass[i] / sim.params.rest_density[k.index()];
        let colour = if k.index() == 0 { 0.0 } else { 1.0 };
        for s in first..=last {
            let dy = floor + s as f64 * step - x[1];
            let w = volume * Kernel::<D>::w(&kernel, (across + dy * dy).sqrt());
            num[s] += w * colour;
            den[s] += w;
        }
    }
    (0..n)
        .filter(|&s| den[s] > 0.0)
        .map(|s| (floor + s as f64 * step, num[s] / den[s]))
        .collect()
}

/// The height between two samples `a`, `b` where the colour is one half (linear).
fn half_way((ya, ca): (f64, f64), (yb, cb): (f64, f64)) -> f64 {
    ya + (0.5 - ca) / (cb - ca) * (yb - ya)
}

/// `bubble_axis` and `spike_axis`: where the colour field is one half on the lines through
/// the crest (`x = 0`) and the trough (`x = π/k_x`) of the seeded mode, at `z = 0` in 3-D.
fn axes<const D: usize, R: Real>(sim: &Simulation<D, R>, kx: f64, top: f64, d: &mut Diagnostics) {
    let mut crest = sim.domain.lo;
    for a in 0..D {
        crest[a] = crest[a].max(0.0);
    }
    let mut trough = crest;
    trough[0] += std::f64::consts::PI / kx;
    let bubble = colour_profile(sim, crest, top);
    // The highest sample of light fluid, and the crossing to the heavy sample above it.
    d.bubble_axis = bubble
        .iter()
        .rposition(|&(_, c)| c < 0.5)
        .map(|k| match bubble.get(k + 1) {
            Some(&above) => half_way(bubble[k], above),
            None => bubble[k].0,
        });
    let spike = colour_profile(sim, trough, top);
    // The lowest sample of heavy fluid, and the crossing to the light sample below it.
    d.spike_axis = spike
        .iter()
        .position(|&(_, c)| c > 0.5)
        .map(|k| match k.checked_sub(1) {
            Some(below) => half_way(spike[below], spike[k]),
            None => spike[k].0,
        });
}

fn surface<const D: usize, R: Real>(
    sim: &Simulation<D, R>,
    bin: f64,
    floor: [f64; 2],
    d: &mut Diagnostics,
) {
    let p = sim.state_f64();
    let columns = Columns::new([0.0, 0.0], bin, &extents::<D>(floor), |e| {
        (e / bin).round() as usize
    });
    let nx = columns.n[0];
    // Per column: the highest particle and its type, and the highest sediment particle.
    let mut top = vec![(f64::NEG_INFINITY, 0usize); columns.len()];
    let mut cover = vec![f64::NEG_INFINITY; columns.len()];
    for i in 0..p.len() {
        let k = p.kind[i];
        if !k.is_fluid() {
            continue;
        }
        let (c, y) = (columns.of(p.pos[i]), p.pos[i][1]);
        if y > top[c].0 {
            top[c] = (y, k.index());
        }
        if k.index() != 0 {
            cover[c] = cover[c].max(y);
        }
    }
    let filled: Vec<f64> = top.iter().map(|t| t.0).filter(|y| y.is_finite()).collect();
    if !filled.is_empty() {
        let half = 0.5 * sim.params.spacing;
        d.surface_height = Some(filled.iter().sum::<f64>() / filled.len() as f64 + half);
    }
    // Exposures: runs of neighbouring columns whose highest particle is salt; in 3-D,
    // connected patches of such columns (sharing a side).
    let exposed: Vec<bool> = top.iter().map(|t| t.0.is_finite() && t.1 == 0).collect();
    if D == 3 {
        let centres = patches(&exposed, nx, bin);
        d.surface_diapirs = Some(centres.len() as f64);
        d.diapir_spacing = mean_nearest_distance(&centres);
    } else {
        let mut centres = Vec::new();
        let mut start = None;
        for (c, exposed) in exposed.iter().copied().chain([false]).enumerate() {
            match (exposed, start) {
                (true, None) => start = Some(c),
                (false, Some(s)) => {
                    centres.push(0.5 * (s + c) as f64 * bin);
                    start = None;
                }
                _ => {}
            }
        }
        d.surface_diapirs = Some(centres.len() as f64);
        if centres.len() >= 2 {
            d.diapir_spacing =
                Some((centres[centres.len() - 1] - centres[0]) / (centres.len() - 1) as f64);
        }
    }
    let (mut salt, mut buried) = (0usize, 0usize);
    for i in 0..p.len() {
        if p.kind[i].is_fluid() && p.kind[i].index() == 0 {
            salt += 1;
            if p.pos[i][1] < cover[columns.of(p.pos[i])] {
                buried += 1;
            }
        }
    }
    if salt > 0 {
        d.buried_fraction = Some(buried as f64 / salt as f64);
    }
}

/// The centres `(x, z)` of the connected patches of `true` cells (sharing a side) of a grid
/// `nx` cells wide, numbered `x` fastest, with cells `bin` square.
fn patches(cells: &[bool], nx: usize, bin: f64) -> Vec<[f64; 2]> {
    let nz = cells.len() / nx.max(1);
    let mut seen = vec![false; cells.len()];
    let mut centres = Vec::new();
    for start in 0..cells.len() {
        if !cells[start] || seen[start] {
            continue;
        }
        seen[start] = true;
        let (mut stack, mut sum, mut count) = (vec![start], [0.0, 0.0], 0usize);
        while let Some(c) = stack.pop() {
            let (i, k) = (c % nx, c / nx);
            sum[0] += (i as f64 + 0.5) * bin;
            sum[1] += (k as f64 + 0.5) * bin;
            count += 1;
            let next = [
                (i > 0).then(|| c - 1),
                (i + 1 < nx).then_some(c + 1),
                (k > 0).then(|| c - nx),
                (k + 1 < nz).then_some(c + nx),
            ];
            for n in next.into_iter().flatten() {
                if cells[n] && !seen[n] {
                    seen[n] = true;
                    stack.push(n);
                }
            }
        }
        centres.push([sum[0] / count as f64, sum[1] / count as f64]);
    }
    centres
}

/// The mean distance from each point to its nearest other point; `None` with fewer than two.
fn mean_nearest_distance(points: &[[f64; 2]]) -> Option<f64> {
    if points.len() < 2 {
        return None;
    }
    let total: f64 = points
        .iter()
        .enumerate()
        .map(|(a, p)| {
            points
                .iter()
                .enumerate()
                .filter(|&(b, _)| b != a)
                .map(|(_, q)| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt())
                .fold(f64::INFINITY, f64::min)
        })
        .sum();
    Some(total / points.len() as f64)
}
