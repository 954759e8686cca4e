//! Symplectic position Verlet with a midpoint density (drift-kick-drift).

use super::Scheme;
use crate::sim::real::Real;
use crate::sim::step::Simulation;
use crate::sim::MIN_CHUNK;
use rayon::prelude::*;

/// Symplectic position Verlet with a midpoint density (drift-kick-drift; Leimkuhler et al.
/// 1996, the DualSPHysics "symplectic" scheme with the predictor's rates lagged from the
/// previous evaluation so it costs one evaluation per step):
/// `x½ = x + v dt/2`, `v½ = v + a_prev dt/2`, `ρ½ = ρ + ρ̇_prev dt/2`; evaluate `a`, `ρ̇` at the
/// midpoint; `v' = v + a dt`, `ρ' = ρ + ρ̇ dt`, `x' = x½ + v' dt/2`. Both updates run in
/// parallel over the particles (each particle's own arithmetic, so any thread count gives
/// the same numbers).
#[derive(Clone, Copy, Debug)]
pub struct SymplecticVerlet;

impl Scheme for SymplecticVerlet {
    fn advance<const D: usize, R: Real>(self, sim: &mut Simulation<D, R>) {
        let dt = sim.time_step();
        let (dt_r, half_r) = (R::of(dt), R::of(0.5 * dt));
        let continuity = sim.continuity();
        let domain = sim.domain;
        let p = &mut sim.particles;
        let (kind, acc, drho) = (&p.kind[..], &p.acc[..], &p.drho[..]);
        p.pos
            .par_iter_mut()
            .zip(p.vel.par_iter_mut())
            .zip(p.rho.par_iter_mut())
            .zip(p.vel_start.par_iter_mut())
            .zip(p.rho_start.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(i, ((((x, v), rho), v0), rho0))| {
                *rho0 = *rho;
                if continuity {
                    *rho += drho[i] * R::of(0.5) * dt_r;
                }
                if kind[i].is_fluid() {
                    *v0 = *v;
                    *x = domain.wrap(*x + *v * half_r);
                    *v += acc[i] * half_r;
                }
            });
        sim.evaluate();
        let p = &mut sim.particles;
        let (kind, acc, drho) = (&p.kind[..], &p.acc[..], &p.drho[..]);
        let (vel_start, rho_start) = (&p.vel_start[..], &p.rho_start[..]);
        p.pos
            .par_iter_mut()
            .zip(p.vel.par_iter_mut())
            .zip(p.rho.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(i, ((x, v), rho))| {
                if continuity {
                    *rho = rho_start[i] + drho[i] * dt_r;
                }
                if kind[i].is_fluid() {
                    *v = vel_start[i] + acc[i] * dt_r;
                    *x = domain.wrap(*x + *v * half_r);
                }
            });
        sim.finish(dt);
    }
}
