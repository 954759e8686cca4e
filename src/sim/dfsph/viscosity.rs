//! Non-pressure forces of the DFSPH solver: gravity and Morris et al.'s (1997) explicit
//! viscosity, and the implicit viscosity of Weiler et al. (2018) solved by conjugate
//! gradients on the cached lists.

use super::lists::Lists;
use super::{Setup, MIN_CHUNK};
use crate::sim::particles::{Kind, Particles};
use crate::sim::vector::Vector;
use rayon::prelude::*;

/// Dynamic viscosity `μ = ν ρ0` of a particle's kind; a wall particle takes `mu_fluid`, the
/// viscosity of the fluid particle it meets.
#[inline(always)]
fn mu<const D: usize>(setup: &Setup<D>, kind: Kind, mu_fluid: f64) -> f64 {
    if kind.is_fluid() {
        setup.viscosity[kind.index()] * setup.rest_density[kind.index()]
    } else {
        mu_fluid
    }
}

/// Non-pressure accelerations into `p.acc`: gravity, and with an explicit viscosity Morris
/// et al.'s (1997) laminar term in volume form,
/// `a_i += Σ_j V_j (μ_i + μ_j)/ρ0_i (r_ij · ∇W_ij)/(r_ij² + 0.01 h²) v_ij`, a wall
/// particle at rest with the fluid particle's viscosity (no-slip), `V` the volumes.
pub(super) fn non_pressure<const D: usize>(
    lists: &Lists<D>,
    p: &mut Particles<D>,
    setup: &Setup<D>,
) {
    let g = setup.gravity;
    let Particles {
        pos,
        vel,
        kind,
        acc,
        ..
    } = p;
    let (pos, vel, kind) = (&pos[..], &vel[..], &kind[..]);
    if !setup.explicit_viscosity {
        for (a, k) in acc.iter_mut().zip(kind) {
            *a = if k.is_fluid() { g } else { Vector::ZERO };
        }
        return;
    }
    let eta2 = 0.01 * setup.h * setup.h;
    let domain = setup.domain;
    acc.par_iter_mut()
        .enumerate()
        .with_min_len(MIN_CHUNK)
        .for_each(|(i, a)| {
            if !kind[i].is_fluid() {
                *a = Vector::ZERO;
                return;
            }
            let mu_i = mu(setup, kind[i], 0.0);
            let mut sum = Vector::<D>::ZERO;
            for s in lists.range(i).chain(lists.wall_range(i)) {
                let j = lists.nbr[s] as usize;
                let rij = domain.delta(pos[i], pos[j]);
                // `lists.grad` holds `V_j ∇W_ij`.
                let f = (mu_i + mu(setup, kind[j], mu_i)) * rij.dot(lists.grad[s])
                    / (rij.norm2() + eta2);
                sum += (vel[i] - vel[j]) * f;
            }
            *a = g + sum / setup.rest_density[kind[i].index()];
        });
}

/// Work vectors of the conjugate-gradient solve, sized at the first step.
#[derive(Debug, Default)]
pub(super) struct Work<const D: usize> {
    b: Vec<Vector<D>>,
    r: Vec<Vector<D>>,
    z: Vec<Vector<D>>,
    d: Vec<Vector<D>>,
    q: Vec<Vector<D>>,
    diag: Vec<Vector<D>>,
}

/// `Σ_i a_i · b_i` in index order.
fn dot<const D: usize>(a: &[Vector<D>], b: &[Vector<D>]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x.dot(*y)).sum()
}

