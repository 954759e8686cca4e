//! The evaluation of (weakly compressible) SPH at the current positions and velocities: the
//! neighbour lists (rebuilt when stale), density by summation, pressure from the equation of state, wall state, then one
//! fused pair loop for accelerations and density rates. Both pair loops compute each pair
//! inside a block of consecutive particles once and give the one-sided loops' sums to the bit
//! (see `PairLoop::block`).
//!
//! The evaluation is built once per simulation ([`build`]) as a [`Forces`] value whose type
//! names the kernel, the pressure force and the viscosity, so the pair loop is monomorphised
//! for the combination the definition selects (7 kernels x 4 pressures x 5 viscosities). The
//! density rate, the density diffusion and the kind of walls are loop-invariant flags of the
//! evaluation; the summation pass and the wall state are chosen once per evaluation.

use super::domain::Domain;
use super::forces::boundary::{Boundary, BoundaryVisitor, WallMethod, WallState};
use super::forces::density::{continuity, molteni_colagrossi2009, summation_pass};
use super::forces::density::{Density, DensityMethod, DensityVisitor};
use super::forces::pressure::{Pressure, PressureForce, PressureVisitor, SphNeighbours};
use super::forces::viscosity::{Inviscid, ViscosityVisitor, ViscousForce};
use super::forces::{Fields, Pair, Resolve};
use super::kernel::{CubicSpline, Kernel, KernelKind, WendlandC2};
use super::method::{LennardJones, Method};
use super::neighbours::{CellGrid, NeighbourList, WallLists};
use super::parallel::pair_block_len;
use super::particles::Particles;
use super::real::Real;
use super::step::Params;
use super::vector::Vector;
use super::MIN_CHUNK;
use rayon::prelude::*;

/// The evaluation's buffers besides the particle state: the cell grid and per-particle
/// values of the last evaluation. Allocated once, so a warm step allocates nothing.
pub struct Work<const D: usize, R: Real = f64> {
    /// The cell grid, for the interaction radius plus the lists' skin.
    pub grid: CellGrid<D, R>,
    /// The neighbour lists, built from the grid.
    pub list: NeighbourList<D, R>,
    /// Near-pressures of the report's Clavet force (and of Clavet's relaxation).
    pub near: Vec<R>,
    /// Scratch values per particle (the extrapolated wall pressures).
    pub scratch: Vec<R>,
    /// Volumes `m/ρ` of the last evaluation.
    pub vol: Vec<R>,
    /// `p/ρ^2` of the last evaluation.
    pub p_rho2: Vec<R>,
    /// `1/m` of the last evaluation.
    pub inv_mass: Vec<R>,
    /// Neighbour counts (self excluded) of the last evaluation.
    pub neighbours: Vec<u32>,
}

impl<const D: usize, R: Real> Work<D, R> {
    /// Buffers for `n` particles in `domain`, for interactions up to `radius` with neighbour
    /// lists of skin `skin` (m).
    pub fn new(domain: &Domain<D>, radius: f64, skin: f64, n: usize) -> Self {
        let grid = CellGrid::new(domain, radius + skin);
        Work {
            list: NeighbourList::new(&grid, radius, skin),
            grid,
            near: vec![R::ZERO; n],
            scratch: vec![R::ZERO; n],
            vol: vec![R::ZERO; n],
            p_rho2: vec![R::ZERO; n],
            inv_mass: vec![R::ZERO; n],
            neighbours: vec![0; n],
        }
    }
}

/// An evaluation of the accelerations and density rates.
pub trait Evaluate<const D: usize, R: Real = f64>: Send + Sync {
    /// Sorts by cell and computes density (summation), pressure, wall state, accelerations
    /// and density rates at the current positions and velocities.
    fn evaluate(&self, particles: &mut Particles<D, R>, work: &mut Work<D, R>, params: &Params<D>) {
        let block = pair_block_len(particles.len());
        self.evaluate_blocked(particles, work, params, Some(block));
    }

