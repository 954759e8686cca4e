//! Pressure forces: the acceleration of fluid particle `i` from each neighbour `j`, with
//! `∇_i W_ij = dW/dr r_ij / r` and `r_ij = x_i - x_j` (see [`super::Pair`]).

use super::{method_family, Check, Fields, Pair, Resolve};
use crate::sim::neighbours::NeighbourList;
use crate::sim::particles::Kind;
use crate::sim::real::Real;
use crate::sim::vector::Vector;

/// A pressure force. `Self` holds the definition's parameters; [`PressureForce::Ready`] the
/// numbers the pair term needs, resolved once per simulation.
pub trait PressureForce<const D: usize, R: Real = f64>: Check + Send + Sync + 'static {
    /// The resolved numbers of the pair term.
    type Ready: Copy + Send + Sync + 'static;
    /// Quantities of particle `i` shared by all its pairs.
    type Own: Copy;
    /// Resolves the parameters against the simulation's numbers.
    fn resolve(&self, r: &Resolve) -> Self::Ready;
    /// The coefficient `c` of a near-pressure `p^near_i = c m_i Σ_j W_ij^2` (the report's
    /// Clavet force), summed in the density's summation pass before the pair loop; by
    /// default none.
    #[inline(always)]
    fn near(_ready: &Self::Ready) -> Option<R> {
        None
    }
    /// The quantities of particle `i`.
    fn own(ready: &Self::Ready, i: usize, f: &Fields<D, R>) -> Self::Own;
    /// The acceleration of `i` from the pair.
    fn accel(
        ready: &Self::Ready,
        own: &Self::Own,
        f: &Fields<D, R>,
        pair: &Pair<D, R>,
    ) -> Vector<D, R>;
    /// The accelerations of `i` and of its neighbour `pair.j` from the pair, for a pair loop
    /// that computes each pair once: `j`'s is, to the bit, [`PressureForce::accel`] of the
    /// pair seen from `j` ([`Pair::reversed`]) with `j`'s own quantities. By default the two
    /// calls; a term that is a factor symmetric in `i` and `j` times `∇_i W_ij` overrides it to
    /// compute the factor once.
    #[inline(always)]
    fn accel_both(
        ready: &Self::Ready,
        own_i: &Self::Own,
        own_j: &Self::Own,
        f: &Fields<D, R>,
        pair: &Pair<D, R>,
        i: usize,
    ) -> (Vector<D, R>, Vector<D, R>) {
        (
            Self::accel(ready, own_i, f, pair),
            Self::accel(ready, own_j, f, &pair.reversed(i)),
        )
    }
}

/// The neighbourhoods a pass before the pair loop sums over: the neighbour lists, positions, kinds
/// and masses, and whether wall particles take part in SPH sums (generalised or dynamic walls)
/// or only push (Lennard-Jones walls).
#[derive(Clone, Copy)]
pub struct SphNeighbours<'a, const D: usize, R: Real = f64> {
    /// The neighbour lists, valid at the current positions.
    pub list: &'a NeighbourList<D, R>,
    /// Positions.
    pub pos: &'a [Vector<D, R>],
    /// Kinds.
    pub kind: &'a [Kind],
    /// Masses.
    pub mass: &'a [R],
    /// Whether wall particles count as SPH particles.
    pub walls_sph: bool,
}

impl<const D: usize, R: Real> SphNeighbours<'_, D, R> {
    /// True when particle `j` takes part in SPH sums.
    #[inline(always)]
    pub fn counts(&self, j: usize) -> bool {
        self.kind[j].is_fluid() || self.walls_sph
    }
}

method_family! {
    /// The pressure force (`method.pressure`); default `monaghan1992`.
    enum Pressure: PressureForce, PressureVisitor {
        standard::Standard,
        monaghan1992::Monaghan1992,
        solenthaler_pajarola2008::SolenthalerPajarola2008,
        clavet2005::Clavet2005,
    }
}

impl Default for Pressure {
    fn default() -> Self {
        Pressure::Monaghan1992(Monaghan1992 {})
    }
}