impl<const D: usize> Work<D> {
    /// Solves `(M - dt ∂F/∂v) v = M v*` for the velocities (`p.vel` holds `v*` on entry
    /// and the solution on return), `F` Weiler et al.'s viscous force (see
    /// [`super::ImplicitViscosity::Weiler2018`]); returns the iterations and the relative
    /// residual `|r|/|M v*|` left.
    pub fn solve(
        &mut self,
        lists: &Lists<D>,
        p: &mut Particles<D>,
        setup: &Setup<D>,
        dt: f64,
        tolerance: f64,
        max_iterations: u32,
    ) -> (u32, f64) {
        let n = p.len();
        for v in [
            &mut self.b,
            &mut self.r,
            &mut self.z,
            &mut self.d,
            &mut self.q,
            &mut self.diag,
        ] {
            v.resize(n, Vector::ZERO);
        }
        let op = Operator {
            lists,
            pos: &p.pos,
            mass: &lists.inertia,
            kind: &p.kind,
            setup,
            dt,
            eta2: 0.01 * setup.h * setup.h,
            lap: 2.0 * (D as f64 + 2.0),
        };
        let x = &mut p.vel;
        for (i, (b, xi)) in self.b.iter_mut().zip(x.iter()).enumerate().take(n) {
            *b = if op.kind[i].is_fluid() {
                *xi * op.mass[i]
            } else {
                Vector::ZERO
            };
        }
        op.diagonal(&mut self.diag);
        op.apply(x, &mut self.q);
        for i in 0..n {
            self.r[i] = self.b[i] - self.q[i];
        }
        let norm_b = dot(&self.b, &self.b).sqrt().max(f64::MIN_POSITIVE);
        let precondition = |r: &[Vector<D>], diag: &[Vector<D>], z: &mut [Vector<D>]| {
            for i in 0..n {
                z[i] = Vector(std::array::from_fn(|a| {
                    if diag[i][a] > 0.0 {
                        r[i][a] / diag[i][a]
                    } else {
                        0.0
                    }
                }));
            }
        };
        precondition(&self.r, &self.diag, &mut self.z);
        self.d.copy_from_slice(&self.z);
        let mut rz = dot(&self.r, &self.z);
        let mut residual = dot(&self.r, &self.r).sqrt() / norm_b;
        let mut iterations = 0;
        while residual > tolerance && iterations < max_iterations {
            op.apply(&self.d, &mut self.q);
            let dq = dot(&self.d, &self.q);
            if !(dq > 0.0) {
                break;
            }
            let step = rz / dq;
            for ((xi, ri), (di, qi)) in x
                .iter_mut()
                .zip(self.r.iter_mut())
                .zip(self.d.iter().zip(&self.q))
                .take(n)
            {
                *xi += *di * step;
                *ri -= *qi * step;
            }
            residual = dot(&self.r, &self.r).sqrt() / norm_b;
            iterations += 1;
            precondition(&self.r, &self.diag, &mut self.z);
            let rz_new = dot(&self.r, &self.z);
            let beta = rz_new / rz;
            rz = rz_new;
            for (di, zi) in self.d.iter_mut().zip(&self.z).take(n) {
                *di = *zi + *di * beta;
            }
        }
        (iterations, residual)
    }
}

/// The operator `A = M - dt ∂F/∂v` of the implicit viscosity on the fluid particles.
struct Operator<'a, const D: usize> {
    lists: &'a Lists<D>,
    pos: &'a [Vector<D>],
    mass: &'a [f64],
    kind: &'a [Kind],
    setup: &'a Setup<D>,
    dt: f64,
    eta2: f64,
    /// `2 (d + 2)`.
    lap: f64,
}

impl<const D: usize> Operator<'_, D> {
    /// Pair coefficient `2 (d + 2) V_i μ_ij / (r² + η²)` (harmonic mean viscosity; the
    /// lists' gradients carry `V_j`) and `r_ij`.
    #[inline(always)]
    fn pair(&self, i: usize, j: usize, mu_i: f64) -> (f64, Vector<D>) {
        let rij = self.setup.domain.delta(self.pos[i], self.pos[j]);
        let mu_j = mu(self.setup, self.kind[j], mu_i);
        let sum = mu_i + mu_j;
        let mu_ij = if sum > 0.0 {
            2.0 * mu_i * mu_j / sum
        } else {
            0.0
        };
        (
            self.lap * self.lists.vol[i] * mu_ij / (rij.norm2() + self.eta2),
            rij,
        )
    }

    /// `y = A x`.
    fn apply(&self, x: &[Vector<D>], y: &mut [Vector<D>]) {
        let lists = self.lists;
        y.par_iter_mut()
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(i, yi)| {
                *yi = Vector::ZERO;
                if !self.kind[i].is_fluid() {
                    return;
                }
                let mu_i = mu(self.setup, self.kind[i], 0.0);
                let mut force = Vector::<D>::ZERO;
                for s in lists.range(i).chain(lists.wall_range(i)) {
                    let j = lists.nbr[s] as usize;
                    let (c, rij) = self.pair(i, j, mu_i);
                    // A wall particle is at rest (`x_j = 0` there): no-slip.
                    force += lists.grad[s] * (c * (x[i] - x[j]).dot(rij));
                }
                *yi = x[i] * self.mass[i] - force * self.dt;
            });
    }

    /// The diagonal of `A`, per component.
    fn diagonal(&self, diag: &mut [Vector<D>]) {
        let lists = self.lists;
        diag.par_iter_mut()
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(i, di)| {
                *di = Vector::ZERO;
                if !self.kind[i].is_fluid() {
                    return;
                }
                let mu_i = mu(self.setup, self.kind[i], 0.0);
                let mut d = Vector::<D>::ZERO;
                for s in lists.range(i).chain(lists.wall_range(i)) {
                    let j = lists.nbr[s] as usize;
                    let (c, rij) = self.pair(i, j, mu_i);
                    let g = lists.grad[s];
                    d += Vector(std::array::from_fn(|a| c * g[a] * rij[a]));
                }
                *di = Vector([self.mass[i]; D]) - d * self.dt;
            });
    }
}