    /// [`Evaluate::evaluate`] with the pair loops (summation and forces) over blocks of
    /// `block` consecutive particles, each pair inside a block computed once, or with
    /// `None` over every pair from both of its sides: the sums are the same to the bit (the
    /// one-sided loops are the reference the blocks are tested against). The blocks are
    /// used only where the lists are [`NeighbourList::ascending_symmetric`].
    fn evaluate_blocked(
        &self,
        particles: &mut Particles<D, R>,
        work: &mut Work<D, R>,
        params: &Params<D>,
        block: Option<usize>,
    );
}

/// The evaluation in floating-point type `R` for kernel `K`, pressure force `P` and
/// viscosity `V`.
pub struct Forces<const D: usize, R: Real, K, P: PressureForce<D, R>, V: ViscousForce<D, R>> {
    kernel: K,
    pressure: P::Ready,
    viscosity: V::Ready,
    density: Density,
    boundary: Boundary,
    /// The density follows the continuity equation.
    continuity: bool,
    /// `δ h c0` of the density diffusion, when it is on.
    delta_h_c0: Option<R>,
    /// The scene has walls and they take part in the SPH sums.
    walls_sph: bool,
    /// Wall particles evolve their density (dynamic boundary particles).
    dynamic_walls: bool,
}

/// A floating-point type the evaluation is compiled for, and with which methods: `f64` with
/// every kernel, pressure force and viscosity (7 x 4 x 5 pair loops per dimension); `f32`
/// with the kernels and pressure forces of [`F32_KERNELS`] and [`F32_PRESSURES`] (and every
/// viscosity: 2 x 2 x 5), so that the second precision adds a seventh of the first's pair
/// loops to the compile, not as many again.
///
/// [`F32_KERNELS`]: super::method::Precision::F32_KERNELS
/// [`F32_PRESSURES`]: super::method::Precision::F32_PRESSURES
pub trait Compiled: Real {
    /// Builds the evaluation of `method` in this type (see [`build`]).
    fn build<const D: usize>(
        method: &Method,
        params: &Params<D>,
        has_walls: bool,
    ) -> Box<dyn Evaluate<D, Self>>;
}

impl Compiled for f64 {
    fn build<const D: usize>(
        method: &Method,
        params: &Params<D>,
        has_walls: bool,
    ) -> Box<dyn Evaluate<D>> {
        let (resolve, common) = parts(method, params, has_walls);
        let (kind, h) = (method.kernel, params.h);
        crate::with_kernel!(kind, D, f64, h, |k| method.pressure.visit(ByPressure {
            kernel: k,
            method,
            resolve: &resolve,
            common,
        }))
    }
}

impl Compiled for f32 {
    /// # Panics
    /// For a kernel or pressure force `f32` is not compiled with ([`Method::validate`]
    /// refuses those definitions).
    fn build<const D: usize>(
        method: &Method,
        params: &Params<D>,
        has_walls: bool,
    ) -> Box<dyn Evaluate<D, f32>> {
        let (resolve, common) = parts(method, params, has_walls);
        let h = params.h;
        match method.kernel {
            KernelKind::WendlandC2 => {
                f32_by_pressure(WendlandC2::new::<D>(h), method, &resolve, common)
            }
            KernelKind::CubicSpline => {
                f32_by_pressure(CubicSpline::new::<D>(h), method, &resolve, common)
            }
            other => panic!("f32 is not compiled with the kernel {other:?} (validated)"),
        }
    }
}

/// The `f32` evaluation with kernel `k`, for the pressure forces of
/// [`super::method::Precision::F32_PRESSURES`].
fn f32_by_pressure<const D: usize, K: Kernel<D, f32> + 'static>(
    kernel: K,
    method: &Method,
    resolve: &Resolve,
    common: Common<f32>,
) -> Box<dyn Evaluate<D, f32>> {
    let by = ByPressure {
        kernel,
        method,
        resolve,
        common,
    };
    match &method.pressure {
        Pressure::Monaghan1992(p) => PressureVisitor::<D, f32>::visit(by, p),
        Pressure::SolenthalerPajarola2008(p) => PressureVisitor::<D, f32>::visit(by, p),
        other => panic!("f32 is not compiled with the pressure {other:?} (validated)"),
    }
}

