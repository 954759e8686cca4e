//! Symplectic (semi-implicit) Euler.

use super::forward_euler::euler;
use super::Scheme;
use crate::sim::real::Real;
use crate::sim::step::Simulation;

/// Symplectic (semi-implicit) Euler: `v' = v + a dt`, `x' = x + v' dt`. Symplectic for
/// positions, but a continuity density still advances with the old velocity, which is forward
/// Euler for the acoustic pair (ρ, v).
#[derive(Clone, Copy, Debug)]
pub struct SymplecticEuler;

impl Scheme for SymplecticEuler {
    fn advance<const D: usize, R: Real>(self, sim: &mut Simulation<D, R>) {
        euler(sim, true);
    }
}
