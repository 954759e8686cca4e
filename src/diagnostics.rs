//! Diagnostics measured at each output step. Scene-specific ones (interface, surge front,
//! hydrostatic pressure) are `None` where the scene has no such thing, and are then not
//! computed at all.
//!
//! Definitions (fluid particles only; SI units):
//! - `mean_density`: mean ρ (kg/m^2 in 2-D).
//! - `max_density_error`, `mean_density_error`: max and mean of `|ρ_i/ρ0_i - 1|` with ρ0_i
//!   the rest density of the particle's fluid.
//! - `kinetic_energy`: `Σ m v^2 / 2` (J/m in 2-D); `potential_energy`: `-Σ m g·x` with x
//!   measured from the origin (the tank's bottom-left corner).
//! - `internal_energy`: `Σ m e(ρ)`, the compression energy of the equation of state
//!   ([`EquationOfState::internal_energy`](crate::sim::eos::EquationOfState::internal_energy));
//!   kinetic + potential + internal is what a conservative scheme keeps constant.
//! - `leaked_fraction`: the fraction of fluid particles outside the container (through a
//!   wall or out of the domain).
//! - `momentum_x`, `momentum_y`: `Σ m v`.
//! - `interface_height`: the light fluid's upper boundary, found in vertical columns of width
//!   `bin`: in each column the highest light particle; the mean over columns.
//!   `interface_max`: the highest of those (the tip of the tallest diapir or bubble).
//!   `spike_height`: the lowest heavy particle over all columns (the Rayleigh-Taylor spike).
//!   `overturn`: the mixing measure, the fraction of particles on the wrong side of the
//!   initial mean interface height (light above or heavy below); 0 when layered as at the
//!   start, about 1 when fully overturned.
//! - `front`: surge front, the largest x of the fluid inside the tank (m); `column_height`:
//!   the residual column, the highest fluid particle within `2 dx` of the left wall
//!   (`x < 2 dx`, m). Particles that left the tank (through a wall, or thrown over it) are
//!   not counted.
//! - `pressure_rms_error`: RMS of `(p - ρ0 g (H - y)) / (ρ0 g H)` over the fluid;
//!   `bottom_pressure_error`: relative error of the mean pressure of the particles in the
//!   lowest `2 dx` against `ρ0 g (H - ȳ)` at their mean height ȳ; `density_rms_error`: RMS
//!   of `(ρ - ρ_h(y)) / ρ0` with `ρ_h` the equation of state's density at the hydrostatic
//!   pressure `ρ0 g (H - y)`.
//! - `vrms`: root-mean-square speed over the fluid area, `sqrt(Σ V |v|^2 / Σ V)` with
//!   `V = m/ρ` (van Keken et al. 1997).
//! - creeping flow only (`integrator = "stokes"`): `solver_iterations` (pressure iterations,
//!   one pair of triangular solves each), `solver_seconds` (assembly, factorisation and solves of the
//!   step), `divergence_error` (`rms(∇·v - ∇·(τ∇p)) h / |v|_max` after the last
//!   iteration),
//!   `solver_unknowns`, `solver_nonzeros` (lower triangle of the matrix), `symbolic_reused`
//!   (1 when the step reused the symbolic factorisation).
//! - DFSPH only (`integrator = "dfsph"`), the step's solves: `density_iterations` and
//!   `divergence_iterations` (Jacobi iterations of the constant-density and divergence-free
//!   solves), `density_solve_error` (mean predicted compression `max(ρ*/ρ0 - 1, 0)` left by
//!   the density solve), `divergence_solve_error` (mean compression over one step
//!   `max(dt Dρ/Dt / ρ0, 0)` left by the divergence solve), `viscosity_iterations`
//!   (conjugate-gradient iterations of the implicit viscosity, empty without it). With DFSPH
//!   the density is the solver's, `ρ0 max(Σ_j V_j W_ij, 1)` (see [`crate::sim::dfsph`]), and
//!   the hydrostatic density reference is `ρ0`.
//! - down-building only (`scene.kind = "downbuilding"`), in vertical columns of width `bin`
//!   (one spacing) across the box: `surface_height`, the mean over columns of the highest
//!   fluid particle plus half a spacing; `surface_diapirs`, the number of exposures, runs of
//!   neighbouring columns whose highest particle is salt (a diapir that reaches the
//!   surface; Fernandez & Kaus 2015); `diapir_spacing`, the mean distance between the
//!   centres of neighbouring exposures (empty with fewer than two); `buried_fraction`, the
//!   fraction of the salt particles below the highest sediment particle of their column (1
//!   when a continuous cover buries all the salt).

use crate::scene::Probe;
use crate::sim::step::Simulation;

/// One row of diagnostics.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Diagnostics {
    /// Step number.
    pub step: u64,
    /// Simulated time (s).
    pub time: f64,
    /// Last time step (s).
    pub dt: f64,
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
}

