//! Creeping flow (Stokes): the step of the solver in [`crate::sim::stokes`].

use super::time_step::Cfl;
use super::Scheme;
use crate::sim::kernel::Kernel;
use crate::sim::method::{Method, TimeStep};
use crate::sim::real::Real;
use crate::sim::step::Simulation;
use crate::sim::stokes;

/// Creeping flow (Stokes): no inertia; each step solves the Stokes equations for the velocity
/// at the current positions with implicit viscosity and a stabilised pressure
/// ([`crate::sim::stokes`], parameters in `[method.stokes]`), then moves the particles with it
/// (by the midpoint rule, or forward Euler with `midpoint = false`). `density`, `eos`,
/// `pressure`, `viscosity`, `boundary` and `density_diffusion` are not used: the viscosity of
/// each fluid is `physics.viscosity` (and `viscosity_ratio` for the second) times
/// `physics.rest_density`, walls are no-slip. The CFL step is `C h / |v|_max`, bounded by
/// `max_dt` (required) and, with sedimentation, by the level rising at most half a row.
#[derive(Clone, Copy, Debug)]
pub struct CreepingFlow;

/// Most times a creeping-flow midpoint step is redone with a smaller step (see
/// [`CreepingFlow::advance`]).
const MIDPOINT_RETRIES: usize = 3;

impl Scheme for CreepingFlow {
    const F32: bool = false;
    const EVALUATES: bool = false;

    fn check(self, method: &Method) -> Result<(), String> {
        method.stokes_params().validate()?;
        if let TimeStep::Cfl { max_dt: None, .. } = method.time_step {
            return Err("method.integrator = \"stokes\" needs \
                        method.time_step.cfl.max_dt (the flow starts from rest-like \
                        speeds, which would allow any step) or a fixed step"
                .into());
        }
        Ok(())
    }

    /// The velocity of the initial state.
    fn start<const D: usize, R: Real>(self, sim: &mut Simulation<D, R>) {
        let sim = sim.in_f64();
        let (kind, h) = (sim.method.kernel, sim.params.h);
        crate::with_kernel!(kind, D, h, |k| solve(sim, k, true));
    }

    /// One creeping-flow step: move with the velocity solved at the current positions, or
    /// with `midpoint` with the velocity solved half a step on (reflected back across a
    /// free-slip plane or a wall face if a particle crossed it), deposit sediment up to the
    /// new sedimentation level, shift the particles (with `shifting`), then solve at the new
    /// positions.
    ///
    /// The step is sized from the velocity at its start; when the velocity solved at the
    /// midpoint allows less than half of it (the flow sped up more than twice within the step,
    /// as when a particle crosses the sedimentation level and takes its full weight), the
    /// step is redone from its start with the step the midpoint velocity allows, that
    /// velocity predicting the midpoint (at most [`MIDPOINT_RETRIES`] times).
    fn advance<const D: usize, R: Real>(self, sim: &mut Simulation<D, R>) {
        let sim = sim.in_f64();
        let (kind, h) = (sim.method.kernel, sim.params.h);
        crate::with_kernel!(kind, D, h, |k| step(sim, k));
    }

    /// `C h / |v|_max`, bounded by `max_dt` and, with sedimentation, by the level rising at
    /// most half a row in a step.
    fn cfl<const D: usize, R: Real>(self, sim: &Simulation<D, R>, cfl: &Cfl) -> f64 {
        let sim = sim.in_f64_ref();
        let p = &sim.particles;
        let v2 = (0..p.len())
            .filter(|&i| p.kind[i].is_fluid())
            .map(|i| p.vel[i].norm2())
            .fold(0.0f64, f64::max);
        let m = match sim.params.sedimentation {
            Some(s) if s.rate > 0.0 => cfl.max_dt.unwrap_or(f64::INFINITY).min(0.5 * s.row / s.rate),
            _ => cfl.max_dt.unwrap_or(f64::INFINITY),
        };
        if v2 > 0.0 {
            (cfl.courant * sim.params.h / v2.sqrt()).min(m)
        } else {
            m
        }
    }
}

/// Solves the creeping-flow velocity at the current positions; a failure is kept for
/// [`Simulation::advance`] to report.
fn solve<const D: usize, K: Kernel<D>>(sim: &mut Simulation<D>, k: K, first: bool) {
    let Some(solver) = sim.stokes.as_mut() else {
        return;
    };
    let ctx = stokes::Context {
        gravity: sim.params.gravity,
        rest_density: &sim.params.rest_density,
        h: sim.params.h,
        mirrors: &sim.params.mirrors,
        level: sim
            .params
            .sedimentation
            .map(|s| (s.level_at(sim.time), s.row)),
    };
    if let Err(e) = solver.solve(k, &mut sim.particles, &mut sim.work.grid, &ctx, first) {
        sim.solver_error = Some(e);
    }
}

fn step<const D: usize, K: Kernel<D>>(sim: &mut Simulation<D>, k: K) {
    let mut dt = sim.time_step();
    let mut midpoint: Option<stokes::SolveStats> = None;
    if sim.method.stokes_params().midpoint {
        // The start positions ride along in `pos_start` (the solve may reorder).
        let p = &mut sim.particles;
        p.pos_start.copy_from_slice(&p.pos);
        for retry in 0..=MIDPOINT_RETRIES {
            drift(sim, 0.5 * dt, true);
            sim.time += 0.5 * dt;
            solve(sim, k, false);
            sim.time -= 0.5 * dt;
            if let Some(solver) = sim.stokes.as_mut() {
                if let Some(earlier) = &midpoint {
                    solver.stats.include(earlier);
                }
                midpoint = Some(solver.stats);
            }
            let allowed = sim.time_step();
            if dt <= 2.0 * allowed || retry == MIDPOINT_RETRIES || sim.solver_error.is_some() {
                break;
            }
            dt = allowed;
        }
        drift(sim, dt, true);
    } else {
        drift(sim, dt, false);
    }
    sim.finish(dt);
    if let Some(s) = sim.params.sedimentation.as_mut() {
        s.deposit(&mut sim.particles, sim.time);
    }
    if let Some(solver) = sim.stokes.as_mut() {
        let (p, grid) = (&mut sim.particles, &mut sim.work.grid);
        solver.shift(k, p, grid, &sim.params.mirrors, sim.params.h, dt);
    }
    solve(sim, k, false);
    if let (Some(solver), Some(mid)) = (sim.stokes.as_mut(), midpoint) {
        solver.stats.include(&mid);
    }
}

/// Moves every fluid particle by `v dt` from its position (or, `from_start`, from
/// `pos_start`), back across a mirror plane or wall face it crossed.
fn drift<const D: usize>(sim: &mut Simulation<D>, dt: f64, from_start: bool) {
    let domain = sim.domain;
    let p = &mut sim.particles;
    for i in 0..p.len() {
        if p.kind[i].is_fluid() {
            let x0 = if from_start { p.pos_start[i] } else { p.pos[i] };
            let mut x = x0 + p.vel[i] * dt;
            for m in &sim.params.mirrors {
                if (x[m.axis] - m.at) * (x0[m.axis] - m.at) < 0.0 {
                    x = m.reflect(x);
                }
            }
            if let Some(solver) = &sim.stokes {
                x = solver.confine(x);
            }
            p.pos[i] = domain.wrap(x);
        }
    }
}
