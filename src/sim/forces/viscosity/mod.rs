//! Viscosity: the viscous acceleration of fluid particle `i` from each neighbour `j`, with
//! `v_ij = v_i - v_j`, `r_ij = x_i - x_j` and `∇_i W_ij` (see [`super::Pair`]).

use super::{method_family, Check, Fields, Pair, Resolve};
use crate::sim::real::Real;
use crate::sim::vector::Vector;

/// A viscosity. `Self` holds the definition's parameters; [`ViscousForce::Ready`] the numbers
/// the pair term needs, resolved once per simulation.
pub trait ViscousForce<const D: usize, R: Real = f64>: Check + Send + Sync + 'static {
    /// The resolved numbers of the pair term.
    type Ready: Copy + Send + Sync + 'static;
    /// Quantities of particle `i` shared by all its pairs.
    type Own: Copy;
    /// True for a physical viscosity (`physics.viscosity`), whose explicit step is bounded by
    /// `C_ν h^2 / ν`.
    const PHYSICAL: bool = false;
    /// False only for [`Inviscid`], whose term the pair loop leaves out.
    const ACTIVE: bool = true;
    /// Resolves the parameters against the simulation's numbers.
    fn resolve(&self, r: &Resolve) -> Self::Ready;
    /// The quantities of fluid particle `i`.
    fn own(ready: &Self::Ready, i: usize, f: &Fields<D, R>) -> Self::Own;
    /// The acceleration of `i` from the pair.
    fn accel(
        ready: &Self::Ready,
        own: &Self::Own,
        f: &Fields<D, R>,
        pair: &Pair<D, R>,
    ) -> Vector<D, R>;
    /// The accelerations of `i` and of its neighbour `pair.j` from the pair, for a pair loop
    /// that computes each pair once: `j`'s is, to the bit, [`ViscousForce::accel`] of the pair
    /// seen from `j` ([`Pair::reversed`]) with `j`'s own quantities. By default the two calls;
    /// a term that is a factor symmetric in `i` and `j` times `∇_i W_ij` overrides it to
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

method_family! {
    /// Viscosity (`method.viscosity`); default `"none"`, which costs nothing.
    enum Viscosity: ViscousForce, ViscosityVisitor {
        mueller2003::Mueller2003,
        morris1997::Morris1997,
        clavet2005::Clavet2005,
        monaghan1992::Monaghan1992,
    }
}

impl Viscosity {
    /// True for a physical viscosity (see [`ViscousForce::PHYSICAL`]).
    pub fn physical(&self) -> bool {
        struct Physical;
        impl ViscosityVisitor<2> for Physical {
            type Output = bool;
            fn visit<M: ViscousForce<2>>(self, _: &M) -> bool {
                M::PHYSICAL
            }
        }
        self.visit(Physical)
    }
}

/// No viscosity (`viscosity = "none"`): the term vanishes at compile time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inviscid;

impl Check for Inviscid {}

impl<const D: usize, R: Real> ViscousForce<D, R> for Inviscid {
    type Ready = ();
    type Own = ();
    const ACTIVE: bool = false;

    fn resolve(&self, _: &Resolve) {}

    #[inline(always)]
    fn own(_: &(), _: usize, _: &Fields<D, R>) {}

    #[inline(always)]
    fn accel(_: &(), _: &(), _: &Fields<D, R>, _: &Pair<D, R>) -> Vector<D, R> {
        Vector::ZERO
    }
}
