//! Forward Euler, exactly as the report (eqs. 1.15-1.16).

use super::Scheme;
use crate::sim::real::Real;
use crate::sim::step::Simulation;
use crate::sim::MIN_CHUNK;
use rayon::prelude::*;

/// Forward Euler exactly as the report (eqs. 1.15-1.16): `v' = v + a dt`, `x' = x + v dt`
/// with the old velocity; a continuity density `ρ' = ρ + ρ̇ dt`. It amplifies every
/// oscillation (growth about `ω² dt / 2` per step).
#[derive(Clone, Copy, Debug)]
pub struct ForwardEuler;

impl Scheme for ForwardEuler {
    fn advance<const D: usize, R: Real>(self, sim: &mut Simulation<D, R>) {
        euler(sim, false);
    }
}

/// One Euler step after an evaluation at the current state: positions move with the old
/// velocity (forward) or the new one (`semi_implicit`, symplectic Euler); in parallel over
/// the particles.
pub(super) fn euler<const D: usize, R: Real>(sim: &mut Simulation<D, R>, semi_implicit: bool) {
    sim.evaluate();
    let dt = sim.time_step();
    let dt_r = R::of(dt);
    let continuity = sim.continuity();
    let domain = sim.domain;
    let p = &mut sim.particles;
    let (kind, acc, drho) = (&p.kind[..], &p.acc[..], &p.drho[..]);
    p.pos
        .par_iter_mut()
        .zip(p.vel.par_iter_mut())
        .zip(p.rho.par_iter_mut())
        .enumerate()
        .with_min_len(MIN_CHUNK)
        .for_each(|(i, ((x, v), rho))| {
            if continuity {
                *rho += drho[i] * dt_r;
            }
            if kind[i].is_fluid() {
                let old = *v;
                *v += acc[i] * dt_r;
                let moved = if semi_implicit { *v } else { old };
                *x = domain.wrap(*x + moved * dt_r);
            }
        });
    sim.finish(dt);
}
