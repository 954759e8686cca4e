//! Kick-drift-kick leapfrog (velocity Verlet).

use super::Scheme;
use crate::sim::real::Real;
use crate::sim::step::Simulation;
use crate::sim::MIN_CHUNK;
use rayon::prelude::*;

/// Kick-drift-kick leapfrog (velocity Verlet): `v½ = v + a dt/2`, `x' = x + v½ dt`,
/// `v' = v½ + a(x') dt/2`; density rates are kicked like velocities. One force evaluation per
/// step. Second order for position-dependent forces, but the density rate depends on velocity
/// and its second kick uses `v½`: with continuity density the error is first order and the
/// fastest acoustic modes grow at a rate proportional to `dt`.
#[derive(Clone, Copy, Debug)]
pub struct Leapfrog;

impl Scheme for Leapfrog {
    fn advance<const D: usize, R: Real>(self, sim: &mut Simulation<D, R>) {
        let dt = sim.time_step();
        kick(sim, 0.5 * dt);
        let domain = sim.domain;
        let p = &mut sim.particles;
        let (kind, vel) = (&p.kind[..], &p.vel[..]);
        p.pos
            .par_iter_mut()
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(i, x)| {
                if kind[i].is_fluid() {
                    *x = domain.wrap(*x + vel[i] * R::of(dt));
                }
            });
        sim.evaluate();
        kick(sim, 0.5 * dt);
        sim.finish(dt);
    }
}

/// `v += a half`, and `ρ += ρ̇ half` with continuity density.
fn kick<const D: usize, R: Real>(sim: &mut Simulation<D, R>, half: f64) {
    let continuity = sim.continuity();
    let half = R::of(half);
    let p = &mut sim.particles;
    let (kind, acc, drho) = (&p.kind[..], &p.acc[..], &p.drho[..]);
    p.vel
        .par_iter_mut()
        .zip(p.rho.par_iter_mut())
        .enumerate()
        .with_min_len(MIN_CHUNK)
        .for_each(|(i, (v, rho))| {
            if continuity {
                *rho += drho[i] * half;
            }
            if kind[i].is_fluid() {
                *v += acc[i] * half;
            }
        });
}
