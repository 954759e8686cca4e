//! Every scene builds and runs, and the report's method fails where it should.
//!
//! - Each scene kind runs its defaults (at a modest resolution) for a few hundred steps with
//!   the modern method without the stability monitor firing.
//! - Each scene honours `n_particles` on a lattice, and has boundary particles on exactly the
//!   sides where it has walls, thick enough to complete the kernel support.
//! - The report's method (poly6 with a fixed h, summation density, linear equation of state,
//!   Clavet pressure and viscosity, Lennard-Jones walls, forward Euler with a fixed step,
//!   random initial positions) survives a few hundred steps of the report's 2000-particle box
//!   and fails, with a reason, with too large a step or too many particles at the same h.

use sphlab::physics::Physics;
use sphlab::scene::Scene;
use sphlab::setup::{build, Setup};
use sphlab::sim::kernel::{Kernel, WendlandC2};
use sphlab::sim::method::Method;
use sphlab::sim::particles::Kind;
use sphlab::sim::stability::{Failure, Limits};

const MODERN: &str = "viscosity = { monaghan1992 = {} }\n\
                      density_diffusion = { molteni_colagrossi2009 = {} }";

/// Every scene kind, with a spacing giving 600-1600 fluid particles.
const SCENES: [&str; 6] = [
    "kind = \"box\"\nspacing = 0.025",
    "kind = \"dam_break\"\nspacing = 0.05",
    "kind = \"sloped_bed\"\nspacing = 0.04",
    "kind = \"layered\"\nspacing = 0.04",
    "kind = \"hydrostatic\"\nspacing = 0.05",
    "kind = \"rayleigh_taylor\"\nspacing = 0.0125",
];

fn setup(scene: &str, method: &str, seed: u64) -> Setup<2> {
    let scene: Scene = toml::from_str(scene).expect("scene parses");
    scene.validate().expect("scene is valid");
    let method: Method = toml::from_str(method).expect("method parses");
    method.validate().expect("method is valid");
    build(
        &scene,
        &method,
        &Physics::default(),
        &Limits::default(),
        seed,
    )
}

/// Runs `steps` steps, returning the first failure.
fn run(s: &mut Setup<2>, steps: usize) -> Result<(), Failure> {
    for _ in 0..steps {
        s.sim.advance()?;
    }
    Ok(())
}

#[test]
fn every_scene_runs_with_the_modern_method() {
    for scene in SCENES {
        let mut s = setup(scene, MODERN, 1);
        assert!(
            s.n_fluid > 500,
            "{scene}: only {} fluid particles",
            s.n_fluid
        );
        if let Err(f) = run(&mut s, 300) {
            panic!("{scene}: the modern method failed: {f}");
        }
        assert_eq!(
            s.sim.particles.n_fluid(),
            s.n_fluid,
            "{scene}: fluid count changed"
        );
        assert!(s.sim.time > 0.0 && s.sim.step == 300);
    }
}

