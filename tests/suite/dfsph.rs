//! The DFSPH integrator (`method.integrator = "dfsph"`, `sphlab::sim::dfsph`): a column at
//! rest stays at rest, an incompressible column holds its volume to the solver's tolerance,
//! the results do not depend on the thread count, and a solve that cannot converge ends the
//! run as unstable with its reason.

use crate::harness::{assert_stays_at_rest, run_to};
// The method and physics as validation/dam_break.toml gives them: `sphlab bench --case
// standard`'s.
use sphlab::bench::{DFSPH as DFSPH_DAM_BREAK, DFSPH_PEER_TOLERANCE, DFSPH_PHYSICS};
use sphlab::physics::Physics;
use sphlab::scene::Scene;
use sphlab::setup::{build, Setup};
use sphlab::sim::method::Method;
use sphlab::sim::stability::Limits;
use sphlab::validation::{reference, rms_relative_error};

/// The default solve at steps of at most 1 ms.
const DFSPH: &str = r#"
integrator = "dfsph"
h_factor = 1.0
time_step = { cfl = { courant = 0.4, max_dt = 0.001 } }
"#;

/// The method as validation/hydrostatic.toml gives it.
const DFSPH_HYDROSTATIC: &str = r#"
integrator = "dfsph"
h_factor = 1.0
time_step = { cfl = { courant = 0.4, max_dt = 0.005 } }
dfsph = { density_tolerance = 1e-5, divergence_tolerance = 1e-5 }
"#;

fn setup(scene: &str, method: &str) -> Setup<2> {
    setup_with(scene, method, "")
}

/// As [`setup`], with the keys `physics` of a `[physics]` table.
fn setup_with(scene: &str, method: &str, physics: &str) -> Setup<2> {
    let scene: Scene = toml::from_str(scene).expect("scene parses");
    let method: Method = toml::from_str(method).expect("method parses");
    method.validate().expect("method is valid");
    let physics: Physics = toml::from_str(physics).expect("physics parses");
    build::<2>(&scene, &method, &physics, &Limits::default(), 1)
}

/// The dam-break variant (method and physics) at `spacing`.
fn dam_break_variant(spacing: f64) -> Setup<2> {
    setup_with(
        &format!("kind = \"dam_break\"\nspacing = {spacing}"),
        DFSPH_DAM_BREAK,
        DFSPH_PHYSICS,
    )
}

/// Runs to `end` s, calling `each` on every step's diagnostics.
#[test]
fn a_hydrostatic_column_stays_at_rest() {
    // The tank of validation/hydrostatic.toml (depth 0.9 m) at its quick spacing, 1 s.
    let mut s = setup("kind = \"hydrostatic\"\nspacing = 0.1", DFSPH_HYDROSTATIC);
    assert_stays_at_rest(&mut s, 1.0, 0.9, 0.02);
}

#[test]
fn the_hydrostatic_tank_at_spacing_0_05_has_its_bottom_pressure_within_half_a_percent() {
    // validation/hydrostatic.toml's dfsph variant at spacing 0.05 (720 fluid particles), 1 s:
    // the accelerated solve converges the smooth pressure modes (Jacobi at the default
    // density tolerance: 1.9 %).
    let mut s = setup("kind = \"hydrostatic\"\nspacing = 0.05", DFSPH_HYDROSTATIC);
    let mut bottom = Vec::new();
    run_to(&mut s, 1.0, |d| bottom.extend(d.bottom_pressure_error));
    let late = &bottom[2 * bottom.len() / 3..];
    let mean_bottom = late.iter().sum::<f64>() / late.len() as f64;
    assert!(
        mean_bottom < 0.005,
        "bottom pressure {:.2} % off over the last third",
        100.0 * mean_bottom
    );
}

#[test]
fn an_incompressible_column_holds_its_volume() {
    // A dam break: every step's mean compression is within the density tolerance (1e-4)
    // up to the last iteration's linearisation (1.5 x), and the stored density, the
    // solver's number density, says so.
    let mut s = setup("kind = \"dam_break\"\nspacing = 0.05", DFSPH);
    let tolerance = 1e-4;
    let mut worst = 0.0f64;
    let mut iterations = 0.0f64;
    run_to(&mut s, 0.4, |d| {
        worst = worst.max(d.mean_density_error);
        let solve = d.get("density_solve_error").expect("a dfsph column");
        assert!(solve <= tolerance, "density solve error {solve:.3e}");
        iterations = iterations.max(d.get("density_iterations").expect("a dfsph column"));
    });
    assert!(
        worst <= 1.5 * tolerance,
        "mean density error reached {worst:.3e}"
    );
    assert!(iterations >= 2.0, "the solve iterates ({iterations})");
    // The dam-break variant's steps (Courant 0.6, up to 2 ms) carry a larger linearisation
    // error (measured 3.4e-4 at 0.05, 6.8e-4 at 0.02 to 0.7 s): within the issue's 0.1 %.
    let mut s = dam_break_variant(0.05);
    let mut worst = 0.0f64;
    run_to(&mut s, 0.4, |d| {
        worst = worst.max(d.mean_density_error);
        let solve = d.get("density_solve_error").expect("a dfsph column");
        assert!(solve <= tolerance, "density solve error {solve:.3e}");
    });
    assert!(worst <= 1e-3, "mean density error reached {worst:.3e}");
}

