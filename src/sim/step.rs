//! One time step, composed from the method's parts: sort by cell, density, pressure, walls,
//! forces, integration. [`Simulation`] owns the state and every buffer, so a warm step
//! allocates nothing.

use super::dfsph;
use super::domain::{Domain, Mirror, Walls};
use super::eos::EquationOfState;
use super::forces::{boundary, density, pressure, viscosity};
use super::kernel::{Kernel, Linear};
use super::method::{Boundary, Density, Integrator, Method, Pressure, TimeStep, Viscosity};
use super::neighbours::CellGrid;
use super::particles::Particles;
use super::sedimentation::Sedimentation;
use super::stability::{Failure, Limits, Monitor, Reason};
use super::stokes;
use super::vector::Vector;
use rayon::prelude::*;

/// Smallest work unit handed to a rayon worker; results do not depend on it.
const MIN_CHUNK: usize = 256;

/// Numbers resolved from the definition and the scene.
#[derive(Clone, Debug)]
pub struct Params<const D: usize> {
    /// Body force per unit mass, gravity included (m/s^2).
    pub gravity: Vector<D>,
    /// Particle spacing (m).
    pub spacing: f64,
    /// Smoothing length (m).
    pub h: f64,
    /// Reference sound speed (m/s), used by the CFL step, δ-SPH and artificial viscosity.
    pub c0: f64,
    /// Rest density of each fluid kind (kg/m^D); walls use the first.
    pub rest_density: Vec<f64>,
    /// Kinematic viscosity of each fluid kind (m^2/s).
    pub viscosity: Vec<f64>,
    /// The resolved equation of state.
    pub eos: EquationOfState,
    /// The resolved Lennard-Jones wall force, with `liu2003` walls.
    pub lj: Option<boundary::LennardJones>,
    /// Free-slip mirror planes of the scene (used by the creeping-flow integrator).
    pub mirrors: Vec<Mirror>,
    /// Sediment deposited during the run (down-building; creeping flow only).
    pub sedimentation: Option<Sedimentation>,
}

/// A running simulation: state, method, and all work buffers.
pub struct Simulation<const D: usize> {
    /// Particle state (fluid and boundary), in cell order.
    pub particles: Particles<D>,
    /// Resolved numbers.
    pub params: Params<D>,
    /// The method.
    pub method: Method,
    /// The domain.
    pub domain: Domain<D>,
    /// Stability checks run after every step.
    pub monitor: Monitor<D>,
    /// Simulated time (s).
    pub time: f64,
    /// Steps taken.
    pub step: u64,
    /// The last step size (s).
    pub dt: f64,
    grid: CellGrid<D>,
    near: Vec<f64>,
    wall_p: Vec<f64>,
    /// Per-particle `m/ρ` and `p/ρ^2` of the last evaluation.
    vol: Vec<f64>,
    p_rho2: Vec<f64>,
    neighbours: Vec<u32>,
    evaluated: bool,
    has_walls: bool,
    /// The creeping-flow solver, with `integrator = "stokes"`.
    pub stokes: Option<stokes::Solver<D>>,
    solver_error: Option<stokes::SolveError>,
    /// The incompressible solver, with `integrator = "dfsph"`.
    pub dfsph: Option<dfsph::Solver<D>>,
}

/// Most times a creeping-flow midpoint step is redone with a smaller step (see
/// `Simulation::stokes_step`).
const MIDPOINT_RETRIES: usize = 3;

