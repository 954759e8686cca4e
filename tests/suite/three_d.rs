//! Three dimensions (`scene.dim = 3`): definitions are checked, every kind with a 3-D form
//! builds walls on exactly the sides it has walls and runs, a periodic slab carries the 2-D
//! dam break, a DFSPH column stays at rest, runs (WCSPH, DFSPH, Stokes) are identical at 1 and
//! 2 threads, the Stokes box extruded along z reproduces the 2-D flow, and the two-layer linear
//! theory gives the benchmark's growth rates and the 3-D mode's.

use crate::harness::{assert_refused, assert_stays_at_rest, run_to, scratch};
use sphlab::diagnostics::measure;
use sphlab::physics::Physics;
use sphlab::scene::{two_layer_growth_rate, Scene};
use sphlab::setup::{build, Setup};
use sphlab::sim::method::Method;
use sphlab::sim::particles::Kind;
use sphlab::sim::stability::Limits;

const MODERN: &str = "viscosity = { monaghan1992 = { alpha = 0.02 } }\n\
                      density_diffusion = { molteni_colagrossi2009 = {} }";

const STOKES: &str = "integrator = \"stokes\"\nh_factor = 2.0\n\
                      time_step = { cfl = { courant = 0.2, max_dt = 2.0 } }";

fn setup<const D: usize>(scene: &str, method: &str, physics: &Physics) -> Setup<D> {
    let scene: Scene = toml::from_str(scene).expect("scene parses");
    scene.validate().expect("scene is valid");
    let method: Method = toml::from_str(method).expect("method parses");
    method.validate().expect("method is valid");
    build::<D>(&scene, &method, physics, &Limits::default(), 1)
}

fn van_keken_physics() -> Physics {
    toml::from_str("gravity = [0.0, -10.0]\nrest_density = 1000.0\nviscosity = 0.1")
        .expect("physics parses")
}

