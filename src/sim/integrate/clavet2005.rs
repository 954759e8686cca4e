//! The prediction-relaxation scheme of Clavet et al. (2005).

use super::Scheme;
use crate::sim::evaluate::Work;
use crate::sim::forces::viscosity::Viscosity;
use crate::sim::method::Method;
use crate::sim::particles::Particles;
use crate::sim::real::Real;
use crate::sim::step::Simulation;
use crate::sim::vector::Vector;
use crate::sim::MIN_CHUNK;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Prediction-relaxation of Clavet et al. (2005), with `q = r/R` and R the kernel's support
/// radius: `v += g dt`; Clavet viscosity impulses (`viscosity = { clavet2005 = ... }`; other
/// viscosities and `density`, `eos`, `pressure` are not used); `x_prev = x`, `x += v dt`;
/// double-density relaxation displaces particles (Jacobi form, so the result does not depend
/// on particle order or threads:
/// `Δx_i = -dt^2/2 Σ_j ((P_i + P_j)(1 - q) + (P^near_i + P^near_j)(1 - q)^2) r̂_ij`, `r̂_ij`
/// from i to j; wall particles count in the densities, mirror the pressures of the fluid
/// particle they push and do not move); `v = (x - x_prev) / dt`. Needs
/// `[method.relaxation]`.
#[derive(Clone, Copy, Debug)]
pub struct Clavet2005;

/// Parameters of the double-density relaxation of Clavet et al. (2005), used with
/// `integrator = "clavet2005"` (`[method.relaxation]`). Densities are Clavet's
/// dimensionless neighbour sums `ρ_i = Σ_j (1 - r/h)^2`, `ρ^near_i = Σ_j (1 - r/h)^3`; the
/// pressures `P = k (ρ - ρ0)`, `P^near = k_near ρ^near` are in m/s^2 so that the
/// displacement `D = dt^2 (P (1 - q) + P^near (1 - q)^2)` is in metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Relaxation {
    /// Stiffness k (m/s^2); required.
    pub k: f64,
    /// Near stiffness (m/s^2); default `10 k`.
    #[serde(default)]
    pub k_near: Option<f64>,
    /// Rest density ρ0 in Clavet's dimensionless units (`ρ_i = Σ_j (1 - r/h)^2`); default 10.
    #[serde(default = "default_clavet_rho0")]
    pub rest_density: f64,
}

fn default_clavet_rho0() -> f64 {
    10.0
}

impl Scheme for Clavet2005 {
    const F32: bool = false;
    const EVALUATES: bool = false;

    fn check(self, method: &Method) -> Result<(), String> {
        let Some(r) = method.relaxation else {
            return Err("method.integrator = \"clavet2005\" needs [method.relaxation] \
                        with k (and optionally k_near, rest_density)"
                .into());
        };
        if !(r.k > 0.0) {
            return Err(format!("method.relaxation.k must be > 0, got {}", r.k));
        }
        if let Some(x) = r.k_near {
            if !(x > 0.0) {
                return Err(format!("method.relaxation.k_near must be > 0, got {x}"));
            }
        }
        if !(r.rest_density > 0.0) {
            return Err("method.relaxation.rest_density must be > 0".into());
        }
        Ok(())
    }

    /// The relaxation computes its densities at its first step.
    fn start<const D: usize, R: Real>(self, _: &mut Simulation<D, R>) {}