impl<const D: usize> Simulation<D> {
    /// A simulation of `particles` in `domain` with the given method and parameters.
    /// `walls` describes the container for the leak check.
    pub fn new(
        particles: Particles<D>,
        domain: Domain<D>,
        params: Params<D>,
        method: Method,
        walls: Walls<D>,
        monitor_limits: Limits,
    ) -> Self {
        let support = method.kernel.support_factor() * params.h;
        // The creeping-flow solver's viscosities are dynamic: the kinematic ones times the
        // first fluid's rest density.
        let stokes = (method.integrator == Integrator::Stokes).then(|| {
            let mu = params
                .viscosity
                .iter()
                .map(|nu| nu * params.rest_density[0])
                .collect();
            stokes::Solver::new(method.stokes_params(), mu, &walls)
        });
        let radius = match stokes {
            Some(_) => stokes::Solver::<D>::search_radius(&method.stokes_params(), support),
            None => params
                .lj
                .map(|lj| lj.range().max(support))
                .unwrap_or(support),
        };
        let grid = CellGrid::new(&domain, radius);
        let dfsph = (method.integrator == Integrator::Dfsph).then(|| {
            let setup = dfsph::Setup {
                gravity: params.gravity,
                h: params.h,
                spacing: params.spacing,
                domain,
                rest_density: params.rest_density.clone(),
                viscosity: params.viscosity.clone(),
                time_step: method.time_step.clone(),
                explicit_viscosity: matches!(method.viscosity, Some(Viscosity::Morris1997 {})),
                c0: params.c0,
            };
            dfsph::Solver::new(method.dfsph_params(), setup)
        });
        let n = particles.len();
        let has_walls = particles.kind.iter().any(|k| !k.is_fluid());
        let monitor = Monitor::new(
            walls,
            domain,
            monitor_limits,
            params.c0,
            params.rest_density.clone(),
        );
        let mut sim = Simulation {
            particles,
            params,
            method,
            domain,
            monitor,
            time: 0.0,
            step: 0,
            dt: 0.0,
            grid,
            near: vec![0.0; n],
            wall_p: vec![0.0; n],
            vol: vec![0.0; n],
            p_rho2: vec![0.0; n],
            neighbours: vec![0; n],
            evaluated: false,
            has_walls,
            stokes,
            solver_error: None,
            dfsph,
        };
        // Densities, pressures and rates (or the creeping-flow velocity) of the initial state,
        // so step 0 is measured like every other (the relaxation computes its own at its first
        // step).
        let (kind, h) = (sim.method.kernel, sim.params.h);
        match sim.method.integrator {
            Integrator::Clavet2005 => {}
            Integrator::Stokes => crate::with_kernel!(kind, D, h, |k| sim.solve_stokes(k, true)),
            Integrator::Dfsph => {
                if let Some(solver) = sim.dfsph.as_mut() {
                    let (p, grid, eos) = (&mut sim.particles, &mut sim.grid, &sim.params.eos);
                    crate::with_kernel!(kind, D, h, |k| solver.start(k, p, grid, eos));
                }
            }
            _ => crate::with_kernel!(kind, D, h, |k| sim.evaluate(k)),
        }
        sim
    }

    /// Support radius of the kernel (m).
    pub fn support(&self) -> f64 {
        self.method.kernel.support_factor() * self.params.h
    }

    /// Mean number of neighbours (self excluded) of fluid particles at the last evaluation;
    /// with the creeping-flow solver, within the support in its neighbour lists (walls and
    /// mirror images included).
    pub fn mean_neighbours(&self) -> f64 {
        if let Some(solver) = &self.stokes {
            return solver.mean_neighbours(&self.particles, &self.params.mirrors, self.support());
        }
        if let Some(solver) = &self.dfsph {
            return solver.mean_neighbours(&self.particles);
        }
        let (mut s, mut n) = (0u64, 0u64);
        for (k, &c) in self.particles.kind.iter().zip(&self.neighbours) {
            if k.is_fluid() {
                s += c as u64;
                n += 1;
            }
        }
        if n == 0 {
            0.0
        } else {
            s as f64 / n as f64
        }
    }

    /// Advances one step; a failure of the stability monitor is returned, not panicked.
    pub fn advance(&mut self) -> Result<(), Failure> {
        let kind = self.method.kernel;
        let h = self.params.h;
        crate::with_kernel!(kind, D, h, |k| self.advance_with(k));
        self.step += 1;
        if let Some(e) = self.solver_error.take() {
            let what = match e {
                stokes::SolveError::NotPositiveDefinite => {
                    "the Stokes matrix is not positive definite"
                }
            };
            return Err(Failure {
                reason: Reason::SolverFailed { what },
                step: self.step,
                time: self.time,
            });
        }
        if let Some(e) = self.dfsph.as_mut().and_then(|s| s.take_failure()) {
            return Err(Failure {
                reason: e.reason(),
                step: self.step,
                time: self.time,
            });
        }
        self.monitor.check(&self.particles, self.step, self.time)
    }