#[test]
fn at_the_peers_tolerance_the_dam_break_keeps_its_density_within_a_tenth_of_a_percent() {
    // The bench's `dfsph_peer_tolerance` row (density and divergence solves to 0.1 %, as
    // SPlisHSPlasH's dam-break scene) at spacing 0.04 to 0.7 s: every step's mean density
    // error is within the issue's 0.1 % (measured every step: at most 0.066 %; at spacings
    // 0.05 / 0.02: 0.066 / 0.065 %; 0.067 % at 0.01 every 20 steps), in fewer density
    // iterations than at the default 0.01 % (4.7 against 11.0 a step).
    let iterations = |definition: &str| {
        let mut s = setup_with(
            "kind = \"dam_break\"\nspacing = 0.04",
            definition,
            DFSPH_PHYSICS,
        );
        let (mut worst, mut total, mut steps) = (0.0f64, 0.0, 0.0);
        run_to(&mut s, 0.7, |d| {
            worst = worst.max(d.mean_density_error);
            total += d.get("density_iterations").expect("a dfsph column");
            steps += 1.0;
        });
        (worst, total / steps)
    };
    let (worst, peer) = iterations(DFSPH_PEER_TOLERANCE);
    assert!(worst <= 1e-3, "mean density error reached {worst:.3e}");
    let (_, default) = iterations(DFSPH_DAM_BREAK);
    assert!(
        peer < default,
        "density iterations a step: {peer:.1} at 0.1 %, {default:.1} at 0.01 %"
    );
}

/// The surge front's rms error against Martin & Moyce (1952) to T = 3 of a dam break at
/// spacing 0.04 to 1 s, the front measured after every step.
fn front_error(mut s: Setup<2>) -> f64 {
    let a = 1.0f64;
    let scale = (2.0 * 9.81 / a).sqrt();
    let mut front = Vec::new();
    run_to(&mut s, 1.0, |d| {
        front.push((d.time * scale, d.front.expect("a dam-break front") / a));
    });
    let data = reference::points(reference::MARTIN_MOYCE_FRONT, "T", "Z");
    rms_relative_error(&front, &data, 3.0, 0.0).expect("the front spans the points")
}

#[test]
fn the_viscosity_brings_the_dam_break_front_towards_martin_and_moyce() {
    // validation/dam_break.toml's dfsph variant at resolution 25 (spacing 0.04): its viscosity
    // (1e-3 m^2/s, no-slip walls) slows the surge front, inviscid ahead of the experiment
    // from T = 0.8 on (docs/dfsph.md). Measured: 10.6 % viscous, 12.4 % inviscid (wcsph
    // 10.5 % in sphlab validate).
    let viscous = front_error(dam_break_variant(0.04));
    let inviscid = front_error(setup(
        "kind = \"dam_break\"\nspacing = 0.04",
        &DFSPH_DAM_BREAK.replace("viscosity = \"morris1997\"\n", ""),
    ));
    assert!(viscous < 0.11, "viscous front error {viscous:.4}");
    assert!(
        inviscid > viscous + 0.01,
        "inviscid {inviscid:.4}, viscous {viscous:.4}"
    );
}

/// Bits of every particle's position, velocity and pressure after `steps` steps.
fn state(threads: usize, steps: usize) -> Vec<(u32, [u64; 5])> {
    crate::harness::bits_after(threads, steps, true, || dam_break_variant(0.02))
}

#[test]
fn one_and_two_threads_agree_bitwise() {
    let one = state(1, 40);
    let two = state(2, 40);
    assert_eq!(one.len(), two.len());
    let differ = one.iter().zip(&two).filter(|(a, b)| a != b).count();
    assert_eq!(
        differ, 0,
        "{differ} particles differ between 1 and 2 threads"
    );
}

