//! Particle storage as a struct of arrays, kept in cell order by the neighbour search.

use super::real::Real;
use super::vector::Vector;

/// What a particle is: a fluid of some type (0, 1, ...) or an immovable boundary particle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Kind(pub u8);

impl Kind {
    /// Immovable wall particles.
    pub const BOUNDARY: Kind = Kind(u8::MAX);

    /// Fluid of type `n` (0 = the first or only fluid, 1 = the second).
    pub const fn fluid(n: u8) -> Kind {
        Kind(n)
    }

    /// True for fluid particles.
    #[inline(always)]
    pub fn is_fluid(self) -> bool {
        self.0 != u8::MAX
    }

    /// The fluid index (0, 1, ...); meaningless for boundary particles.
    #[inline(always)]
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// All particle state, one array per field. Index `i` in every array is the same particle;
/// the order is permuted by [`crate::sim::neighbours::CellGrid::sort`] to follow the cells.
/// The real fields are of the run's precision `R` (`method.precision`; `f64` unless named).
#[derive(Clone, Debug, Default)]
pub struct Particles<const D: usize, R: Real = f64> {
    /// Position (m).
    pub pos: Vec<Vector<D, R>>,
    /// Velocity (m/s).
    pub vel: Vec<Vector<D, R>>,
    /// Mass (kg, or kg/m in 2-D).
    pub mass: Vec<R>,
    /// Density (kg/m^D).
    pub rho: Vec<R>,
    /// Pressure (Pa).
    pub p: Vec<R>,
    /// Fluid type or boundary.
    pub kind: Vec<Kind>,
    /// Stable identity: the index at creation, unchanged by sorting.
    pub id: Vec<u32>,
    /// Acceleration of the last force evaluation (m/s^2), carried between leapfrog steps.
    pub acc: Vec<Vector<D, R>>,
    /// Density rate of the last evaluation (kg/m^D/s), carried between leapfrog steps.
    pub drho: Vec<R>,
    /// Velocity at the start of a step (m/s), kept by the symplectic integrator.
    pub vel_start: Vec<Vector<D, R>>,
    /// Density at the start of a step, kept by the symplectic integrator.
    pub rho_start: Vec<R>,
    /// Position at the start of a step, kept by the Clavet (2005) relaxation.
    pub pos_start: Vec<Vector<D, R>>,
}

impl<const D: usize, R: Real> Particles<D, R> {
    /// Number of particles, boundary included.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Appends one particle at rest with density `rho`.
    pub fn push(&mut self, pos: Vector<D, R>, mass: R, rho: R, kind: Kind) {
        self.id.push(self.pos.len() as u32);
        self.pos.push(pos);
        self.vel.push(Vector::ZERO);
        self.mass.push(mass);
        self.rho.push(rho);
        self.p.push(R::ZERO);
        self.kind.push(kind);
        self.acc.push(Vector::ZERO);
        self.drho.push(R::ZERO);
        self.vel_start.push(Vector::ZERO);
        self.rho_start.push(rho);
        self.pos_start.push(pos);
    }

    /// The particles with every real field rounded to the floating-point type `S` (exact
    /// when `S` is at least as wide as `R`).
    pub fn cast<S: Real>(&self) -> Particles<D, S> {
        let v = |f: &[Vector<D, R>]| f.iter().map(|x| x.cast()).collect();
        let r = |f: &[R]| f.iter().map(|&x| S::of(x.f64())).collect();
        Particles {
            pos: v(&self.pos),
            vel: v(&self.vel),
            mass: r(&self.mass),
            rho: r(&self.rho),
            p: r(&self.p),
            kind: self.kind.clone(),
            id: self.id.clone(),
            acc: v(&self.acc),
            drho: r(&self.drho),
            vel_start: v(&self.vel_start),
            rho_start: r(&self.rho_start),
            pos_start: v(&self.pos_start),
        }
    }

    /// Number of fluid particles.
    pub fn n_fluid(&self) -> usize {
        self.kind.iter().filter(|k| k.is_fluid()).count()
    }

    /// Reorders every field by `perm` (new index `n` takes old index `perm[n]`), one field at
    /// a time through `spare`, whose buffers it trades with the fields': a sort holds one
    /// field's copy (`vectors`, 8 D bytes per particle) instead of a second set of particles.
    /// Once `spare` has grown to the particle count, a permutation allocates nothing.
    pub fn permute(&mut self, perm: &[u32], spare: &mut PermuteSpare<D, R>) {
        fn gather<T: Copy>(field: &mut Vec<T>, perm: &[u32], spare: &mut Vec<T>) {
            spare.clear();
            spare.extend(perm.iter().map(|&k| field[k as usize]));
            std::mem::swap(field, spare);
        }
        let PermuteSpare {
            vectors,
            reals,
            ids,
            kinds,
        } = spare;
        gather(&mut self.pos, perm, vectors);
        gather(&mut self.vel, perm, vectors);
        gather(&mut self.acc, perm, vectors);
        gather(&mut self.vel_start, perm, vectors);
        gather(&mut self.pos_start, perm, vectors);
        gather(&mut self.mass, perm, reals);
        gather(&mut self.rho, perm, reals);
        gather(&mut self.p, perm, reals);
        gather(&mut self.drho, perm, reals);
        gather(&mut self.rho_start, perm, reals);
        gather(&mut self.kind, perm, kinds);
        gather(&mut self.id, perm, ids);
    }

    /// Bytes the fields hold (their lengths: capacity reserved beyond a length is never
    /// written, so never resident).
    pub fn heap_bytes(&self) -> usize {
        fn b<T>(v: &[T]) -> usize {
            std::mem::size_of_val(v)
        }
        b(&self.pos)
            + b(&self.vel)
            + b(&self.acc)
            + b(&self.vel_start)
            + b(&self.pos_start)
            + b(&self.mass)
            + b(&self.rho)
            + b(&self.p)
            + b(&self.drho)
            + b(&self.rho_start)
            + b(&self.kind)
            + b(&self.id)
    }
}

/// The spare buffers of [`Particles::permute`], one per element type. `vectors` may be lent
/// by a caller that has a free `Vec<Vector<D, R>>` at sort time (the neighbour lists lend the
/// positions of their last build, which a rebuild overwrites anyway).
#[derive(Clone, Debug, Default)]
pub struct PermuteSpare<const D: usize, R: Real = f64> {
    /// Spare of the vector fields.
    pub vectors: Vec<Vector<D, R>>,
    /// Spare of the real fields.
    pub reals: Vec<R>,
    /// Spare of the identities.
    pub ids: Vec<u32>,
    /// Spare of the kinds.
    pub kinds: Vec<Kind>,
}

impl<const D: usize, R: Real> PermuteSpare<D, R> {
    /// Bytes the spares hold (their lengths, as [`Particles::heap_bytes`]).
    pub fn heap_bytes(&self) -> usize {
        std::mem::size_of_val(self.vectors.as_slice())
            + std::mem::size_of_val(self.reals.as_slice())
            + std::mem::size_of_val(self.ids.as_slice())
            + std::mem::size_of_val(self.kinds.as_slice())
    }
}