    /// Solves the creeping-flow velocity at the current positions; a failure is kept for
    /// [`Simulation::advance`] to report.
    fn solve_stokes<K: Kernel<D>>(&mut self, k: K, first: bool) {
        let Some(solver) = self.stokes.as_mut() else {
            return;
        };
        let ctx = stokes::Context {
            gravity: self.params.gravity,
            rest_density: &self.params.rest_density,
            h: self.params.h,
            mirrors: &self.params.mirrors,
            level: self
                .params
                .sedimentation
                .map(|s| (s.level_at(self.time), s.row)),
        };
        if let Err(e) = solver.solve(k, &mut self.particles, &mut self.grid, &ctx, first) {
            self.solver_error = Some(e);
        }
        self.evaluated = true;
    }

    /// One creeping-flow step: move with the velocity solved at the current positions, or
    /// with `midpoint` with the velocity solved half a step on (reflected back across a
    /// free-slip plane or a wall face if a particle crossed it), deposit sediment up to the
    /// new sedimentation level, shift the particles (with `shifting`), then solve at the
    /// new positions.
    ///
    /// The step is sized from the velocity at its start; when the velocity solved at the
    /// midpoint allows less than half of it (the flow sped up more than twice within the
    /// step, as when a particle crosses the sedimentation level and takes its full weight),
    /// the step is redone from its start with the step the midpoint velocity allows, that
    /// velocity predicting the midpoint (at most [`MIDPOINT_RETRIES`] times).
    fn stokes_step<K: Kernel<D>>(&mut self, k: K) {
        let mut dt = self.time_step();
        let mut midpoint: Option<stokes::SolveStats> = None;
        if self.method.stokes_params().midpoint {
            // The start positions ride along in `pos_start` (the solve may reorder).
            let p = &mut self.particles;
            p.pos_start.copy_from_slice(&p.pos);
            for retry in 0..=MIDPOINT_RETRIES {
                self.drift(0.5 * dt, true);
                self.time += 0.5 * dt;
                self.solve_stokes(k, false);
                self.time -= 0.5 * dt;
                if let Some(solver) = self.stokes.as_mut() {
                    if let Some(earlier) = &midpoint {
                        solver.stats.include(earlier);
                    }
                    midpoint = Some(solver.stats);
                }
                let allowed = self.time_step();
                if dt <= 2.0 * allowed || retry == MIDPOINT_RETRIES || self.solver_error.is_some() {
                    break;
                }
                dt = allowed;
            }
            self.drift(dt, true);
        } else {
            self.drift(dt, false);
        }
        self.finish(dt);
        if let Some(s) = self.params.sedimentation.as_mut() {
            s.deposit(&mut self.particles, self.time);
        }
        if let Some(solver) = self.stokes.as_mut() {
            let (p, grid) = (&mut self.particles, &mut self.grid);
            solver.shift(k, p, grid, &self.params.mirrors, self.params.h, dt);
        }
        self.solve_stokes(k, false);
        if let (Some(solver), Some(mid)) = (self.stokes.as_mut(), midpoint) {
            solver.stats.include(&mid);
        }
    }

    /// Moves every fluid particle by `v dt` from its position (or, `from_start`, from
    /// `pos_start`), back across a mirror plane or wall face it crossed.
    fn drift(&mut self, dt: f64, from_start: bool) {
        let domain = self.domain;
        let p = &mut self.particles;
        for i in 0..p.len() {
            if p.kind[i].is_fluid() {
                let x0 = if from_start { p.pos_start[i] } else { p.pos[i] };
                let mut x = x0 + p.vel[i] * dt;
                for m in &self.params.mirrors {
                    if (x[m.axis] - m.at) * (x0[m.axis] - m.at) < 0.0 {
                        x = m.reflect(x);
                    }
                }
                if let Some(solver) = &self.stokes {
                    x = solver.confine(x);
                }
                p.pos[i] = domain.wrap(x);
            }
        }
    }

