//! Blow-up detection. After every step the [`Monitor`] checks the state and, when it fails,
//! returns a [`Failure`] naming the reason and the step: data for the caller, never a panic.

use super::domain::{Domain, Rectangle, Walls};
use super::parallel;
use super::particles::Particles;
use super::real::Real;
use super::vector::Vector;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::ops::Range;

/// Thresholds of the stability monitor (`[run.stability]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    /// A run fails when any fluid particle is faster than this multiple of the reference
    /// sound speed c0 (kinetic-energy blow-up); default 2.
    #[serde(default = "default_speed_factor")]
    pub max_speed_factor: f64,
    /// A run fails when the mean `|ρ/ρ0 - 1|` over fluid particles passes this; default 0.5.
    #[serde(default = "default_density_error")]
    pub max_density_error: f64,
    /// A run fails when this fraction of fluid particles has crossed a wall or left the
    /// domain; default 0.01 (1 %). Zero fails on the first particle.
    #[serde(default = "default_leak_fraction")]
    pub max_leak_fraction: f64,
    /// Check every this many steps; default 1.
    #[serde(default = "default_every")]
    pub every: u64,
}

fn default_speed_factor() -> f64 {
    2.0
}
fn default_density_error() -> f64 {
    0.5
}
fn default_leak_fraction() -> f64 {
    0.01
}
fn default_every() -> u64 {
    1
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_speed_factor: default_speed_factor(),
            max_density_error: default_density_error(),
            max_leak_fraction: default_leak_fraction(),
            every: default_every(),
        }
    }
}

impl Limits {
    /// Checks ranges; the message names the key.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.max_speed_factor > 0.0) {
            return Err("run.stability.max_speed_factor must be > 0".into());
        }
        if !(self.max_density_error > 0.0) {
            return Err("run.stability.max_density_error must be > 0".into());
        }
        if !(0.0..=1.0).contains(&self.max_leak_fraction) {
            return Err("run.stability.max_leak_fraction must be in [0, 1]".into());
        }
        if self.every == 0 {
            return Err("run.stability.every must be >= 1".into());
        }
        Ok(())
    }
}

/// Why a run was stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum Reason {
    /// A position, velocity or density became NaN or infinite.
    NonFinite {
        /// Which field.
        field: &'static str,
        /// Particle id.
        particle: u32,
    },
    /// Fluid particles crossed a wall of the container (with those that left the domain,
    /// more than allowed).
    CrossedWall {
        /// How many are outside the container but inside the domain.
        count: usize,
        /// How many left the domain.
        left: usize,
        /// How many may be outside before the run fails.
        allowed: usize,
    },
    /// Fluid particles left the domain.
    LeftDomain {
        /// How many.
        count: usize,
    },
    /// Kinetic-energy blow-up: a particle exceeded the speed limit.
    SpeedLimit {
        /// The speed seen (m/s).
        speed: f64,
        /// The limit (m/s).
        limit: f64,
    },
    /// The implicit solve of the creeping-flow integrator failed.
    SolverFailed {
        /// What went wrong.
        what: &'static str,
    },
    /// An iterative solve of the DFSPH integrator did not reach its tolerance within its
    /// iteration cap.
    NotConverged {
        /// Which solve (`density`, `divergence`, `viscosity`).
        solve: &'static str,
        /// Iterations done.
        iterations: u32,
        /// The error left.
        error: f64,
        /// The tolerance.
        tolerance: f64,
    },
    /// The mean density error passed its threshold.
    DensityError {
        /// The error seen.
        error: f64,
        /// The limit.
        limit: f64,
    },
}

impl Reason {
    /// A short machine-friendly tag: `non_finite`, `crossed_wall`, `left_domain`,
    /// `speed_limit`, `density_error`, `solver_failed`.
    pub fn tag(&self) -> &'static str {
        match self {
            Reason::NonFinite { .. } => "non_finite",
            Reason::CrossedWall { .. } => "crossed_wall",
            Reason::LeftDomain { .. } => "left_domain",
            Reason::SpeedLimit { .. } => "speed_limit",
            Reason::DensityError { .. } => "density_error",
            Reason::SolverFailed { .. } | Reason::NotConverged { .. } => "solver_failed",
        }
    }
}

impl fmt::Display for Reason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Reason::NonFinite { field, particle } => {
                write!(
                    f,
                    "non_finite: {field} of particle {particle} is not finite"
                )
            }
            Reason::CrossedWall {
                count,
                left,
                allowed,
            } => write!(
                f,
                "crossed_wall: {count} fluid particles crossed a wall and {left} left the \
                 domain (at most {allowed} may)"
            ),
            Reason::LeftDomain { count } => {
                write!(f, "left_domain: {count} fluid particles left the domain")
            }
            Reason::SpeedLimit { speed, limit } => write!(
                f,
                "speed_limit: a particle reached {speed:.3e} m/s, over the limit {limit:.3e} m/s"
            ),
            Reason::SolverFailed { what } => write!(f, "solver_failed: {what}"),
            Reason::NotConverged {
                solve,
                iterations,
                error,
                tolerance,
            } => write!(
                f,
                "solver_failed: the DFSPH {solve} solve did not converge in {iterations} \
                 iterations (error {error:.3e}, tolerance {tolerance:.3e})"
            ),
            Reason::DensityError { error, limit } => write!(
                f,
                "density_error: mean |rho/rho0 - 1| = {error:.3} passed the limit {limit:.3}"
            ),
        }
    }
}

