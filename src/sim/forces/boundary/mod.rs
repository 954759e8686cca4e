//! Walls made of immovable boundary particles: how they take part in the SPH sums and push
//! the fluid.

pub use liu2003::{LennardJones, LjCutoff};

use super::pressure::SphNeighbours;
use super::{method_family, Check};
use crate::sim::eos::EquationOfState;
use crate::sim::kernel::Kernel;
use crate::sim::real::Real;
use crate::sim::vector::Vector;

/// A wall method.
pub trait WallMethod<const D: usize, R: Real = f64>: Check + Send + Sync {
    /// True when wall particles take part in the SPH sums (density, pressure, viscosity) as
    /// particles; false when they only push fluid with a force of their own.
    const SPH_WALLS: bool;
    /// True when wall particles evolve their density by the continuity equation and take
    /// pressure from the equation of state.
    const DYNAMIC: bool = false;
    /// Sets the wall particles' pressure and density after the fluid's pressures are known
    /// (by default they keep their own).
    #[inline(always)]
    fn wall_state<K: Kernel<D, R>>(_k: &K, _walls: &mut WallState<'_, D, R>) {}
}

/// What [`WallMethod::wall_state`] reads and writes.
pub struct WallState<'a, const D: usize, R: Real = f64> {
    /// The neighbourhoods.
    pub sph: SphNeighbours<'a, D, R>,
    /// Body force per unit mass (m/s^2).
    pub gravity: Vector<D, R>,
    /// The equation of state, for the wall density.
    pub eos: EquationOfState,
    /// The rest density of the walls (the first fluid's).
    pub rest_density: R,
    /// Densities, written for wall particles.
    pub rho: &'a mut [R],
    /// Pressures, written for wall particles.
    pub p: &'a mut [R],
    /// A buffer of one value per particle.
    pub scratch: &'a mut [R],
}

method_family! {
    /// Walls (`method.boundary`); default `adami2012`. Only used when the scene has walls.
    enum Boundary: WallMethod, BoundaryVisitor {
        liu2003::Liu2003,
        crespo2007::Crespo2007,
        adami2012::Adami2012,
    }
}

impl Boundary {
    /// True when wall particles take part in the SPH sums (see [`WallMethod::SPH_WALLS`]).
    pub fn walls_are_particles(&self) -> bool {
        self.constants().0
    }

    /// True for dynamic wall particles (see [`WallMethod::DYNAMIC`]).
    pub fn dynamic(&self) -> bool {
        self.constants().1
    }

    /// `(SPH_WALLS, DYNAMIC)` of the method (constants that do not depend on the dimension).
    fn constants(&self) -> (bool, bool) {
        struct Constants;
        impl BoundaryVisitor<2> for Constants {
            type Output = (bool, bool);
            fn visit<M: WallMethod<2>>(self, _: &M) -> (bool, bool) {
                (M::SPH_WALLS, M::DYNAMIC)
            }
        }
        self.visit(Constants)
    }
}

impl Default for Boundary {
    fn default() -> Self {
        Boundary::Adami2012(Adami2012 {})
    }
}