    fn advance_with<K: Kernel<D>>(&mut self, k: K) {
        match self.method.integrator {
            Integrator::ForwardEuler | Integrator::SymplecticEuler => {
                self.evaluate(k);
                let dt = self.time_step();
                let continuity = self.continuity();
                // Forward Euler moves with the old velocity, symplectic Euler with the new.
                let semi_implicit = self.method.integrator == Integrator::SymplecticEuler;
                let domain = self.domain;
                let p = &mut self.particles;
                for i in 0..p.len() {
                    if continuity {
                        p.rho[i] += p.drho[i] * dt;
                    }
                    if p.kind[i].is_fluid() {
                        let old = p.vel[i];
                        p.vel[i] += p.acc[i] * dt;
                        let v = if semi_implicit { p.vel[i] } else { old };
                        p.pos[i] = domain.wrap(p.pos[i] + v * dt);
                    }
                }
                self.finish(dt);
            }
            Integrator::Symplectic => {
                if !self.evaluated {
                    self.evaluate(k);
                }
                let dt = self.time_step();
                let continuity = self.continuity();
                let domain = self.domain;
                let p = &mut self.particles;
                for i in 0..p.len() {
                    p.rho_start[i] = p.rho[i];
                    if continuity {
                        p.rho[i] += p.drho[i] * 0.5 * dt;
                    }
                    if p.kind[i].is_fluid() {
                        p.vel_start[i] = p.vel[i];
                        p.pos[i] = domain.wrap(p.pos[i] + p.vel[i] * (0.5 * dt));
                        p.vel[i] += p.acc[i] * (0.5 * dt);
                    }
                }
                self.evaluate(k);
                let p = &mut self.particles;
                for i in 0..p.len() {
                    if continuity {
                        p.rho[i] = p.rho_start[i] + p.drho[i] * dt;
                    }
                    if p.kind[i].is_fluid() {
                        p.vel[i] = p.vel_start[i] + p.acc[i] * dt;
                        p.pos[i] = domain.wrap(p.pos[i] + p.vel[i] * (0.5 * dt));
                    }
                }
                self.finish(dt);
            }
            Integrator::Clavet2005 => self.relax(),
            Integrator::Stokes => self.stokes_step(k),
            Integrator::Dfsph => {
                if let Some(solver) = self.dfsph.as_mut() {
                    let dt = solver.step(k, &mut self.particles, &mut self.grid);
                    self.evaluated = true;
                    self.finish(dt);
                }
            }
            Integrator::Leapfrog => {
                if !self.evaluated {
                    self.evaluate(k);
                }
                let dt = self.time_step();
                self.kick(0.5 * dt);
                let domain = self.domain;
                let p = &mut self.particles;
                for i in 0..p.len() {
                    if p.kind[i].is_fluid() {
                        p.pos[i] = domain.wrap(p.pos[i] + p.vel[i] * dt);
                    }
                }
                self.evaluate(k);
                self.kick(0.5 * dt);
                self.finish(dt);
            }
        }
    }