#[test]
fn a_solve_that_cannot_converge_is_an_unstable_run_with_its_reason() {
    let mut s = setup(
        "kind = \"dam_break\"\nspacing = 0.1",
        &format!("{DFSPH}dfsph = {{ density_tolerance = 1e-12, max_density_iterations = 1, max_unconverged_steps = 3 }}"),
    );
    let failure = (0..20)
        .find_map(|_| s.sim.advance().err())
        .expect("the run fails");
    let text = failure.to_string();
    assert!(
        text.contains("solver_failed") && text.contains("density solve did not converge"),
        "{text}"
    );
}

#[test]
fn the_keys_are_checked() {
    for (method, key) in [
        (
            "integrator = \"dfsph\"\ndfsph = { density_tolerance = 0 }",
            "method.dfsph.density_tolerance",
        ),
        ("dfsph = {}", "method.dfsph is only used"),
        (
            "integrator = \"dfsph\"\ndfsph = { spectral_radius = 1 }",
            "method.dfsph.spectral_radius",
        ),
        (
            "integrator = \"dfsph\"\nboundary = { liu2003 = {} }",
            "liu2003",
        ),
        (
            "integrator = \"dfsph\"\nviscosity = { monaghan1992 = {} }",
            "not a physical viscosity",
        ),
    ] {
        let m: Method = toml::from_str(method).expect("parses");
        let e = m.validate().expect_err(method);
        assert!(e.contains(key), "{method}: {e}");
    }
    assert!(toml::from_str::<Method>("integrator = \"dfsph\"\ndfsph = { tolerance = 1 }").is_err());
}

#[test]
fn the_finite_depth_linear_theory_matches_a_hand_computed_rate_and_its_limits() {
    use sphlab::scene::finite_depth_growth_rate as sigma;
    use std::f64::consts::PI;
    // diapir_mass_ratio.toml at ratio 1.3: k = 2π/2 m, light 0.2 m of 1000, heavy 0.3 m of
    // 1300. By hand: coth(0.3π) = 1.35759, coth(0.2π) = 1.79569, σ² = 9.81 π 300 /
    // (1300 x 1.35759 + 1000 x 1.79569) = 2.59630, σ = 1.61130 1/s.
    let (k, g) = (PI, 9.81);
    let s = sigma(k, g, (1000.0, 0.2), (1300.0, 0.3), 0.0);
    assert!((s - 1.61130).abs() < 1e-4, "σ = {s}");
    // Deep layers: g k A.
    let deep = sigma(k, g, (1000.0, 50.0), (1300.0, 50.0), 0.0);
    let gka = (g * k * 300.0 / 2300.0).sqrt();
    assert!((deep - gka).abs() < 1e-9 * gka, "{deep} against {gka}");
    // The viscous correction: sqrt(σ_i² + ν² k⁴) − ν k², below the inviscid rate.
    let nu = 0.01;
    let viscous = sigma(k, g, (1000.0, 0.2), (1300.0, 0.3), nu);
    let expected = (s * s + nu * nu * k.powi(4)).sqrt() - nu * k * k;
    assert!((viscous - expected).abs() < 1e-12 && viscous < s);
    // Equal densities and a stable pair do not grow.
    assert_eq!(sigma(k, g, (1000.0, 0.2), (1000.0, 0.3), nu), 0.0);
    assert_eq!(sigma(k, g, (1300.0, 0.2), (1000.0, 0.3), 0.0), 0.0);
    // The scene's own rate: the summary's linear_growth_rate of diapir_mass_ratio.toml.
    let scene: Scene = toml::from_str(
        "kind = \"layered\"\nwidth = 2.0\nlight_thickness = 0.2\nheavy_thickness = 0.3\n\
         density_ratio = 1.3\nperturbation = 0.05",
    )
    .unwrap();
    let physics = Physics {
        viscosity: 0.0,
        ..Physics::default()
    };
    let rate = scene.kind().reference_growth_rate(&physics).expect("a lid");
    assert!((rate - s).abs() < 1e-12, "{rate} against {s}");
}

/// Two-fluid DFSPH as the dfsph variant of diapir_mass_ratio.toml gives it (and that of
/// rayleigh_taylor.toml did before it took `h_factor = 1.6`).
const DFSPH_TWO_FLUIDS: &str = r#"
integrator = "dfsph"
h_factor = 1.3
time_step = { cfl = { courant = 0.4, max_dt = 0.002 } }
dfsph = { max_density_iterations = 1000 }
"#;

