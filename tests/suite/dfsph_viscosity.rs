//! The DFSPH solver's physical viscosity against the decaying Taylor-Green vortex (Taylor &
//! Green 1937; validation/taylor_green.toml, Re = 10): the explicit Morris et al. (1997)
//! term and the implicit Weiler et al. (2018) solve each decay the vortex at the analytical
//! rate `2 ν k²`, agree with each other, and the implicit solve takes the CFL step where the
//! explicit one is held to its viscous limit; the implicit solve does not depend on the
//! thread count.

use crate::harness::run_to;
use sphlab::physics::Physics;
use sphlab::scene::Scene;
use sphlab::setup::{build, Setup};
use sphlab::sim::method::Method;
use sphlab::sim::stability::Limits;
use sphlab::sim::vector::Vector;

/// The explicit variant of validation/taylor_green.toml.
const EXPLICIT: &str = r#"
integrator = "dfsph"
h_factor = 2.0
viscosity = "morris1997"
time_step = { cfl = { courant = 0.4 } }
dfsph = { spectral_radius = 0.0 }
"#;

/// The implicit variant of validation/taylor_green.toml.
const IMPLICIT: &str = r#"
integrator = "dfsph"
h_factor = 2.0
time_step = { cfl = { courant = 0.4 } }
dfsph = { spectral_radius = 0.0, viscosity = { weiler2018 = {} } }
"#;

/// Kinematic viscosity of the case (Re = U L / ν = 10).
const NU: f64 = 0.1;

/// The case's vortex at `spacing` with `method`.
fn vortex(spacing: f64, method: &str) -> Setup<2> {
    let scene: Scene = toml::from_str(&format!(
        "kind = \"taylor_green\"\nlength = 1.0\nvelocity = 1.0\nspacing = {spacing}"
    ))
    .expect("scene parses");
    let method: Method = toml::from_str(method).expect("method parses");
    method.validate().expect("method is valid");
    let physics = Physics {
        gravity: vec![0.0, 0.0],
        viscosity: NU,
        ..Physics::default()
    };
    build::<2>(&scene, &method, &physics, &Limits::default(), 1)
}

/// What a run to `end` measured: the last `velocity_l2_error`, the decay rate of vrms (the
/// least-squares slope of `-ln vrms` against `t` over every step) over the analytical
/// `2 ν k²` minus 1, the steps and the longest step.
struct Decay {
    l2: f64,
    rate_error: f64,
    steps: u64,
    longest: f64,
}

fn decay(s: &mut Setup<2>, end: f64) -> Decay {
    let mut points = Vec::new();
    let mut l2 = f64::NAN;
    let mut longest = 0.0f64;
    let mut previous = 0.0;
    run_to(s, end, |d| {
        points.push((d.time, d.vrms.ln()));
        l2 = d.velocity_l2_error.expect("a taylor_green column");
        longest = longest.max(d.time - previous);
        previous = d.time;
    });
    let n = points.len() as f64;
    let (mt, my) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), &(t, y)| (a + t / n, b + y / n));
    let (stt, sty) = points.iter().fold((0.0, 0.0), |(a, b), &(t, y)| {
        (a + (t - mt) * (t - mt), b + (t - mt) * (y - my))
    });
    let k = 2.0 * std::f64::consts::PI;
    Decay {
        l2,
        rate_error: -sty / stt / (2.0 * NU * k * k) - 1.0,
        steps: s.sim.step,
        longest,
    }
}

/// The explicit step limit `0.125 h² / ν` of `method.time_step.cfl.viscous` (default 0.125)
/// at `spacing`, with the variants' `h = 2 dx`.
fn viscous_limit(spacing: f64) -> f64 {
    let h = 2.0 * spacing;
    0.125 * h * h / NU
}