    /// One prediction-relaxation step of Clavet et al. (2005); see
    /// [`Integrator::Clavet2005`].
    fn relax(&mut self) {
        let Some(relax) = self.method.relaxation else {
            return;
        };
        let dt = self.time_step();
        let radius = self.support();
        let inv_r = 1.0 / radius;
        let g = self.params.gravity;
        let (k, k_near, rho0) = (
            relax.k,
            relax.k_near.unwrap_or(10.0 * relax.k),
            relax.rest_density,
        );
        let viscosity = match self.method.viscosity {
            Some(Viscosity::Clavet2005 { sigma, beta }) => Some((sigma, beta)),
            _ => None,
        };
        // Gravity, then viscosity impulses at the current positions.
        for i in 0..self.particles.len() {
            if self.particles.kind[i].is_fluid() {
                let v = self.particles.vel[i] + g * dt;
                self.particles.vel[i] = v;
            }
        }
        self.grid.sort(&mut self.particles);
        if let Some((sigma, beta)) = viscosity {
            let grid = &self.grid;
            let Particles {
                pos,
                vel,
                kind,
                acc,
                ..
            } = &mut self.particles;
            let (pos_r, vel_r, kind_r) = (&pos[..], &vel[..], &kind[..]);
            acc.par_iter_mut()
                .enumerate()
                .with_min_len(MIN_CHUNK)
                .for_each(|(i, dv)| {
                    *dv = Vector::ZERO;
                    if !kind_r[i].is_fluid() {
                        return;
                    }
                    grid.for_each_neighbour(pos_r, i, |j, rij, r2| {
                        if j == i || r2 == 0.0 {
                            return;
                        }
                        let r = r2.sqrt();
                        let n = rij * (-1.0 / r);
                        let u = (vel_r[i] - vel_r[j]).dot(n);
                        if u > 0.0 {
                            let q = 1.0 - r * inv_r;
                            *dv -= n * (dt * q * (sigma * u + beta * u * u));
                        }
                    });
                });
            for i in 0..vel.len() {
                let dv = acc[i];
                vel[i] += dv;
            }
        }
        // Predict positions.
        let domain = self.domain;
        let p = &mut self.particles;
        for i in 0..p.len() {
            p.pos_start[i] = p.pos[i];
            if p.kind[i].is_fluid() {
                p.pos[i] = domain.wrap(p.pos[i] + p.vel[i] * dt);
            }
        }
        // Double-density relaxation.
        self.grid.sort(&mut self.particles);
        self.evaluated = true;
        let grid = &self.grid;
        let rest = &self.params.rest_density;
        let Particles {
            pos,
            vel,
            rho,
            p,
            kind,
            acc,
            pos_start,
            ..
        } = &mut self.particles;
        let (pos_r, kind_r) = (&pos[..], &kind[..]);
        p.par_iter_mut()
            .zip(self.near.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(i, (p_i, near_i))| {
                let (mut d, mut dn) = (0.0, 0.0);
                grid.for_each_neighbour(pos_r, i, |j, _, r2| {
                    if j != i {
                        let q = 1.0 - r2.sqrt() * inv_r;
                        d += q * q;
                        dn += q * q * q;
                    }
                });
                *p_i = k * (d - rho0);
                *near_i = k_near * dn;
            });
        let (p_r, near_r) = (&p[..], &self.near[..]);
        acc.par_iter_mut()
            .zip(self.neighbours.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(i, (dx, count))| {
                *dx = Vector::ZERO;
                *count = 0;
                if !kind_r[i].is_fluid() {
                    return;
                }
                let mut n = 0;
                grid.for_each_neighbour(pos_r, i, |j, rij, r2| {
                    if j == i || r2 == 0.0 {
                        return;
                    }
                    n += 1;
                    let r = r2.sqrt();
                    let q = 1.0 - r * inv_r;
                    // A wall particle mirrors the fluid particle's pressures.
                    let (pj, nj) = if kind_r[j].is_fluid() {
                        (p_r[j], near_r[j])
                    } else {
                        (p_r[i], near_r[i])
                    };
                    let mag = 0.5 * dt * dt * ((p_r[i] + pj) * q + (near_r[i] + nj) * q * q);
                    // r_ij points from j to i: moving along it moves i away from j.
                    *dx += rij * (mag / r);
                });
                *count = n;
            });
        for i in 0..pos.len() {
            if kind[i].is_fluid() {
                pos[i] = domain.wrap(pos[i] + acc[i]);
                vel[i] = domain.delta(pos[i], pos_start[i]) / dt;
                rho[i] = (p[i] / k + rho0) / rho0 * rest[kind[i].index()];
                acc[i] = acc[i] / (dt * dt);
            }
        }
        self.finish(dt);
    }

    fn finish(&mut self, dt: f64) {
        self.dt = dt;
        self.time += dt;
    }