/// Builds the evaluation of `method` (any integrator but the relaxation and creeping flow,
/// which have their own) in the floating-point type `R`; `has_walls` tells whether the scene
/// has wall particles.
pub fn build<const D: usize, R: Compiled>(
    method: &Method,
    params: &Params<D>,
    has_walls: bool,
) -> Box<dyn Evaluate<D, R>> {
    R::build(method, params, has_walls)
}

/// What [`Forces`] resolves independently of its kernel, pressure and viscosity types.
fn parts<'a, const D: usize, R: Real>(
    method: &Method,
    params: &'a Params<D>,
    has_walls: bool,
) -> (Resolve<'a>, Common<R>) {
    let support = method.kernel.support_factor() * params.h;
    let resolve = Resolve {
        h: params.h,
        support,
        c0: params.c0,
        rest_density: &params.rest_density,
        viscosity: &params.viscosity,
    };
    let common = Common {
        density: method.density.clone(),
        boundary: method.boundary.clone(),
        continuity: method.density.is_rate(),
        delta_h_c0: method
            .density_diffusion
            .map(|d| R::of(d.delta() * params.h * params.c0)),
        walls_sph: has_walls && method.boundary.walls_are_particles(),
        dynamic_walls: method.boundary.dynamic(),
    };
    (resolve, common)
}

/// The parts of [`Forces`] that do not depend on its type parameters.
struct Common<R> {
    density: Density,
    boundary: Boundary,
    continuity: bool,
    delta_h_c0: Option<R>,
    walls_sph: bool,
    dynamic_walls: bool,
}

struct ByPressure<'a, R, K> {
    kernel: K,
    method: &'a Method,
    resolve: &'a Resolve<'a>,
    common: Common<R>,
}

impl<const D: usize, R: Real, K: Kernel<D, R> + 'static> PressureVisitor<D, R>
    for ByPressure<'_, R, K>
{
    type Output = Box<dyn Evaluate<D, R>>;
    fn visit<P: PressureForce<D, R>>(self, p: &P) -> Self::Output {
        let by_viscosity = ByViscosity::<D, R, K, P> {
            kernel: self.kernel,
            pressure: p.resolve(self.resolve),
            resolve: self.resolve,
            common: self.common,
        };
        match &self.method.viscosity {
            Some(v) => v.visit(by_viscosity),
            None => by_viscosity.visit(&Inviscid),
        }
    }
}

struct ByViscosity<'a, const D: usize, R: Real, K, P: PressureForce<D, R>> {
    kernel: K,
    pressure: P::Ready,
    resolve: &'a Resolve<'a>,
    common: Common<R>,
}

impl<const D: usize, R: Real, K: Kernel<D, R> + 'static, P: PressureForce<D, R>>
    ViscosityVisitor<D, R> for ByViscosity<'_, D, R, K, P>
{
    type Output = Box<dyn Evaluate<D, R>>;
    fn visit<V: ViscousForce<D, R>>(self, v: &V) -> Self::Output {
        let c = self.common;
        Box::new(Forces::<D, R, K, P, V> {
            kernel: self.kernel,
            pressure: self.pressure,
            viscosity: v.resolve(self.resolve),
            density: c.density,
            boundary: c.boundary,
            continuity: c.continuity,
            delta_h_c0: c.delta_h_c0,
            walls_sph: c.walls_sph,
            dynamic_walls: c.dynamic_walls,
        })
    }
}

/// Runs the summation pass of the concrete density method (with the near-pressure, when the
/// pressure force has one).
struct SumPass<'a, 'b, K, const D: usize, R: Real> {
    kernel: &'a K,
    sph: &'a SphNeighbours<'b, D, R>,
    rho: &'a mut [R],
    near: &'a mut [R],
    near_coef: Option<R>,
    block: Option<usize>,
}

impl<const D: usize, R: Real, K: Kernel<D, R>> DensityVisitor<D, R> for SumPass<'_, '_, K, D, R> {
    type Output = ();
    fn visit<M: DensityMethod<D, R>>(self, _: &M) {
        let (rho, near) = (self.rho, self.near);
        summation_pass::<D, R, M, K>(self.kernel, self.sph, rho, near, self.near_coef, self.block);
    }
}

