//! Forward Euler, exactly as the report (eqs. 1.15-1.16).

use super::Scheme;
use crate::sim::step::Simulation;

/// Forward Euler exactly as the report (eqs. 1.15-1.16): `v' = v + a dt`, `x' = x + v dt`
/// with the old velocity; a continuity density `ρ' = ρ + ρ̇ dt`. It amplifies every
/// oscillation (growth about `ω² dt / 2` per step).
#[derive(Clone, Copy, Debug)]
pub struct ForwardEuler;

impl Scheme for ForwardEuler {
    fn advance<const D: usize>(self, sim: &mut Simulation<D>) {
        euler(sim, false);
    }
}

/// One Euler step after an evaluation at the current state: positions move with the old
/// velocity (forward) or the new one (`semi_implicit`, symplectic Euler).
pub(super) fn euler<const D: usize>(sim: &mut Simulation<D>, semi_implicit: bool) {
    sim.evaluate();
    let dt = sim.time_step();
    let continuity = sim.continuity();
    let domain = sim.domain;
    let p = &mut sim.particles;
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
    sim.finish(dt);
}