    fn kick(&mut self, half: f64) {
        let continuity = self.continuity();
        let p = &mut self.particles;
        for i in 0..p.len() {
            if continuity {
                p.rho[i] += p.drho[i] * half;
            }
            if p.kind[i].is_fluid() {
                p.vel[i] += p.acc[i] * half;
            }
        }
    }

    fn continuity(&self) -> bool {
        self.method.density == (Density::Continuity {})
    }

    fn walls_are_particles(&self) -> bool {
        self.has_walls && !matches!(self.method.boundary, Boundary::Liu2003 { .. })
    }

    /// The step size by the policy (the CFL limits use the last evaluation).
    fn time_step(&self) -> f64 {
        match self.method.time_step {
            TimeStep::Fixed { dt } => dt,
            TimeStep::Cfl {
                courant, max_dt, ..
            } if self.method.integrator == Integrator::Stokes => {
                let p = &self.particles;
                let v2 = (0..p.len())
                    .filter(|&i| p.kind[i].is_fluid())
                    .map(|i| p.vel[i].norm2())
                    .fold(0.0f64, f64::max);
                // The sedimentation level rises at most half a row in a step.
                let m = match self.params.sedimentation {
                    Some(s) if s.rate > 0.0 => {
                        max_dt.unwrap_or(f64::INFINITY).min(0.5 * s.row / s.rate)
                    }
                    _ => max_dt.unwrap_or(f64::INFINITY),
                };
                if v2 > 0.0 {
                    (courant * self.params.h / v2.sqrt()).min(m)
                } else {
                    m
                }
            }
            TimeStep::Cfl {
                courant,
                viscous,
                force,
                max_dt,
            } => {
                let p = &self.particles;
                let (mut v2, mut a2) = (0.0f64, 0.0f64);
                for i in 0..p.len() {
                    if p.kind[i].is_fluid() {
                        v2 = v2.max(p.vel[i].norm2());
                        a2 = a2.max(p.acc[i].norm2());
                    }
                }
                let h = self.params.h;
                let c = self.params.eos.sound_speed().max(self.params.c0);
                let mut dt = courant * h / (c + v2.sqrt());
                if a2 > 0.0 {
                    dt = dt.min(force * (h / a2.sqrt()).sqrt());
                }
                if matches!(
                    self.method.viscosity,
                    Some(Viscosity::Mueller2003 {} | Viscosity::Morris1997 {})
                ) {
                    let nu = self.params.viscosity.iter().cloned().fold(0.0, f64::max);
                    if nu > 0.0 {
                        dt = dt.min(viscous * h * h / nu);
                    }
                }
                match max_dt {
                    Some(m) => dt.min(m),
                    None => dt,
                }
            }
        }
    }

