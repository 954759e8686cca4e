//! Symplectic position Verlet with a midpoint density (drift-kick-drift).

use super::Scheme;
use crate::sim::step::Simulation;

/// Symplectic position Verlet with a midpoint density (drift-kick-drift; Leimkuhler et al.
/// 1996, the DualSPHysics "symplectic" scheme with the predictor's rates lagged from the
/// previous evaluation so it costs one evaluation per step):
/// `x½ = x + v dt/2`, `v½ = v + a_prev dt/2`, `ρ½ = ρ + ρ̇_prev dt/2`; evaluate `a`, `ρ̇` at the
/// midpoint; `v' = v + a dt`, `ρ' = ρ + ρ̇ dt`, `x' = x½ + v' dt/2`.
#[derive(Clone, Copy, Debug)]
pub struct SymplecticVerlet;

impl Scheme for SymplecticVerlet {
    fn advance<const D: usize>(self, sim: &mut Simulation<D>) {
        let dt = sim.time_step();
        let continuity = sim.continuity();
        let domain = sim.domain;
        let p = &mut sim.particles;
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
        sim.evaluate();
        let p = &mut sim.particles;
        for i in 0..p.len() {
            if continuity {
                p.rho[i] = p.rho_start[i] + p.drho[i] * dt;
            }
            if p.kind[i].is_fluid() {
                p.vel[i] = p.vel_start[i] + p.acc[i] * dt;
                p.pos[i] = domain.wrap(p.pos[i] + p.vel[i] * (0.5 * dt));
            }
        }
        sim.finish(dt);
    }
}
