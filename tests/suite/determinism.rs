//! Results do not depend on the number of threads: a dam break large enough that the
//! parallel passes split their work gives bit-identical positions, velocities and densities
//! in a rayon pool of one thread and in a pool of two, in `f64` and in `f32`.

use sphlab::physics::Physics;
use sphlab::scene::Scene;
use sphlab::setup::build_in;
use sphlab::sim::evaluate::Compiled;
use sphlab::sim::method::{Method, Precision};
use sphlab::sim::stability::Limits;

const STEPS: usize = 60;

/// State of every particle as bits, in storage order: (id, pos, vel, rho, p).
type State = Vec<(u32, Vec<u64>, Vec<u64>, u64, u64)>;

fn run<R: Compiled>(scene: &str, method: &str, threads: usize) -> (State, usize) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    pool.install(|| {
        assert_eq!(rayon::current_num_threads(), threads);
        let parsed: Scene = toml::from_str(scene).expect("scene parses");
        let method: Method = toml::from_str(method).expect("method parses");
        method.validate().expect("method is valid");
        let limits = Limits::default();
        let mut setup = build_in::<2, R>(&parsed, &method, &Physics::default(), &limits, 7);
        for step in 0..STEPS {
            if let Err(f) = setup.sim.advance() {
                panic!("{threads} threads: {scene} failed at step {step}: {f}");
            }
        }
        let p = &setup.sim.particles;
        let state = (0..p.len())
            .map(|i| {
                (
                    p.id[i],
                    p.pos[i].0.iter().map(|x| x.bits()).collect(),
                    p.vel[i].0.iter().map(|x| x.bits()).collect(),
                    p.rho[i].bits(),
                    p.p[i].bits(),
                )
            })
            .collect();
        (state, setup.n_fluid)
    })
}

/// Runs `method` in the floating-point type its `precision` names.
fn run_as_defined(scene: &str, method: &str, threads: usize) -> (State, usize) {
    let parsed: Method = toml::from_str(method).expect("method parses");
    match parsed.precision {
        Precision::F64 => run::<f64>(scene, method, threads),
        Precision::F32 => run::<f32>(scene, method, threads),
    }
}

fn check(scene: &str, method: &str) {
    let (one, n_fluid) = run_as_defined(scene, method, 1);
    assert!(
        n_fluid > 1000,
        "only {n_fluid} fluid particles: too few to split the parallel passes"
    );
    let (two, _) = run_as_defined(scene, method, 2);
    assert_eq!(one.len(), two.len());
    let differ: Vec<u32> = one
        .iter()
        .zip(&two)
        .filter(|(a, b)| a != b)
        .map(|(a, _)| a.0)
        .collect();
    assert!(
        differ.is_empty(),
        "{method}: {} of {} particles differ between 1 and 2 threads (first ids {:?})",
        differ.len(),
        one.len(),
        &differ[..differ.len().min(10)]
    );
}

#[test]
fn dam_break_is_identical_on_one_and_two_threads() {
    check(
        "kind = \"dam_break\"\nspacing = 0.04",
        "viscosity = { monaghan1992 = {} }\n\
         density_diffusion = { molteni_colagrossi2009 = {} }",
    );
}

#[test]
fn report_box_is_identical_on_one_and_two_threads() {
    // The report's method on its 2000-particle random box: summation density, near-pressure,
    // Lennard-Jones walls, forward Euler (the other parallel passes).
    check(
        "kind = \"box\"\nn_particles = 2000\ndistribution = \"random\"",
        "kernel = \"poly6\"\nh = 0.05\ndensity = \"summation\"\n\
         eos = { linear = { k = 1e-5 } }\n\
         pressure = { clavet2005 = { k_near = 1e-11 } }\n\
         viscosity = { clavet2005 = { sigma = 0.02, beta = 0.01 } }\n\
         boundary = { liu2003 = {} }\nintegrator = \"forward_euler\"\n\
         time_step = { fixed = { dt = 1e-4 } }",
    );
}

#[test]
fn f32_dam_break_is_identical_on_one_and_two_threads() {
    check(
        "kind = \"dam_break\"\nspacing = 0.04",
        "viscosity = { monaghan1992 = {} }\n\
         density_diffusion = { molteni_colagrossi2009 = {} }\nprecision = \"f32\"",
    );
}

#[test]
fn adami_walls_with_summation_are_identical_on_one_and_two_threads() {
    // Summation density with Adami walls: the wall-pressure pass.
    check(
        "kind = \"dam_break\"\nspacing = 0.04",
        "density = \"summation\"\nviscosity = { monaghan1992 = {} }",
    );
}