#[test]
fn the_explicit_viscosity_decays_the_vortex_at_the_analytical_rate() {
    // 20 per period (400 particles) to t = 0.2 s, the case's run: measured 2.99 % L2 error
    // and a decay rate 0.69 % above 2 ν k², in 16 steps of the viscous limit (12.5 ms).
    let mut s = vortex(0.05, EXPLICIT);
    let d = decay(&mut s, 0.2);
    assert!(d.l2 < 0.045, "velocity L2 error {:.2} %", 100.0 * d.l2);
    assert!(
        d.rate_error.abs() < 0.01,
        "decay rate {:+.2} % off",
        100.0 * d.rate_error
    );
    assert!(
        (d.longest - viscous_limit(0.05)).abs() < 1e-12 && d.steps == 16,
        "{} steps, the longest {:.5} s: the viscous limit sets the step",
        d.steps,
        d.longest
    );
}

#[test]
fn the_implicit_viscosity_takes_the_cfl_step_and_decays_the_vortex_at_the_analytical_rate() {
    // 80 per period (6,400 particles) to t = 0.2 s, the case's finest run: the CFL step,
    // 0.4 h / |v|_max, is 13 to 47 times the explicit limit (7.8e-4 s) as the vortex slows;
    // measured 11 steps, 4.35 % L2 error, the decay rate 2.11 % below 2 ν k² (backward
    // Euler's lag, about λ dt / 2 with λ dt up to 0.29). The explicit variant needs 256 steps
    // there (8.59 %, rate within 0.1 %).
    let mut s = vortex(0.0125, IMPLICIT);
    let d = decay(&mut s, 0.2);
    assert!(
        d.longest > 10.0 * viscous_limit(0.0125) && d.steps <= 12,
        "{} steps, the longest {:.5} s",
        d.steps,
        d.longest
    );
    assert!(d.l2 < 0.06, "velocity L2 error {:.2} %", 100.0 * d.l2);
    assert!(
        d.rate_error.abs() < 0.03,
        "decay rate {:+.2} % off",
        100.0 * d.rate_error
    );
}

/// Every particle's velocity by id.
fn velocities(s: &Setup<2>) -> Vec<Vector<2>> {
    let p = &s.sim.particles;
    let mut v = vec![Vector::ZERO; p.len()];
    for i in 0..p.len() {
        v[p.id[i] as usize] = p.vel[i];
    }
    v
}

#[test]
fn explicit_and_implicit_viscosity_agree_at_equal_steps() {
    // 20 per period to t = 0.2 s, both in 16 steps of 12.5 ms (the implicit one held there
    // by `max_dt`): measured L2 errors 2.99 and 3.87 %, decay rates +0.69 and -0.32 %, and
    // their velocity fields 2.9 % apart (each is about 3-4 % from the analytical field).
    let implicit = IMPLICIT.replace("courant = 0.4", "courant = 0.4, max_dt = 0.0125");
    let (mut a, mut b) = (vortex(0.05, EXPLICIT), vortex(0.05, &implicit));
    let (da, db) = (decay(&mut a, 0.2), decay(&mut b, 0.2));
    assert_eq!((da.steps, db.steps), (16, 16));
    assert!(db.l2 < 0.05, "implicit L2 error {:.2} %", 100.0 * db.l2);
    let (va, vb) = (velocities(&a), velocities(&b));
    let diff: f64 = va.iter().zip(&vb).map(|(x, y)| (*x - *y).norm2()).sum();
    let norm: f64 = va.iter().map(|x| x.norm2()).sum();
    let apart = (diff / norm).sqrt();
    assert!(
        apart < 0.04,
        "the two fields are {:.2} % apart",
        100.0 * apart
    );
}

/// Bits of every particle's position and velocity after `steps` implicit steps.
fn implicit_state(threads: usize, steps: usize) -> Vec<(u32, [u64; 5])> {
    crate::harness::bits_after(threads, steps, false, || vortex(0.025, IMPLICIT))
}

#[test]
fn the_implicit_viscosity_gives_the_same_bits_on_one_and_two_threads() {
    let (one, two) = (implicit_state(1, 4), implicit_state(2, 4));
    assert_eq!(one.len(), two.len());
    let differ = one.iter().zip(&two).filter(|(a, b)| a != b).count();
    assert_eq!(
        differ, 0,
        "{differ} particles differ between 1 and 2 threads"
    );
}