    /// Sorts by cell and computes density (summation), pressure, wall state, accelerations
    /// and density rates at the current positions and velocities.
    fn evaluate<K: Kernel<D>>(&mut self, k: K) {
        self.grid.sort(&mut self.particles);
        self.evaluated = true;
        let walls_sph = self.walls_are_particles();
        let support = self.support();
        let grid = &self.grid;
        let par = &self.params;
        let method = &self.method;
        let Particles {
            pos,
            vel,
            mass,
            rho,
            p,
            kind,
            acc,
            drho,
            ..
        } = &mut self.particles;
        let (pos, vel, mass, kind) = (&pos[..], &vel[..], &mass[..], &kind[..]);
        let counts_as_particle = |j: usize| kind[j].is_fluid() || walls_sph;

        // Density by summation (report eq. 1.12, or number density).
        let number_density = method.density == (Density::NumberDensity {});
        if method.density != (Density::Continuity {}) {
            rho.par_iter_mut()
                .enumerate()
                .with_min_len(MIN_CHUNK)
                .for_each(|(i, rho_i)| {
                    if !kind[i].is_fluid() {
                        return;
                    }
                    let mut s = 0.0;
                    grid.for_each_neighbour(pos, i, |j, _, r2| {
                        if counts_as_particle(j) {
                            let w = k.w(r2.sqrt());
                            s += if number_density { w } else { mass[j] * w };
                        }
                    });
                    *rho_i = if number_density { mass[i] * s } else { s };
                });
        }
        // Near-density of the report's Clavet pressure: ρ^near_i = m_i Σ_j W_ij^2.
        let k_near = match method.pressure {
            Pressure::Clavet2005 { k_near } => k_near,
            _ => 0.0,
        };
        if k_near != 0.0 {
            self.near
                .par_iter_mut()
                .enumerate()
                .with_min_len(MIN_CHUNK)
                .for_each(|(i, near)| {
                    let mut s = 0.0;
                    if kind[i].is_fluid() {
                        grid.for_each_neighbour(pos, i, |j, _, r2| {
                            if counts_as_particle(j) {
                                let w = k.w(r2.sqrt());
                                s += w * w;
                            }
                        });
                    }
                    *near = k_near * mass[i] * s;
                });
        }
        // Pressure from the equation of state (fluid, and dynamic boundary particles).
        let dynamic_walls = matches!(method.boundary, Boundary::Crespo2007 {});
        let rho_r = &rho[..];
        p.par_iter_mut()
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(i, p_i)| {
                if kind[i].is_fluid() {
                    *p_i = par
                        .eos
                        .pressure(rho_r[i], par.rest_density[kind[i].index()]);
                } else if dynamic_walls {
                    *p_i = par.eos.pressure(rho_r[i], par.rest_density[0]).max(0.0);
                }
            });
        // Adami et al. (2012) wall pressure and density, extrapolated from the fluid.
        if walls_sph && matches!(method.boundary, Boundary::Adami2012 {}) {
            let p_r = &p[..];
            let walls: &mut [f64] = &mut self.wall_p;
            {
                walls
                    .par_iter_mut()
                    .enumerate()
                    .with_min_len(MIN_CHUNK)
                    .for_each(|(w, out)| {
                        if kind[w].is_fluid() {
                            return;
                        }
                        let (mut sw, mut spw, mut srw) = (0.0, 0.0, Vector::<D>::ZERO);
                        grid.for_each_neighbour(pos, w, |f, r_wf, r2| {
                            if kind[f].is_fluid() {
                                let wk = k.w(r2.sqrt());
                                sw += wk;
                                spw += p_r[f] * wk;
                                srw += r_wf * (rho_r[f] * wk);
                            }
                        });
                        *out = boundary::adami2012_pressure(spw, srw, sw, par.gravity);
                    });
                for i in 0..kind.len() {
                    if !kind[i].is_fluid() {
                        p[i] = walls[i];
                        rho[i] = par.eos.density(walls[i], par.rest_density[0]);
                    }
                }
            }
        }