#[test]
fn a_stably_stratified_pair_of_fluids_stays_at_rest_and_keeps_each_fluids_volume() {
    // The layered box with the upper fluid a third as dense as the lower one, no lid, 0.3 s.
    // Under a lid the same pair does not stay at rest (vrms 1.05 m/s, 1,000 iterations a
    // step; docs/dfsph.md, "Two fluids"), while one fluid there stays at rest to 1e-6 m/s.
    let s = setup(
        "kind = \"layered\"\nspacing = 0.025\nwidth = 0.5\nlight_thickness = 0.25\n\
         heavy_thickness = 0.25\ndensity_ratio = 0.3333333333333333\nlid = false",
        DFSPH_TWO_FLUIDS,
    );
    let depth: f64 = 0.5;
    let free_fall = (9.81 * depth).sqrt();
    // Per fluid: the volume Σ_i V_i (1 + C_i)⁻¹ of its particles, from the stored density.
    let volume = |s: &Setup<2>, fluid: u8| -> f64 {
        let p = &s.sim.particles;
        (0..p.len())
            .filter(|&i| p.kind[i].0 == fluid)
            .map(|i| p.mass[i] / p.rho[i])
            .sum()
    };
    // Per fluid: the mean height of its particles.
    let height = |s: &Setup<2>, fluid: u8| -> f64 {
        let p = &s.sim.particles;
        let ys: Vec<f64> = (0..p.len())
            .filter(|&i| p.kind[i].0 == fluid)
            .map(|i| p.pos[i][1])
            .collect();
        ys.iter().sum::<f64>() / ys.len() as f64
    };
    let v0 = [volume(&s, 0), volume(&s, 1)];
    let y0 = [height(&s, 0), height(&s, 1)];
    let (mut vrms, mut drift, mut sink) = (0.0f64, 0.0f64, 0.0f64);
    let mut sim = s;
    run_to(&mut sim, 0.3, |d| vrms = vrms.max(d.vrms));
    for f in 0..2u8 {
        drift = drift.max((volume(&sim, f) / v0[f as usize] - 1.0).abs());
        sink = sink.max((height(&sim, f) - y0[f as usize]).abs());
    }
    assert!(
        sink < 0.1 * 0.025,
        "a fluid's mean height moved by {sink:.2e} m"
    );
    assert!(
        vrms < 0.03 * free_fall,
        "vrms reached {vrms:.3e} m/s, {:.3} % of sqrt(g H)",
        100.0 * vrms / free_fall
    );
    assert!(
        drift < 1e-3,
        "a fluid's volume changed by {:.3} %",
        100.0 * drift
    );
}

#[test]
fn the_seeded_modes_amplitude_is_the_cosine_moment_of_the_light_fluids_volume() {
    // `interface_mode` at t = 0 against the same moment counted by hand (a short script over
    // the lattice sites (c + 1/2) dx below the seeded interface): the box of
    // diapir_mass_ratio.toml (W = 2, spacing 0.02) with a = 0.05 holds the staircase whose
    // mode is 0.0456227, with a = 0.02 0.0223186; a 3-D box (1 m square, spacing 0.05,
    // a = 0.1, modes_z = 1: cos(2π x) cos(2π z)) 0.1005098; a flat interface none.
    let physics = Physics::default();
    let mode = |scene: &str, dim: u32| {
        let scene: Scene = toml::from_str(scene).expect("scene parses");
        scene.validate().expect("scene is valid");
        let method: Method = toml::from_str(DFSPH_TWO_FLUIDS).expect("method parses");
        let limits = Limits::default();
        let a = if dim == 3 {
            let s = build::<3>(&scene, &method, &physics, &limits, 1);
            sphlab::diagnostics::measure(&s.sim, &s.probe).interface_mode
        } else {
            let s = build::<2>(&scene, &method, &physics, &limits, 1);
            sphlab::diagnostics::measure(&s.sim, &s.probe).interface_mode
        };
        a.expect("a layered box has a seeded mode")
    };
    let box2 = "kind = \"layered\"\nspacing = 0.02\nwidth = 2.0\nlight_thickness = 0.2\n\
                heavy_thickness = 0.3\nlid = true\ndensity_ratio = 1.3\n";
    for (a, expected) in [(0.05, 0.0456227), (0.02, 0.0223186), (0.0, 0.0)] {
        let got = mode(&format!("{box2}perturbation = {a}"), 2);
        assert!(
            (got - expected).abs() < 1e-6,
            "a = {a}: {got} against {expected}"
        );
    }
    let box3 = "kind = \"layered\"\ndim = 3\nspacing = 0.05\nwidth = 1.0\nbreadth = 1.0\n\
                light_thickness = 0.2\nheavy_thickness = 0.2\nlid = true\ndensity_ratio = 1.3\n\
                perturbation = 0.1\nmodes_z = 1";
    let got = mode(box3, 3);
    assert!(
        (got - 0.1005098).abs() < 1e-6,
        "3-D: {got} against 0.1005098"
    );
}