impl Diagnostics {
    /// The numeric value of column `name` (`None` when empty or not numeric).
    pub fn get(&self, name: &str) -> Option<f64> {
        Some(match name {
            "step" => self.step as f64,
            "time" => self.time,
            "dt" => self.dt,
            "mean_density" => self.mean_density,
            "max_density_error" => self.max_density_error,
            "mean_density_error" => self.mean_density_error,
            "kinetic_energy" => self.kinetic_energy,
            "potential_energy" => self.potential_energy,
            "momentum_x" => self.momentum_x,
            "momentum_y" => self.momentum_y,
            "max_speed" => self.max_speed,
            "mean_neighbours" => self.mean_neighbours,
            "interface_height" => return self.interface_height,
            "interface_max" => return self.interface_max,
            "spike_height" => return self.spike_height,
            "overturn" => return self.overturn,
            "front" => return self.front,
            "column_height" => return self.column_height,
            "pressure_rms_error" => return self.pressure_rms_error,
            "bottom_pressure_error" => return self.bottom_pressure_error,
            "internal_energy" => self.internal_energy,
            "leaked_fraction" => self.leaked_fraction,
            "density_rms_error" => return self.density_rms_error,
            "vrms" => self.vrms,
            "solver_iterations" => self.solver?.iterations as f64,
            "solver_seconds" => {
                let s = self.solver?;
                s.assemble_s + s.factor_s + s.solve_s
            }
            "divergence_error" => self.solver?.divergence,
            "solver_unknowns" => self.solver?.unknowns as f64,
            "solver_nonzeros" => self.solver?.nonzeros as f64,
            "symbolic_reused" => f64::from(u8::from(self.solver?.symbolic_reused)),
            "density_iterations" => f64::from(self.dfsph?.density_iterations),
            "divergence_iterations" => f64::from(self.dfsph?.divergence_iterations),
            "density_solve_error" => self.dfsph?.density_error,
            "divergence_solve_error" => self.dfsph?.divergence_error,
            "viscosity_iterations" => f64::from(self.dfsph?.viscosity_iterations?),
            "surface_diapirs" => return self.surface_diapirs,
            "diapir_spacing" => return self.diapir_spacing,
            "buried_fraction" => return self.buried_fraction,
            "surface_height" => return self.surface_height,
            _ => return None,
        })
    }
}

/// Measures the state of `sim`.
pub fn measure(sim: &Simulation<2>, probe: &Probe) -> Diagnostics {
    let p = &sim.particles;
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
        d.leaked_fraction = sim.monitor.leaked(p) as f64 / n as f64;
    }
    d.max_speed = v2max.sqrt();
    match *probe {
        Probe::None => {}
        Probe::Interface { y0, bin, width, .. } => interface(sim, y0, bin, width, &mut d),
        Probe::Surface { y0, bin, width, .. } => {
            interface(sim, y0, bin, width, &mut d);
            surface(sim, bin, width, &mut d);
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
                    let rho_h = if sim.dfsph.is_some() {
                        rest[0]
                    } else {
                        sim.params.eos.density(reference, rest[0])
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

fn interface(sim: &Simulation<2>, y0: f64, bin: f64, width: f64, d: &mut Diagnostics) {
    let p = &sim.particles;
    let x0 = sim.domain.lo[0].max(0.0);
    let nbins = ((width / bin).ceil() as usize).max(1);
    let mut top = vec![f64::NEG_INFINITY; nbins];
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
            let b = (((x[0] - x0) / bin).floor().max(0.0) as usize).min(nbins - 1);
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
}

fn surface(sim: &Simulation<2>, bin: f64, width: f64, d: &mut Diagnostics) {
    let p = &sim.particles;
    let nbins = ((width / bin).round() as usize).max(1);
    let column = |x: f64| (((x / bin).floor().max(0.0)) as usize).min(nbins - 1);
    // Per column: the highest particle and its type, and the highest sediment particle.
    let mut top = vec![(f64::NEG_INFINITY, 0usize); nbins];
    let mut cover = vec![f64::NEG_INFINITY; nbins];
    for i in 0..p.len() {
        let k = p.kind[i];
        if !k.is_fluid() {
            continue;
        }
        let (c, y) = (column(p.pos[i][0]), p.pos[i][1]);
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
    let mut centres = Vec::new();
    let mut start = None;
    let salt_on_top = top.iter().map(|t| t.0.is_finite() && t.1 == 0);
    for (c, exposed) in salt_on_top.chain(std::iter::once(false)).enumerate() {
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
    let (mut salt, mut buried) = (0usize, 0usize);
    for i in 0..p.len() {
        if p.kind[i].is_fluid() && p.kind[i].index() == 0 {
            salt += 1;
            if p.pos[i][1] < cover[column(p.pos[i][0])] {
                buried += 1;
            }
        }
    }
    if salt > 0 {
        d.buried_fraction = Some(buried as f64 / salt as f64);
    }
}