/// Runs the wall-state pass of the concrete wall method.
struct WallPass<'a, 'b, K, const D: usize, R: Real> {
    kernel: &'a K,
    state: WallState<'b, D, R>,
}

impl<const D: usize, R: Real, K: Kernel<D, R>> BoundaryVisitor<D, R> for WallPass<'_, '_, K, D, R> {
    type Output = ();
    fn visit<M: WallMethod<D, R>>(mut self, _: &M) {
        M::wall_state(self.kernel, &mut self.state);
    }
}

impl<const D: usize, R: Real, K, P, V> Evaluate<D, R> for Forces<D, R, K, P, V>
where
    K: Kernel<D, R>,
    P: PressureForce<D, R>,
    V: ViscousForce<D, R>,
{
    fn evaluate_blocked(
        &self,
        particles: &mut Particles<D, R>,
        work: &mut Work<D, R>,
        par: &Params<D>,
        block: Option<usize>,
    ) {
        // Only dynamic boundary particles read their wall neighbours.
        let walls = if self.dynamic_walls {
            WallLists::All
        } else {
            WallLists::FluidOnly
        };
        work.list.update(&mut work.grid, particles, walls);
        let k = &self.kernel;
        let list = &work.list;
        let block = block.filter(|_| list.ascending_symmetric());
        let Particles {
            pos,
            vel,
            mass,
            rho,
            p,
            kind,
            acc,
            drho,
            ..
        } = particles;
        let (pos, vel, mass, kind) = (&pos[..], &vel[..], &mass[..], &kind[..]);
        let sph = SphNeighbours {
            list,
            pos,
            kind,
            mass,
            walls_sph: self.walls_sph,
        };
        self.density.visit(SumPass {
            kernel: k,
            sph: &sph,
            rho,
            near: &mut work.near,
            near_coef: P::near(&self.pressure),
            block,
        });
        // Pressure from the equation of state (fluid, and dynamic boundary particles).
        let dynamic_walls = self.dynamic_walls;
        let rho_r = &rho[..];
        p.par_iter_mut()
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(i, p_i)| {
                if kind[i].is_fluid() {
                    let rho0 = R::of(par.rest_density[kind[i].index()]);
                    *p_i = par.eos.pressure(rho_r[i], rho0);
                } else if dynamic_walls {
                    let rho0 = R::of(par.rest_density[0]);
                    *p_i = par.eos.pressure(rho_r[i], rho0).max(R::ZERO);
                }
            });
        if self.walls_sph {
            self.boundary.visit(WallPass {
                kernel: k,
                state: WallState {
                    sph,
                    gravity: par.gravity.cast(),
                    eos: par.eos,
                    rest_density: R::of(par.rest_density[0]),
                    rho,
                    p,
                    scratch: &mut work.scratch,
                },
            });
        }
        // Per-particle factors first, so the pair loop divides only where a pair quantity
        // needs it.
        let (p, rho) = (&p[..], &rho[..]);
        work.vol
            .par_iter_mut()
            .zip(work.p_rho2.par_iter_mut())
            .zip(work.inv_mass.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(i, ((vol, p_rho2), inv_mass))| {
                *vol = mass[i] / rho[i];
                *p_rho2 = p[i] / (rho[i] * rho[i]);
                *inv_mass = R::ONE / mass[i];
            });
        let f = Fields {
            mass,
            inv_mass: &work.inv_mass,
            rho,
            p,
            kind,
            vol: &work.vol,
            p_rho2: &work.p_rho2,
            near: &work.near,
            vel,
        };
        let pairs = PairLoop::<D, R, K, P, V> {
            kernel: k,
            pressure: &self.pressure,
            viscosity: &self.viscosity,
            f,
            pos,
            list,
            g: par.gravity.cast(),
            eta2: R::of(0.01 * par.h * par.h),
            continuity: self.continuity,
            delta_h_c0: self.delta_h_c0,
            walls_sph: self.walls_sph,
            dynamic_walls,
            lj: par.lj,
        };
        if let Some(len) = block {
            // Each pair inside a block computed once; the sums do not depend on the blocks
            // (see `PairLoop::block`).
            acc.par_chunks_mut(len)
                .zip(drho.par_chunks_mut(len))
                .zip(work.neighbours.par_chunks_mut(len))
                .enumerate()
                .for_each(|(b, ((acc, drho), count))| pairs.block(b * len, acc, drho, count));
        } else {
            acc.par_iter_mut()
                .zip(drho.par_iter_mut())
                .zip(work.neighbours.par_iter_mut())
                .enumerate()
                .with_min_len(MIN_CHUNK)
                .for_each(|(i, ((acc_i, drho_i), count))| pairs.one_sided(i, acc_i, drho_i, count));
        }
    }
}