    fn advance<const D: usize, R: Real>(self, sim: &mut Simulation<D, R>) {
        let sim = sim.in_f64();
        let Some(relax) = sim.method.relaxation else {
            return;
        };
        let dt = sim.time_step();
        let radius = sim.support();
        let inv_r = 1.0 / radius;
        let g = sim.params.gravity;
        let (k, k_near, rho0) = (
            relax.k,
            relax.k_near.unwrap_or(10.0 * relax.k),
            relax.rest_density,
        );
        let viscosity = match sim.method.viscosity {
            Some(Viscosity::Clavet2005(v)) => Some((v.sigma, v.beta)),
            _ => None,
        };
        let domain = sim.domain;
        let Simulation {
            particles, work, ..
        } = sim;
        // Gravity, then viscosity impulses at the current positions.
        let kind = &particles.kind[..];
        particles
            .vel
            .par_iter_mut()
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(i, v)| {
                if kind[i].is_fluid() {
                    *v += g * dt;
                }
            });
        work.grid.sort(particles);
        if let Some((sigma, beta)) = viscosity {
            impulses(particles, work, dt, inv_r, sigma, beta);
        }
        // Predict positions.
        let (kind, vel) = (&particles.kind[..], &particles.vel[..]);
        particles
            .pos
            .par_iter_mut()
            .zip(particles.pos_start.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(i, (x, x0))| {
                *x0 = *x;
                if kind[i].is_fluid() {
                    *x = domain.wrap(*x + vel[i] * dt);
                }
            });
        // Double-density relaxation.
        work.grid.sort(particles);
        let grid = &work.grid;
        let rest = &sim.params.rest_density;
        let Particles {
            pos,
            vel,
            rho,
            p,
            kind,
            acc,
            pos_start,
            ..
        } = particles;
        let (pos_r, kind_r) = (&pos[..], &kind[..]);
        p.par_iter_mut()
            .zip(work.near.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(i, (p_i, near_i))| {
                let (mut d, mut dn) = (0.0, 0.0);
                grid.for_each_neighbour(pos_r, i, |j, _, r2| {
                    if j != i {
                        let q = 1.0 - r2.sqrt() * inv_r;
                        d += q * q;
                        dn += q * q * q;
                    }
                });
                *p_i = k * (d - rho0);
                *near_i = k_near * dn;
            });
        let (p_r, near_r) = (&p[..], &work.near[..]);
        acc.par_iter_mut()
            .zip(work.neighbours.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(i, (dx, count))| {
                *dx = Vector::ZERO;
                *count = 0;
                if !kind_r[i].is_fluid() {
                    return;
                }
                let mut n = 0;
                grid.for_each_neighbour(pos_r, i, |j, rij, r2| {
                    if j == i || r2 == 0.0 {
                        return;
                    }
                    n += 1;
                    let r = r2.sqrt();
                    let q = 1.0 - r * inv_r;
                    // A wall particle mirrors the fluid particle's pressures.
                    let (pj, nj) = if kind_r[j].is_fluid() {
                        (p_r[j], near_r[j])
                    } else {
                        (p_r[i], near_r[i])
                    };
                    let mag = 0.5 * dt * dt * ((p_r[i] + pj) * q + (near_r[i] + nj) * q * q);
                    // r_ij points from j to i: moving along it moves i away from j.
                    *dx += rij * (mag / r);
                });
                *count = n;
            });
        let (kind, p, pos_start) = (&kind[..], &p[..], &pos_start[..]);
        pos.par_iter_mut()
            .zip(vel.par_iter_mut())
            .zip(rho.par_iter_mut())
            .zip(acc.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(i, (((x, v), rho_i), dx))| {
                if kind[i].is_fluid() {
                    *x = domain.wrap(*x + *dx);
                    *v = domain.delta(*x, pos_start[i]) / dt;
                    *rho_i = (p[i] / k + rho0) / rho0 * rest[kind[i].index()];
                    *dx = *dx / (dt * dt);
                }
            });
        sim.finish(dt);
    }
}

/// Clavet's viscosity impulses at the current positions: for approaching pairs
/// (`u = (v_i - v_j) · r̂_ij > 0`, `r̂_ij` from i to j), `v_i -= dt (1 - q) (σ u + β u^2) r̂_ij`.
fn impulses<const D: usize>(
    particles: &mut Particles<D>,
    work: &Work<D>,
    dt: f64,
    inv_r: f64,
    sigma: f64,
    beta: f64,
) {
    let grid = &work.grid;
    let Particles {
        pos,
        vel,
        kind,
        acc,
        ..
    } = particles;
    let (pos_r, vel_r, kind_r) = (&pos[..], &vel[..], &kind[..]);
    acc.par_iter_mut()
        .enumerate()
        .with_min_len(MIN_CHUNK)
        .for_each(|(i, dv)| {
            *dv = Vector::ZERO;
            if !kind_r[i].is_fluid() {
                return;
            }
            grid.for_each_neighbour(pos_r, i, |j, rij, r2| {
                if j == i || r2 == 0.0 {
                    return;
                }
                let r = r2.sqrt();
                let n = rij * (-1.0 / r);
                let u = (vel_r[i] - vel_r[j]).dot(n);
                if u > 0.0 {
                    let q = 1.0 - r * inv_r;
                    *dv -= n * (dt * q * (sigma * u + beta * u * u));
                }
            });
        });
    vel.par_iter_mut()
        .zip(acc.par_iter())
        .with_min_len(MIN_CHUNK)
        .for_each(|(v, dv)| *v += *dv);
}