/// A failed run: the reason, with the step and time at which it was seen.
#[derive(Clone, Debug, PartialEq)]
pub struct Failure {
    /// Why.
    pub reason: Reason,
    /// Step at which the monitor fired.
    pub step: u64,
    /// Simulated time (s).
    pub time: f64,
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} (step {}, t = {:.4} s)",
            self.reason, self.step, self.time
        )
    }
}

/// The stability monitor.
#[derive(Clone, Debug)]
pub struct Monitor<const D: usize> {
    walls: Walls<D>,
    /// The container polygon when it is a rectangle: the same test without its divisions.
    rectangle: Option<Rectangle>,
    domain: Domain<D>,
    limits: Limits,
    speed_limit: f64,
    rest_density: Vec<f64>,
}

impl<const D: usize> Monitor<D> {
    /// A monitor for the given container, domain and thresholds; the speed limit is
    /// `max_speed_factor` times the reference sound speed `c0`, the density error is taken
    /// against each fluid's `rest_density`.
    pub fn new(
        walls: Walls<D>,
        domain: Domain<D>,
        limits: Limits,
        c0: f64,
        rest_density: Vec<f64>,
    ) -> Self {
        let speed_limit = limits.max_speed_factor * c0;
        Monitor {
            rectangle: walls.rectangle(),
            walls,
            domain,
            limits,
            speed_limit,
            rest_density,
        }
    }

    /// True when `x` lies inside the container.
    #[inline]
    pub fn inside(&self, x: Vector<D>) -> bool {
        match &self.rectangle {
            Some(r) => self.walls.within_span(x) && r.contains(x[0], x[1]),
            None => self.walls.contains(x),
        }
    }

    /// Fluid particles outside the container polygon (through or over a wall, or out of the
    /// domain, which holds the container); 0 for a scene without a container polygon.
    pub fn leaked<R: Real>(&self, p: &Particles<D, R>) -> usize {
        (0..p.len())
            .filter(|&i| p.kind[i].is_fluid() && !self.inside(p.pos[i].f64()))
            .count()
    }

    /// Checks the state after `step`: the first particle (in storage order) with a
    /// non-finite position, velocity or density; then, over the fluid particles, those that
    /// left the domain or crossed a wall, the largest speed and the mean density error, in a
    /// parallel reduction whose result does not depend on the thread count
    /// ([`crate::sim::parallel`]).
    pub fn check<R: Real>(&self, p: &Particles<D, R>, step: u64, time: f64) -> Result<(), Failure> {
        if !step.is_multiple_of(self.limits.every) {
            return Ok(());
        }
        let fail = |reason| Err(Failure { reason, step, time });
        let tally = parallel::reduce(0..p.len(), &|r| self.tally(p, r), &Tally::combine);
        let Tally {
            crossed,
            left,
            n_fluid,
            vmax2,
            err_sum,
        } = match tally {
            Ok(t) => t,
            Err(reason) => return fail(reason),
        };
        let allowed = (self.limits.max_leak_fraction * n_fluid as f64).floor() as usize;
        if left > allowed {
            return fail(Reason::LeftDomain { count: left });
        }
        if crossed + left > allowed {
            return fail(Reason::CrossedWall {
                count: crossed,
                left,
                allowed,
            });
        }
        if vmax2.sqrt() > self.speed_limit {
            return fail(Reason::SpeedLimit {
                speed: vmax2.sqrt(),
                limit: self.speed_limit,
            });
        }
        let err = if n_fluid > 0 {
            err_sum / n_fluid as f64
        } else {
            0.0
        };
        if err > self.limits.max_density_error {
            return fail(Reason::DensityError {
                error: err,
                limit: self.limits.max_density_error,
            });
        }
        Ok(())
    }

    /// The [`Tally`] of the particles in `range`, or the first non-finite field among them.
    fn tally<R: Real>(&self, p: &Particles<D, R>, range: Range<usize>) -> Result<Tally, Reason> {
        let mut t = Tally::default();
        for i in range {
            let non_finite = |field| {
                Err(Reason::NonFinite {
                    field,
                    particle: p.id[i],
                })
            };
            if !p.pos[i].is_finite() {
                return non_finite("position");
            }
            if !p.vel[i].is_finite() {
                return non_finite("velocity");
            }
            if !p.rho[i].is_finite() {
                return non_finite("density");
            }
            if !p.kind[i].is_fluid() {
                continue;
            }
            t.n_fluid += 1;
            let x = p.pos[i].f64();
            if !self.domain.contains(x) {
                t.left += 1;
            } else if !self.inside(x) {
                t.crossed += 1;
            }
            t.vmax2 = t.vmax2.max(p.vel[i].f64().norm2());
            t.err_sum += (p.rho[i].f64() / self.rest_density[p.kind[i].index()] - 1.0).abs();
        }
        Ok(t)
    }
}

/// What the monitor counts over a range of particles.
#[derive(Clone, Copy, Debug, Default)]
struct Tally {
    /// Fluid particles outside the container but inside the domain.
    crossed: usize,
    /// Fluid particles outside the domain.
    left: usize,
    /// Fluid particles.
    n_fluid: usize,
    /// The largest squared fluid speed.
    vmax2: f64,
    /// The sum of `|ρ/ρ0 - 1|` over the fluid.
    err_sum: f64,
}

impl Tally {
    /// The tally of two consecutive ranges; the first non-finite field of the left one wins.
    fn combine(a: Result<Tally, Reason>, b: Result<Tally, Reason>) -> Result<Tally, Reason> {
        let (a, b) = (a?, b?);
        Ok(Tally {
            crossed: a.crossed + b.crossed,
            left: a.left + b.left,
            n_fluid: a.n_fluid + b.n_fluid,
            vmax2: a.vmax2.max(b.vmax2),
            err_sum: a.err_sum + b.err_sum,
        })
    }
}