#[test]
fn modern_method_keeps_every_fluid_near_its_rest_density() {
    // Weakly compressible SPH with c0 = 10 v_max keeps density within about 1 % of rest; the
    // mean error over each fluid must stay under 2 % in every scene, two-fluid ones included.
    let mut bad = Vec::new();
    for scene in SCENES {
        let mut s = setup(scene, MODERN, 1);
        if let Err(f) = run(&mut s, 300) {
            panic!("{scene}: the modern method failed: {f}");
        }
        let p = &s.sim.particles;
        let rest = &s.sim.params.rest_density;
        let mut err = vec![(0.0, 0usize); rest.len()];
        for i in 0..p.len() {
            if p.kind[i].is_fluid() {
                let k = p.kind[i].index();
                err[k].0 += (p.rho[i] / rest[k] - 1.0).abs();
                err[k].1 += 1;
            }
        }
        for (k, (sum, n)) in err.into_iter().enumerate() {
            if n == 0 {
                continue;
            }
            let mean = sum / n as f64;
            if mean >= 0.02 {
                bad.push(format!(
                    "{}: fluid {k} (rest density {}) has a mean density error of {:.2} % after \
                     300 steps",
                    scene.replace('\n', ", "),
                    rest[k],
                    100.0 * mean
                ));
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn scenes_honour_n_particles_on_a_lattice() {
    // A lattice that fills the fluid's width with whole columns cannot hit every count: with
    // `nx` columns the achievable counts are about `2/nx` apart (8 % for the Rayleigh-Taylor
    // box at 1000 particles). From 2000 particles on, 5 % is always achievable.
    let kinds = [
        "box",
        "dam_break",
        "sloped_bed",
        "layered",
        "hydrostatic",
        "rayleigh_taylor",
    ];
    for kind in kinds {
        for n in (2000usize..=6000).step_by(97) {
            for dist in ["lattice", "jittered"] {
                let text =
                    format!("kind = \"{kind}\"\nn_particles = {n}\ndistribution = \"{dist}\"");
                let s = setup(&text, MODERN, 3);
                let rel = (s.n_fluid as f64 - n as f64).abs() / n as f64;
                assert!(
                    rel < 0.05,
                    "{kind} ({dist}) asked for {n} particles and built {} ({:.1} % off)",
                    s.n_fluid,
                    100.0 * rel
                );
            }
        }
        // The random distribution places exactly the count asked for.
        let text = format!("kind = \"{kind}\"\nn_particles = 1234\ndistribution = \"random\"");
        let s = setup(&text, MODERN, 3);
        assert_eq!(s.n_fluid, 1234, "{kind} (random)");
    }
}

/// Which sides of the container carry wall particles, from their positions against the
/// container `[0, width] x [0, top]`.
struct Sides {
    bottom: usize,
    left: usize,
    right: usize,
    top: usize,
}

fn sides(s: &Setup<2>, width: f64, top: f64) -> Sides {
    let p = &s.sim.particles;
    let mut out = Sides {
        bottom: 0,
        left: 0,
        right: 0,
        top: 0,
    };
    for i in 0..p.len() {
        if p.kind[i] != Kind::BOUNDARY {
            continue;
        }
        // On or behind each wall line (Lennard-Jones walls sit on it), away from the corners
        // (side walls are extended past them).
        let x = p.pos[i];
        let along_x = x[0] > 0.0 && x[0] < width;
        let along_y = x[1] > 0.0 && x[1] < top;
        if x[1] <= 0.0 && along_x {
            out.bottom += 1;
        }
        if x[0] <= 0.0 && along_y {
            out.left += 1;
        }
        if x[0] >= width && along_y {
            out.right += 1;
        }
        if x[1] >= top && along_x {
            out.top += 1;
        }
    }
    out
}

#[test]
fn walls_are_where_the_scene_has_walls() {
    // (scene, container width, container top, lid, periodic in x)
    let cases = [
        ("kind = \"box\"\nspacing = 0.025", 1.0, 1.0, false, false),
        (
            "kind = \"box\"\nspacing = 0.025\nlid = true",
            1.0,
            1.0,
            true,
            false,
        ),
        (
            "kind = \"dam_break\"\nspacing = 0.05",
            4.0,
            3.0,
            false,
            false,
        ),
        ("kind = \"layered\"\nspacing = 0.04", 2.0, 0.5, true, false),
        (
            "kind = \"layered\"\nspacing = 0.04\nlid = false",
            2.0,
            0.5,
            false,
            false,
        ),
        (
            "kind = \"hydrostatic\"\nspacing = 0.05",
            2.0,
            1.0,
            false,
            false,
        ),
        (
            "kind = \"rayleigh_taylor\"\nspacing = 0.0125",
            0.25,
            1.0,
            true,
            true,
        ),
    ];
    for (scene, width, top, lid, periodic) in cases {
        for boundary in ["adami2012", "crespo2007", "liu2003"] {
            let method = format!("{MODERN}\nboundary = \"{boundary}\"");
            let s = setup(scene, &method, 1);
            let n_wall = s.sim.particles.len() - s.n_fluid;
            assert!(n_wall > 0, "{scene} ({boundary}): no boundary particles");
            let w = sides(&s, width, top);
            assert!(w.bottom > 0, "{scene} ({boundary}): no bottom wall");
            if periodic {
                assert_eq!(
                    (w.left, w.right),
                    (0, 0),
                    "{scene} ({boundary}): walls on the periodic sides"
                );
                assert!(s.sim.domain.periodic[0], "{scene}: not periodic in x");
            } else {
                assert!(w.left > 0, "{scene} ({boundary}): no left wall");
                assert!(w.right > 0, "{scene} ({boundary}): no right wall");
            }
            if lid {
                assert!(w.top > 0, "{scene} ({boundary}): no lid");
            } else {
                assert_eq!(w.top, 0, "{scene} ({boundary}): a lid on an open container");
            }
        }
    }
}

#[test]
fn particle_walls_complete_the_kernel_support() {
    // With Adami (or Crespo) walls, the fluid and wall particles together fill the kernel
    // support of a fluid particle in the bottom corner: Σ_j W_ij dx^2 ≈ 1 (it would be about
    // 1/4 without walls).
    for scene in SCENES {
        let s = setup(scene, MODERN, 1);
        let p = &s.sim.particles;
        let dx = s.sim.params.spacing;
        let k = WendlandC2::new::<2>(s.sim.params.h);
        // The fluid particle nearest the origin (the bottom-left corner of the container).
        let corner = (0..p.len())
            .filter(|&i| p.kind[i].is_fluid())
            .min_by(|&a, &b| p.pos[a].norm().total_cmp(&p.pos[b].norm()))
            .expect("fluid particles");
        let sum: f64 = (0..p.len())
            .map(|j| {
                let r = s.sim.domain.delta(p.pos[corner], p.pos[j]).norm();
                Kernel::<2>::w(&k, r) * dx * dx
            })
            .sum();
        assert!(
            (sum - 1.0).abs() < 0.05,
            "{scene}: Σ W dx^2 = {sum:.3} at the corner particle {:?}: walls too thin",
            p.pos[corner]
        );
    }
}

/// The report's method, with the values found to run the report's 2000-particle box: poly6
/// with h = 0.05 m (about 30 neighbours), `k = 1e-5`, `k_near = 1e-11`, `σ = 0.02`,
/// `β = 0.01` (the report's units: forces divided by the particle mass), step 1e-4 s.
fn report_method(dt: f64) -> String {
    format!(
        "kernel = \"poly6\"\nh = 0.05\ndensity = \"summation\"\n\
         eos = {{ linear = {{ k = 1e-5 }} }}\n\
         pressure = {{ clavet2005 = {{ k_near = 1e-11 }} }}\n\
         viscosity = {{ clavet2005 = {{ sigma = 0.02, beta = 0.01 }} }}\n\
         boundary = {{ liu2003 = {{}} }}\nintegrator = \"forward_euler\"\n\
         time_step = {{ fixed = {{ dt = {dt} }} }}"
    )
}

fn report_box(n: usize) -> String {
    format!("kind = \"box\"\nn_particles = {n}\ndistribution = \"random\"")
}

/// The reasons a blow-up or a leak is reported with.
const REASONS: [&str; 5] = [
    "non_finite",
    "crossed_wall",
    "left_domain",
    "speed_limit",
    "density_error",
];

fn assert_meaningful(f: &Failure, what: &str) {
    let tag = f.reason.tag();
    assert!(REASONS.contains(&tag), "{what}: unknown reason tag {tag}");
    let text = f.to_string();
    assert!(
        text.starts_with(tag) && text.contains(&format!("step {}", f.step)),
        "{what}: the failure message does not name its reason and step: {text}"
    );
    assert!(f.step > 0, "{what}: failure before the first step");
}

#[test]
fn report_method_runs_the_report_box() {
    let mut s = setup(&report_box(2000), &report_method(1e-4), 2);
    assert_eq!(s.n_fluid, 2000);
    if let Err(f) = run(&mut s, 300) {
        panic!("the report's method failed on its own 2000-particle box: {f}");
    }
}

#[test]
fn report_method_fails_with_too_large_a_step() {
    let mut s = setup(&report_box(2000), &report_method(1e-2), 2);
    match run(&mut s, 300) {
        Ok(()) => panic!("forward Euler with dt = 1e-2 s survived 300 steps"),
        Err(f) => {
            assert_meaningful(&f, "dt = 1e-2");
            assert!(
                f.step <= 20,
                "dt = 1e-2 failed only at step {}: {f}",
                f.step
            );
        }
    }
}

#[test]
fn report_method_fails_with_too_many_particles_at_fixed_h() {
    // Six times the particles at the same h: six times the neighbours, each a sixth of the
    // mass, so the report's per-mass forces are about 36 times stiffer and the fixed step
    // no longer holds the fluid inside the one-layer Lennard-Jones walls.
    let mut s = setup(&report_box(12000), &report_method(1e-4), 2);
    match run(&mut s, 300) {
        Ok(()) => panic!("the report's method survived 300 steps with 12000 particles"),
        Err(f) => assert_meaningful(&f, "12000 particles"),
    }
}

#[test]
fn the_axis_interface_is_where_the_colour_is_one_half_between_the_lattice_rows() {
    // `bubble_axis` and `spike_axis` at t = 0 against a hand count: the Rayleigh-Taylor box
    // (W = 0.25, interface 0.5 + 0.025 cos(2π x/W)) at spacing 0.0125 has its rows at
    // (i + 1/2) dx. Within the colour kernel's radius (2 dx) of the bubble's axis (x = 0, the
    // periodic seam) every column (x = ±0.00625, ±0.01875) is light up to the row at 0.51875
    // and heavy from 0.53125 on, so the colour is one half midway, at 0.525; on the spike's
    // axis (x = W/2) every column is light up to 0.46875 and heavy from 0.48125, so 0.475:
    // the seeded interface's crest and trough, where the extreme particles (`interface_max`,
    // `spike_height`) lie half a spacing inside their fluids. A flat interface (amplitude 0)
    // gives 0.5 on both axes.
    for (amplitude, bubble, spike, top_light, low_heavy) in [
        (0.1, 0.525, 0.475, 0.51875, 0.48125),
        (0.0, 0.5, 0.5, 0.49375, 0.50625),
    ] {
        let scene =
            format!("kind = \"rayleigh_taylor\"\nspacing = 0.0125\namplitude = {amplitude}");
        let s = setup(&scene, MODERN, 1);
        let d = sphlab::diagnostics::measure(&s.sim, &s.probe);
        let near = |got: Option<f64>, want: f64, what: &str| {
            let got = got.unwrap_or_else(|| panic!("amplitude {amplitude}: no {what}"));
            assert!(
                (got - want).abs() < 1e-9,
                "amplitude {amplitude}: {what} {got} against {want}"
            );
        };
        near(d.bubble_axis, bubble, "bubble_axis");
        near(d.spike_axis, spike, "spike_axis");
        near(d.interface_max, top_light, "interface_max");
        near(d.spike_height, low_heavy, "spike_height");
    }
}