#[test]
fn three_d_definitions_are_checked_with_the_key_named() {
    let dir = scratch("three-d-refusals");
    let cases = [
        ("kind = \"sloped_bed\"\ndim = 3", "scene.dim", "no 3-D form"),
        ("kind = \"box\"\nbreadth = 0.5", "scene.breadth", "dim = 3"),
        ("kind = \"box\"\ndim = 4", "scene.dim", "2 or 3"),
        (
            "kind = \"box\"\ndim = 3\nbreadth = -1.0",
            "scene.breadth",
            "> 0",
        ),
        (
            "kind = \"rayleigh_taylor\"\ndim = 3\nspacing = 0.02\nbreadth = 0.1",
            "scene.breadth",
            "three kernel support radii",
        ),
        (
            "kind = \"downbuilding\"\ndim = 3\nsedimentation_rate = 0.01\n\
             [method]\nintegrator = \"stokes\"\nstokes = { shifting = 0.0 }\n\
             [physics]\nviscosity = 0.1",
            "scene.sedimentation_rate",
            "columns along x only",
        ),
        (
            "kind = \"dam_break\"\nends = \"periodic\"",
            "scene.ends",
            "set scene.dim = 3",
        ),
        (
            "kind = \"dam_break\"\ndim = 3\nspacing = 0.1\nbreadth = 0.4\nends = \"periodic\"",
            "scene.breadth",
            "three kernel support radii",
        ),
        (
            "kind = \"box\"\ndim = 3\n[physics]\ngravity = [0.0, -9.81, 0.0, 1.0]",
            "physics.gravity",
            "2 or 3 components",
        ),
        (
            "kind = \"box\"\n[physics]\ngravity = [0.0, -9.81, 0.0]",
            "physics.gravity",
            "must have 2 components",
        ),
    ];
    for (i, (scene, key, why)) in cases.iter().enumerate() {
        let text = format!("name = \"t{i}\"\n[scene]\n{scene}\n");
        assert_refused(&dir, &text, &format!("key `{key}`"), &format!("t{i}"));
        assert_refused(&dir, &text, why, &format!("t{i}"));
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Wall particles behind each face of the box `[0, width] x [0, top] x [0, breadth]`,
/// away from its edges: floor, left, right, front (z < 0), back (z > breadth), lid.
fn faces(s: &Setup<3>, width: f64, top: f64, breadth: f64) -> [usize; 6] {
    let p = &s.sim.particles;
    let mut out = [0usize; 6];
    for i in 0..p.len() {
        if p.kind[i] != Kind::BOUNDARY {
            continue;
        }
        let x = p.pos[i];
        let inside = |k: usize, hi: f64| x[k] > 0.0 && x[k] < hi;
        let (ix, iy, iz) = (inside(0, width), inside(1, top), inside(2, breadth));
        let hits = [
            x[1] <= 0.0 && ix && iz,
            x[0] <= 0.0 && iy && iz,
            x[0] >= width && iy && iz,
            x[2] <= 0.0 && ix && iy,
            x[2] >= breadth && ix && iy,
            x[1] >= top && ix && iz,
        ];
        for (n, hit) in hits.iter().enumerate() {
            out[n] += usize::from(*hit);
        }
    }
    out
}

#[test]
fn three_d_tanks_have_walls_on_their_sides_and_a_lattice_of_dx_cubes() {
    // (scene, width, top, breadth, lid, periodic along x and along z)
    let cases = [
        (
            "kind = \"box\"\ndim = 3\nspacing = 0.1\nbreadth = 0.6",
            1.0,
            1.0,
            0.6,
            false,
            [false, false],
        ),
        (
            "kind = \"box\"\ndim = 3\nspacing = 0.1\nlid = true",
            1.0,
            1.0,
            1.0,
            true,
            [false, false],
        ),
        (
            "kind = \"dam_break\"\ndim = 3\nspacing = 0.2\nbreadth = 0.6",
            4.0,
            3.0,
            0.6,
            false,
            [false, false],
        ),
        (
            "kind = \"dam_break\"\ndim = 3\nspacing = 0.1\nbreadth = 0.9\nends = \"periodic\"",
            4.0,
            3.0,
            0.9,
            false,
            [false, true],
        ),
        (
            "kind = \"hydrostatic\"\ndim = 3\nspacing = 0.1\nbreadth = 0.5",
            2.0,
            1.0,
            0.5,
            false,
            [false, false],
        ),
        (
            "kind = \"layered\"\ndim = 3\nspacing = 0.1\nbreadth = 0.6\nmodes_z = 1\n\
             perturbation = 0.05",
            2.0,
            0.5,
            0.6,
            true,
            [false, false],
        ),
        (
            "kind = \"rayleigh_taylor\"\ndim = 3\nspacing = 0.025",
            0.25,
            1.0,
            0.25,
            true,
            [true, true],
        ),
    ];
    let physics = Physics::default();
    for (scene, width, top, breadth, lid, [periodic_x, periodic_z]) in cases {
        for boundary in ["adami2012", "liu2003"] {
            let method = format!("{MODERN}\nboundary = \"{boundary}\"");
            let s = setup::<3>(scene, &method, &physics);
            let [floor, left, right, front, back, upper] = faces(&s, width, top, breadth);
            let what = format!("{scene} ({boundary})").replace('\n', ", ");
            assert!(floor > 0, "{what}: no floor");
            assert_eq!(upper > 0, lid, "{what}: lid {upper}");
            for (name, n, periodic) in [
                ("left", left, periodic_x),
                ("right", right, periodic_x),
                ("front", front, periodic_z),
                ("back", back, periodic_z),
            ] {
                assert_eq!(n > 0, !periodic, "{what}: {name} side has {n}");
            }
            let d = s.sim.domain;
            assert_eq!(d.periodic, [periodic_x, false, periodic_z], "{what}");
            // The fluid: a whole lattice of dx cubes inside the container, each of mass
            // rho0 dx^3.
            let p = &s.sim.particles;
            let dx = s.sim.params.spacing;
            let rho0: f64 = s.sim.params.rest_density[0];
            for i in (0..p.len()).filter(|&i| p.kind[i].is_fluid()) {
                let x = p.pos[i];
                assert!(
                    x[0] > 0.0 && x[0] < width && x[2] > 0.0 && x[2] < breadth && x[1] > 0.0,
                    "{what}: fluid particle at {x:?}"
                );
                let rest = s.sim.params.rest_density[p.kind[i].index()];
                let m = rest * dx * dx * dx;
                assert!(
                    (p.mass[i] - m).abs() < 1e-9 * m,
                    "{what}: mass {}",
                    p.mass[i]
                );
            }
            let walls: Vec<usize> = (0..p.len()).filter(|&i| !p.kind[i].is_fluid()).collect();
            let wall_mass = rho0 * dx * dx * dx;
            assert!(walls
                .iter()
                .all(|&i| (p.mass[i] - wall_mass).abs() < 1e-9 * wall_mass));
        }
    }
}

#[test]
fn every_3d_kind_runs_with_the_modern_method() {
    let scenes = [
        "kind = \"box\"\ndim = 3\nspacing = 0.05\nbreadth = 0.3",
        "kind = \"dam_break\"\ndim = 3\nspacing = 0.1\nbreadth = 0.3\ntank_height = 2.2",
        "kind = \"hydrostatic\"\ndim = 3\nspacing = 0.05\nbreadth = 0.4\nwidth = 0.8",
        "kind = \"layered\"\ndim = 3\nspacing = 0.05\nwidth = 0.6\nbreadth = 0.3\n\
         perturbation = 0.02\nmodes_z = 1",
        "kind = \"rayleigh_taylor\"\ndim = 3\nspacing = 0.025\nheight = 0.5\ninterface = 0.25",
    ];
    let physics = Physics::default();
    for scene in scenes {
        let mut s = setup::<3>(scene, MODERN, &physics);
        let what = scene.replace('\n', ", ");
        for step in 0..100 {
            if let Err(f) = s.sim.advance() {
                panic!("{what}: failed at step {step}: {f}");
            }
        }
        let p = &s.sim.particles;
        let rest = &s.sim.params.rest_density;
        let (sum, n) = (0..p.len())
            .filter(|&i| p.kind[i].is_fluid())
            .fold((0.0, 0usize), |(e, n), i| {
                (e + (p.rho[i] / rest[p.kind[i].index()] - 1.0).abs(), n + 1)
            });
        assert!(n == s.n_fluid && n > 500, "{what}: {n} fluid particles");
        assert!(
            sum / (n as f64) < 0.02,
            "{what}: mean density error {}",
            sum / n as f64
        );
    }
}

/// The wcsph variant of validation/dam_break.toml (2-D); validation/dam_break_3d.toml's takes
/// `alpha = 0.0125`, the same fluid in 3-D (tests/suite/viscosity.rs). The slab test below
/// compares 2-D and 3-D at one and the same method.
const WCSPH: &str = "kernel = \"wendland_c2\"\nh_factor = 1.3\ndensity = \"continuity\"\n\
                     density_diffusion = { molteni_colagrossi2009 = { delta = 0.1 } }\n\
                     eos = { tait = { gamma = 7 } }\npressure = \"monaghan1992\"\n\
                     viscosity = { monaghan1992 = { alpha = 0.01 } }\nboundary = \"adami2012\"\n\
                     integrator = \"symplectic\"\ntime_step = { cfl = { courant = 0.2 } }";

/// The dfsph variant of validation/dam_break_3d.toml (and of the 2-D case).
const DFSPH: &str = "integrator = \"dfsph\"\nh_factor = 1.0\n\
                     time_step = { cfl = { courant = 0.4, max_dt = 0.001 } }";

/// The dfsph variant of validation/hydrostatic_3d.toml (and of the 2-D case).
const DFSPH_HYDROSTATIC: &str = "integrator = \"dfsph\"\nh_factor = 1.0\n\
                                 time_step = { cfl = { courant = 0.4, max_dt = 0.005 } }\n\
                                 dfsph = { density_tolerance = 1e-5, divergence_tolerance = 1e-5 }";

#[test]
fn a_periodic_slab_carries_the_2d_dam_break() {
    // The column at 10 particles per width to t = 0.3 s (T = 0.73), in 2-D and over a
    // periodic breadth of 9 spacings: the slab's front is the 2-D one (to 1 %; measured in the
    // runs of sphlab validate --quick: 0.15 % at 0.3 s, at most 0.17 % to 0.7 s), and its flow
    // stays in the x-y plane.
    let physics = Physics::default();
    let front_at = |s: &mut Setup<2>| {
        run_to(s, 0.3, |_| {});
        measure(&s.sim, &s.probe).front.expect("a dam-break front")
    };
    let flat = front_at(&mut setup::<2>(
        "kind = \"dam_break\"\nspacing = 0.1",
        WCSPH,
        &physics,
    ));
    let mut slab = setup::<3>(
        "kind = \"dam_break\"\ndim = 3\nspacing = 0.1\nbreadth = 0.9\nends = \"periodic\"",
        WCSPH,
        &physics,
    );
    run_to(&mut slab, 0.3, |_| {});
    let deep = measure(&slab.sim, &slab.probe)
        .front
        .expect("a dam-break front");
    assert!(
        (deep / flat - 1.0).abs() < 0.01,
        "front {deep:.4} m in the slab against {flat:.4} m in 2-D"
    );
    let p = &slab.sim.particles;
    let fluid = || (0..p.len()).filter(|&i| p.kind[i].is_fluid());
    let vz = fluid().map(|i| p.vel[i][2].abs()).fold(0.0f64, f64::max);
    let v = fluid().map(|i| p.vel[i].norm()).fold(0.0f64, f64::max);
    assert!(vz < 1e-6 * v, "z velocity {vz:.3e} against {v:.3e} m/s");
}

#[test]
fn a_3d_dfsph_column_stays_at_rest() {
    // The tank of validation/hydrostatic_3d.toml (0.9 m deep, 0.5 m x 0.5 m, walls on the
    // floor and four sides) at its quick spacing, 1 s, with its dfsph variant's tolerances:
    // bottom pressure measured 1.07 % off over the last third (sampled every step; 0.16 % at
    // 0.05 m), within the 2-D test's 2 %.
    let mut s = setup::<3>(
        "kind = \"hydrostatic\"\ndim = 3\nspacing = 0.1\nwidth = 0.5\nbreadth = 0.5",
        DFSPH_HYDROSTATIC,
        &Physics::default(),
    );
    assert_stays_at_rest(&mut s, 1.0, 0.9, 0.02);
}

/// Positions, velocities and densities as bits, in storage order.
fn state_bits<const D: usize>(s: &Setup<D>) -> Vec<u64> {
    let p = &s.sim.particles;
    (0..p.len())
        .flat_map(|i| {
            let mut v: Vec<u64> = p.pos[i].0.iter().map(|x| x.to_bits()).collect();
            v.extend(p.vel[i].0.iter().map(|x| x.to_bits()));
            v.push(p.rho[i].to_bits());
            v.push(u64::from(p.id[i]));
            v
        })
        .collect()
}

fn run_on<const D: usize>(threads: usize, scene: &str, method: &str, steps: usize) -> Vec<u64> {
    let physics = if method.contains("stokes") {
        van_keken_physics()
    } else {
        Physics::default()
    };
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
        .install(|| {
            let mut s = setup::<D>(scene, method, &physics);
            for _ in 0..steps {
                s.sim.advance().expect("stable");
            }
            state_bits(&s)
        })
}

#[test]
fn three_d_runs_are_identical_at_1_and_2_threads() {
    for (scene, method, steps) in [
        (
            "kind = \"dam_break\"\ndim = 3\nspacing = 0.08\nbreadth = 0.4\ntank_height = 2.2",
            MODERN,
            40,
        ),
        (
            "kind = \"dam_break\"\ndim = 3\nspacing = 0.08\nbreadth = 0.5\nends = \"periodic\"",
            DFSPH,
            40,
        ),
        (
            "kind = \"van_keken\"\ndim = 3\nspacing = 0.1\nbreadth = 0.5\nmodes_z = 1",
            STOKES,
            2,
        ),
    ] {
        let one = run_on::<3>(1, scene, method, steps);
        let two = run_on::<3>(2, scene, method, steps);
        // Eight numbers a particle: enough particles that the parallel passes split.
        assert!(one.len() > 8 * 600, "{scene}: too few particles to split");
        assert!(one == two, "{scene}: 1 and 2 threads differ");
    }
}

#[test]
fn the_stokes_box_extruded_along_z_starts_the_2d_flow() {
    // Van Keken 1a at 10 particles per height, 2-D, and extruded 5 spacings broad between
    // mirror planes (each neighbour seen across the end planes, and across both an end and a
    // side plane near the box's vertical edges): the first solve's vrms (measured: 2-D
    // 4.124e-4, extruded 4.19e-4 at 8 spacings; without the edge images +10 %).
    let physics = van_keken_physics();
    let flat = setup::<2>("kind = \"van_keken\"\nspacing = 0.1", STOKES, &physics);
    let deep = setup::<3>(
        "kind = \"van_keken\"\ndim = 3\nspacing = 0.1\nbreadth = 0.5",
        STOKES,
        &physics,
    );
    let vrms = |d: sphlab::diagnostics::Diagnostics| d.vrms;
    let v2 = vrms(sphlab::diagnostics::measure(&flat.sim, &flat.probe));
    let v3 = vrms(sphlab::diagnostics::measure(&deep.sim, &deep.probe));
    assert!(
        (v3 / v2 - 1.0).abs() < 0.03,
        "extruded vrms {v3:.4e} against 2-D {v2:.4e}"
    );
    // The extruded flow has no z velocity.
    let p = &deep.sim.particles;
    let vz = (0..p.len())
        .filter(|&i| p.kind[i].is_fluid())
        .map(|i| p.vel[i][2].abs())
        .fold(0.0f64, f64::max);
    assert!(vz < 1e-3 * v3, "z velocity {vz:.3e}");
}

#[test]
fn the_two_layer_linear_theory_gives_the_growth_rates_of_the_box() {
    // analysis/van_keken_linear.py: 1a, 1b, 1c; and the 3-D mode cos(pi x / W) cos(pi z / W)
    // of the 1a box, k = pi sqrt(2) / W, whose 2-D box has width W / sqrt(2) = 0.646443
    // (0.01562476).
    let k = std::f64::consts::PI / 0.9142;
    for (ratio, expected) in [(1.0, 0.01094019), (0.1, 0.04705484), (0.01, 0.10383462)] {
        let s = two_layer_growth_rate(k, 1.0, 0.2, ratio);
        assert!((s / expected - 1.0).abs() < 1e-6, "{ratio}: {s}");
    }
    let s = two_layer_growth_rate(std::f64::consts::SQRT_2 * k, 1.0, 0.2, 1.0);
    assert!((s / 0.01562476 - 1.0).abs() < 1e-5, "3-D mode: {s}");
    // The scene's own figure in its units: the 1a physics, 3-D, and twice the density
    // difference doubles it.
    let scene: Scene = toml::from_str("kind = \"van_keken\"\ndim = 3\nmodes_z = 1").unwrap();
    let Scene::VanKeken(vk) = &scene else {
        unreachable!()
    };
    let physics = van_keken_physics();
    let rate = vk.linear_growth_rate(&physics).expect("a lid");
    assert!((rate / 0.01562476 - 1.0).abs() < 1e-5, "{rate}");
    let heavier: Scene =
        toml::from_str("kind = \"van_keken\"\ndim = 3\nmodes_z = 1\ndensity_ratio = 1.02").unwrap();
    let doubled = heavier.kind().reference_growth_rate(&physics).unwrap();
    assert!((doubled / rate - 2.0).abs() < 1e-9, "{doubled}");
}