        // Accelerations and density rates. Per-particle factors first, so the pair loop
        // divides only where a pair quantity needs it.
        let (p, rho, near) = (&p[..], &rho[..], &self.near[..]);
        self.vol
            .par_iter_mut()
            .zip(self.p_rho2.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(i, (vol, p_rho2))| {
                *vol = mass[i] / rho[i];
                *p_rho2 = p[i] / (rho[i] * rho[i]);
            });
        let (vol, p_rho2) = (&self.vol[..], &self.p_rho2[..]);
        let g = par.gravity;
        let h = par.h;
        let eta2 = 0.01 * h * h;
        let lin = Linear::new::<D>(support);
        let lap = viscosity::MuellerLaplacian::new::<D>(support);
        let delta_h_c0 = method.diffusion_delta().map(|d| d * h * par.c0);
        let continuity = method.density == (Density::Continuity {});
        let lj = par.lj;
        let c0 = par.c0;
        acc.par_iter_mut()
            .zip(drho.par_iter_mut())
            .zip(self.neighbours.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(i, ((acc_i, drho_i), count))| {
                let fluid_i = kind[i].is_fluid();
                *acc_i = Vector::ZERO;
                *drho_i = 0.0;
                if !(fluid_i || dynamic_walls && continuity) {
                    return;
                }
                let (xi_m, rho_i, p_i) = (mass[i], rho[i], p[i]);
                let mu_i = if fluid_i {
                    par.viscosity[kind[i].index()] * par.rest_density[kind[i].index()]
                } else {
                    0.0
                };
                let (vol_i, p_rho2_i, inv_rho_i) = (vol[i], p_rho2[i], 1.0 / rho_i);
                let mut a = if fluid_i { g } else { Vector::ZERO };
                let mut d = 0.0;
                let mut n = 0u32;
                grid.for_each_neighbour(pos, i, |j, rij, r2| {
                    if j == i || r2 == 0.0 {
                        return;
                    }
                    let fluid_j = kind[j].is_fluid();
                    if !fluid_j && !walls_sph {
                        if let Some(lj) = lj {
                            if fluid_i {
                                a += lj.accel(rij, r2.sqrt());
                            }
                        }
                        return;
                    }
                    n += 1;
                    let dw_r = k.dw_over_r(r2.sqrt());
                    let grad = rij * dw_r;
                    // r_ij · ∇_i W_ij and 1/(r^2 + η^2), shared by diffusion and viscosity.
                    let r_dot_grad = r2 * dw_r;
                    let inv_r2_eta2 = 1.0 / (r2 + eta2);
                    let vij = vel[i] - vel[j];
                    let (m_j, rho_j, vol_j) = (mass[j], rho[j], vol[j]);
                    if continuity {
                        d += density::continuity(rho_i, vol_j, vij, grad);
                        if let Some(dhc) = delta_h_c0 {
                            // Diffusion within one fluid only: across an interface it would
                            // carry the density contrast away.
                            if fluid_i && kind[i] == kind[j] {
                                d += density::molteni_colagrossi2009(
                                    dhc,
                                    rho_i,
                                    rho_j,
                                    vol_j,
                                    r_dot_grad,
                                    inv_r2_eta2,
                                );
                            }
                        }
                    }
                    if !fluid_i {
                        return;
                    }
                    a += match method.pressure {
                        Pressure::Standard {} => pressure::standard(inv_rho_i, p[j], vol_j, grad),
                        Pressure::Monaghan1992 {} => {
                            pressure::monaghan1992(p_rho2_i, p_rho2[j], m_j, grad)
                        }
                        Pressure::SolenthalerPajarola2008 {} => {
                            pressure::solenthaler_pajarola2008(xi_m, p_i, vol_i, p[j], vol_j, grad)
                        }
                        Pressure::Clavet2005 { .. } => {
                            let r = r2.sqrt();
                            pressure::clavet2005(
                                xi_m,
                                p[j],
                                near[j],
                                Kernel::<D>::w(&lin, r),
                                rij,
                                r,
                            )
                        }
                    };
                    if let Some(visc) = &method.viscosity {
                        a += match *visc {
                            Viscosity::Mueller2003 {} => viscosity::mueller2003(
                                mu_i,
                                rho_i,
                                m_j,
                                rho_j,
                                vij,
                                lap.at(r2.sqrt()),
                            ),
                            Viscosity::Morris1997 {} => {
                                let mu_j = if fluid_j {
                                    par.viscosity[kind[j].index()]
                                        * par.rest_density[kind[j].index()]
                                } else {
                                    mu_i
                                };
                                viscosity::morris1997(
                                    mu_i,
                                    rho_i,
                                    mu_j,
                                    m_j,
                                    rho_j,
                                    r_dot_grad,
                                    inv_r2_eta2,
                                    vij,
                                )
                            }
                            Viscosity::Clavet2005 { sigma, beta } => {
                                let r = r2.sqrt();
                                viscosity::clavet2005(
                                    sigma,
                                    beta,
                                    xi_m,
                                    Kernel::<D>::w(&lin, r),
                                    rij,
                                    r,
                                    vij,
                                )
                            }
                            Viscosity::Monaghan1992 { alpha, beta } => viscosity::monaghan1992(
                                alpha,
                                beta,
                                c0,
                                h,
                                rho_i,
                                m_j,
                                rho_j,
                                vij.dot(rij),
                                inv_r2_eta2,
                                grad,
                            ),
                        };
                    }
                });
                *acc_i = a;
                *drho_i = d;
                *count = n;
            });
    }
}