/// The fused pair loop of an evaluation: accelerations, density rates and neighbour counts
/// from the neighbour lists, for kernel `K`, pressure force `P` and viscosity `V`.
struct PairLoop<'a, const D: usize, R: Real, K, P: PressureForce<D, R>, V: ViscousForce<D, R>> {
    kernel: &'a K,
    pressure: &'a P::Ready,
    viscosity: &'a V::Ready,
    f: Fields<'a, D, R>,
    pos: &'a [Vector<D, R>],
    list: &'a NeighbourList<D, R>,
    g: Vector<D, R>,
    /// `η^2 = 0.01 h^2`.
    eta2: R,
    continuity: bool,
    delta_h_c0: Option<R>,
    walls_sph: bool,
    dynamic_walls: bool,
    lj: Option<LennardJones>,
}

impl<const D: usize, R: Real, K, P, V> PairLoop<'_, D, R, K, P, V>
where
    K: Kernel<D, R>,
    P: PressureForce<D, R>,
    V: ViscousForce<D, R>,
{
    /// The pressure's and the viscosity's quantities of fluid particle `i`.
    #[inline(always)]
    fn own(&self, i: usize) -> (P::Own, V::Own) {
        (
            P::own(self.pressure, i, &self.f),
            V::own(self.viscosity, i, &self.f),
        )
    }

    /// The pair `(i, j)` at difference `r_ij` with `|r_ij|^2 = r2`.
    #[inline(always)]
    fn pair(&self, i: usize, j: usize, rij: Vector<D, R>, r2: R) -> Pair<D, R> {
        let r = r2.sqrt();
        let dw_r = self.kernel.dw_over_r(r);
        Pair {
            j,
            rij,
            r2,
            r,
            inv_r: R::ONE / r,
            grad: rij * dw_r,
            r_dot_grad: r2 * dw_r,
            inv_r2_eta2: R::ONE / (r2 + self.eta2),
            vij: self.f.vel[i] - self.f.vel[j],
        }
    }

    /// Adds the pair's terms to fluid particle `i`'s density rate `d` and acceleration `a`,
    /// in the order of the one-sided loop: continuity, diffusion; pressure, viscosity.
    #[inline(always)]
    fn add(
        &self,
        i: usize,
        own: &(P::Own, V::Own),
        pair: &Pair<D, R>,
        a: &mut Vector<D, R>,
        d: &mut R,
    ) {
        let (f, j) = (&self.f, pair.j);
        if self.continuity {
            *d += continuity::rate(f.rho[i], f.vol[j], pair.vij, pair.grad);
            if let Some(dhc) = self.delta_h_c0 {
                if f.kind[i] == f.kind[j] {
                    *d += molteni_colagrossi2009::rate(
                        dhc,
                        f.rho[i],
                        f.rho[j],
                        f.vol[j],
                        pair.r_dot_grad,
                        pair.inv_r2_eta2,
                    );
                }
            }
        }
        *a += P::accel(self.pressure, &own.0, f, pair);
        if V::ACTIVE {
            *a += V::accel(self.viscosity, &own.1, f, pair);
        }
    }

    /// The pair's terms added to fluid particle `i`'s density rate `d_i` and acceleration
    /// `a_i` and to fluid particle `pair.j`'s `d_j` and `a_j`: to the bit [`PairLoop::add`]
    /// for `i` and for the reversed pair for `j`, with what the two sides share computed once.
    #[inline(always)]
    fn add_both(
        &self,
        (i, own_i): (usize, &(P::Own, V::Own)),
        own_j: &(P::Own, V::Own),
        pair: &Pair<D, R>,
        (a_i, d_i): (&mut Vector<D, R>, &mut R),
        (a_j, d_j): (&mut Vector<D, R>, &mut R),
    ) {
        let (f, j) = (&self.f, pair.j);
        if self.continuity {
            let (ci, cj) = continuity::rates(
                (f.rho[i], f.vol[i]),
                (f.rho[j], f.vol[j]),
                pair.vij,
                pair.grad,
            );
            *d_i += ci;
            *d_j += cj;
            if let Some(dhc) = self.delta_h_c0 {
                if f.kind[i] == f.kind[j] {
                    let (di, dj) = molteni_colagrossi2009::rates(
                        dhc,
                        (f.rho[i], f.vol[i]),
                        (f.rho[j], f.vol[j]),
                        pair.r_dot_grad,
                        pair.inv_r2_eta2,
                    );
                    *d_i += di;
                    *d_j += dj;
                }
            }
        }
        let (pi, pj) = P::accel_both(self.pressure, &own_i.0, &own_j.0, f, pair, i);
        *a_i += pi;
        *a_j += pj;
        if V::ACTIVE {
            let (vi, vj) = V::accel_both(self.viscosity, &own_i.1, &own_j.1, f, pair, i);
            *a_i += vi;
            *a_j += vj;
        }
    }

    /// Neighbour `j`'s terms in fluid particle `i`'s sums (`n` counts the SPH neighbours):
    /// nothing for `i` itself or a coincident particle; the Lennard-Jones push of a wall
    /// particle when walls take no part in SPH sums.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn neighbour(
        &self,
        i: usize,
        own: &(P::Own, V::Own),
        j: usize,
        rij: Vector<D, R>,
        r2: R,
        a: &mut Vector<D, R>,
        d: &mut R,
        n: &mut u32,
    ) {
        if j == i || r2 == R::ZERO {
            return;
        }
        if !self.f.kind[j].is_fluid() && !self.walls_sph {
            if let Some(lj) = self.lj {
                *a += lj.accel(rij, r2.sqrt());
            }
            return;
        }
        *n += 1;
        let pair = self.pair(i, j, rij, r2);
        self.add(i, own, &pair, a, d);
    }

    /// The density rate of wall particle `i` (a dynamic boundary particle), over its list.
    fn wall_rate(&self, i: usize, drho_i: &mut R, count: &mut u32) {
        let (f, k) = (&self.f, self.kernel);
        let rho_i = f.rho[i];
        let mut n = 0u32;
        self.list.for_each_neighbour(self.pos, i, |j, rij, r2| {
            if j == i || r2 == R::ZERO || !f.kind[j].is_fluid() && !self.walls_sph {
                return;
            }
            n += 1;
            let grad = rij * k.dw_over_r(r2.sqrt());
            *drho_i += continuity::rate(rho_i, f.vol[j], f.vel[i] - f.vel[j], grad);
        });
        *count = n;
    }

    /// Particle `i`'s sums over its whole list, every pair seen from `i`'s side.
    fn one_sided(&self, i: usize, acc_i: &mut Vector<D, R>, drho_i: &mut R, count: &mut u32) {
        *acc_i = Vector::ZERO;
        *drho_i = R::ZERO;
        if !self.f.kind[i].is_fluid() {
            if self.dynamic_walls && self.continuity {
                self.wall_rate(i, drho_i, count);
            }
            return;
        }
        let own = self.own(i);
        let (mut a, mut d, mut n) = (self.g, R::ZERO, 0u32);
        self.list.for_each_neighbour(self.pos, i, |j, rij, r2| {
            self.neighbour(i, &own, j, rij, r2, &mut a, &mut d, &mut n)
        });
        *acc_i = a;
        *drho_i = d;
        *count = n;
    }

    /// The sums of particles `lo..lo + acc.len()` (a block), with each pair of particles
    /// inside the block computed once and added to both sums (for lists that are
    /// [`NeighbourList::ascending_symmetric`]).
    ///
    /// Seen from `j`, the pair `(i, j)` has the difference `-r_ij`, the same `r`, `-∇_i W_ij`
    /// and `-v_ij`: every term is the one `j`'s own loop computes, to the bit (the terms are
    /// written as products of these). The order of each sum is kept too. A list is in
    /// increasing index, so particle `i`'s sum over it runs through the neighbours below
    /// the block, those in the block below `i`, then those above `i`: the first are added
    /// first (a pass over the block), the second arrive from the lower particles' own
    /// passes, which run in increasing index before `i`'s, and the third are `i`'s pass.
    /// Every sum is therefore the one-sided loop's, bit for bit, for any block boundaries
    /// and thread count; a pair crossing a boundary is computed from both sides. A wall
    /// particle adds its terms to the fluid sums above it in its block the same way.
    fn block(&self, lo: usize, acc: &mut [Vector<D, R>], drho: &mut [R], count: &mut [u32]) {
        let hi = lo + acc.len();
        let kind = self.f.kind;
        for (s, kind_i) in kind[lo..hi].iter().enumerate() {
            let i = lo + s;
            acc[s] = Vector::ZERO;
            drho[s] = R::ZERO;
            if kind_i.is_fluid() {
                let own = self.own(i);
                let (mut a, mut d, mut n) = (self.g, R::ZERO, 0u32);
                self.list
                    .for_each_neighbour_between(self.pos, i, 0, lo, |j, rij, r2| {
                        self.neighbour(i, &own, j, rij, r2, &mut a, &mut d, &mut n)
                    });
                (acc[s], drho[s], count[s]) = (a, d, n);
            }
        }
        for i in lo..hi {
            let s = i - lo;
            if !kind[i].is_fluid() {
                if self.dynamic_walls && self.continuity {
                    self.wall_rate(i, &mut drho[s], &mut count[s]);
                }
                self.list
                    .for_each_neighbour_between(self.pos, i, i + 1, hi, |j, rij, r2| {
                        if kind[j].is_fluid() {
                            let t = j - lo;
                            let own_j = self.own(j);
                            self.neighbour(
                                j,
                                &own_j,
                                i,
                                -rij,
                                r2,
                                &mut acc[t],
                                &mut drho[t],
                                &mut count[t],
                            );
                        }
                    });
                continue;
            }
            let own = self.own(i);
            let (mut a, mut d, mut n) = (acc[s], drho[s], count[s]);
            self.list
                .for_each_neighbour_between(self.pos, i, i + 1, usize::MAX, |j, rij, r2| {
                    if j < hi && r2 != R::ZERO && kind[j].is_fluid() {
                        n += 1;
                        let pair = self.pair(i, j, rij, r2);
                        let t = j - lo;
                        let own_j = self.own(j);
                        self.add_both(
                            (i, &own),
                            &own_j,
                            &pair,
                            (&mut a, &mut d),
                            (&mut acc[t], &mut drho[t]),
                        );
                        count[t] += 1;
                    } else {
                        self.neighbour(i, &own, j, rij, r2, &mut a, &mut d, &mut n);
                    }
                });
            (acc[s], drho[s], count[s]) = (a, d, n);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::Physics;
    use crate::scene::Scene;
    use crate::setup::build_in as setup;
    use crate::sim::stability::Limits;

    /// The evaluation's sums after `steps` steps of `method` on a small dam break in `R`, with
    /// the pair loops over blocks of `block` particles (`None`: one-sided), as bits.
    fn sums<R: Compiled>(method: &str, steps: usize) -> Vec<Vec<u64>> {
        let scene: Scene = toml::from_str("kind = \"dam_break\"\nspacing = 0.05").unwrap();
        let method: Method = toml::from_str(method).unwrap();
        method.validate().unwrap();
        let limits = Limits::default();
        let mut s = setup::<2, R>(&scene, &method, &Physics::default(), &limits, 1).sim;
        for _ in 0..steps {
            s.advance().unwrap();
        }
        let forces = build(&s.method, &s.params, true);
        let n = s.particles.len();
        let mut out = Vec::new();
        for block in [None, Some(1), Some(7), Some(100), Some(n)] {
            forces.evaluate_blocked(&mut s.particles, &mut s.work, &s.params, block);
            let p = &s.particles;
            let mut bits: Vec<u64> = p.acc.iter().flat_map(|a| a.0.map(R::bits)).collect();
            bits.extend(p.drho.iter().chain(&p.rho).chain(&p.p).map(|x| x.bits()));
            bits.extend(s.work.near.iter().map(|x| x.bits()));
            bits.extend(s.work.neighbours.iter().map(|&c| u64::from(c)));
            out.push(bits);
        }
        out
    }

    /// Blocked pair loops give the one-sided loops' sums to the bit, for any block length:
    /// WCSPH with Adami walls (the bench's method), dynamic boundary particles (walls with
    /// density rates) and the report's method (summation, near-pressure, Lennard-Jones walls),
    /// the first two in `f64` and in `f32` (the argument holds for any IEEE type).
    #[test]
    fn blocked_pair_loops_give_the_one_sided_sums() {
        let wcsph = "kernel = \"wendland_c2\"\nh_factor = 1.3\ndensity = \"continuity\"\n\
                     density_diffusion = { molteni_colagrossi2009 = { delta = 0.1 } }\n\
                     viscosity = { monaghan1992 = { alpha = 0.01 } }\nintegrator = \"symplectic\"";
        let dynamic = format!("{wcsph}\nboundary = \"crespo2007\"");
        let report = "kernel = \"poly6\"\nh_factor = 3.2\ndensity = \"summation\"\n\
                      eos = { linear = { k = 2e-3 } }\n\
                      pressure = { clavet2005 = { k_near = 1e-10 } }\n\
                      viscosity = { clavet2005 = { sigma = 4e-3, beta = 0.0 } }\n\
                      boundary = { liu2003 = { d = 100.0 } }\nintegrator = \"forward_euler\"\n\
                      time_step = { fixed = { dt = 1e-4 } }";
        // The report's kernel and pressure force are compiled in f64 only.
        for (method, f32_too) in [(wcsph, true), (&dynamic, true), (report, false)] {
            let mut runs = vec![("f64", sums::<f64>(method, 30))];
            if f32_too {
                runs.push(("f32", sums::<f32>(method, 30)));
            }
            for (precision, all) in runs {
                for (k, other) in all.iter().enumerate().skip(1) {
                    assert!(
                        all[0] == *other,
                        "{method} in {precision}: blocks #{k} differ from one-sided"
                    );
                }
            }
        }
    }

    /// Every definition `precision = "f32"` passes validation with builds its evaluation:
    /// the kernels and pressure forces `Method::validate` allows are those `f32` is compiled
    /// with (two each), and the others are refused before a run.
    #[test]
    fn f32_builds_every_kernel_and_pressure_it_is_validated_for() {
        let scene: Scene = toml::from_str("kind = \"dam_break\"\nspacing = 0.1").unwrap();
        let limits = Limits::default();
        let params = setup::<2, f64>(&scene, &Method::default(), &Physics::default(), &limits, 1)
            .sim
            .params;
        let pressures = [
            "standard",
            "monaghan1992",
            "solenthaler_pajarola2008",
            "clavet2005",
        ];
        let mut valid = 0;
        for kernel in KernelKind::ALL {
            for pressure in pressures {
                let tag = crate::sim::method::tag_of(&kernel);
                let text =
                    format!("kernel = \"{tag}\"\npressure = \"{pressure}\"\nprecision = \"f32\"");
                let method: Method = toml::from_str(&text).unwrap();
                match method.validate() {
                    Ok(()) => {
                        build::<2, f32>(&method, &params, true);
                        build::<3, f32>(&method, &params_3d(&params), true);
                        valid += 1;
                    }
                    Err(e) => assert!(e.starts_with("method.precision"), "{text}: {e}"),
                }
            }
        }
        assert_eq!(valid, 4);
    }

    /// `params` with a third dimension (gravity along y).
    fn params_3d(p: &Params<2>) -> Params<3> {
        Params {
            gravity: Vector([p.gravity[0], p.gravity[1], 0.0]),
            spacing: p.spacing,
            h: p.h,
            c0: p.c0,
            rest_density: p.rest_density.clone(),
            viscosity: p.viscosity.clone(),
            eos: p.eos,
            lj: p.lj,
            mirrors: Vec::new(),
            sedimentation: None,
        }
    }
}
