//! A hydrostatic tank (Adami et al. 2012) with the modern method (Wendland C2, continuity
//! density with δ-SPH, Tait, symmetric pressure, Adami walls, symplectic, CFL step, a little
//! artificial viscosity) settles: the pressure at the bottom approaches `ρ0 g H` and the
//! fluid comes to rest.

use sphlab::diagnostics::measure;
use sphlab::physics::Physics;
use sphlab::scene::{Probe, Scene};
use sphlab::setup::build;
use sphlab::sim::method::Method;
use sphlab::sim::stability::Limits;

const SCENE: &str = "kind = \"hydrostatic\"\nspacing = 0.05";
const METHOD: &str = "viscosity = { monaghan1992 = { alpha = 0.02 } }\n\
                      density_diffusion = { molteni_colagrossi2009 = {} }";
const END_TIME: f64 = 1.5;
/// The average is taken over the last part of the run.
const AVERAGE_FROM: f64 = 1.0;

#[test]
fn hydrostatic_tank_settles_to_rho_g_h() {
    let scene: Scene = toml::from_str(SCENE).expect("scene parses");
    scene.validate().expect("scene is valid");
    let method: Method = toml::from_str(METHOD).expect("method parses");
    method.validate().expect("method is valid");
    let physics = Physics::default();
    let mut setup = build::<2>(&scene, &method, &physics, &Limits::default(), 1);
    let Probe::Hydrostatic { depth } = setup.probe else {
        panic!(
            "the hydrostatic scene has no hydrostatic probe: {:?}",
            setup.probe
        );
    };
    let rho0 = physics.rest_density;
    let g = physics.gravity[1].abs();
    let sim = &mut setup.sim;
    let dx = sim.params.spacing;

    let (mut err_sum, mut n_err) = (0.0, 0usize);
    let (mut pb_sum, mut yb_sum, mut n_b) = (0.0, 0.0, 0usize);
    let mut rms_sum = 0.0;
    let mut last_ke = f64::NAN;
    while sim.time < END_TIME {
        if let Err(f) = sim.advance() {
            panic!("the hydrostatic tank failed: {f}");
        }
        if sim.time < AVERAGE_FROM || !sim.step.is_multiple_of(10) {
            continue;
        }
        let d = measure(sim, &setup.probe);
        err_sum += d
            .bottom_pressure_error
            .expect("bottom pressure is measured");
        rms_sum += d.pressure_rms_error.expect("pressure error is measured");
        n_err += 1;
        last_ke = d.kinetic_energy;
        // And by hand: mean pressure and height of the fluid in the lowest 2 dx.
        let p = &sim.particles;
        for i in 0..p.len() {
            if p.kind[i].is_fluid() && p.pos[i][1] < 2.0 * dx {
                pb_sum += p.p[i];
                yb_sum += p.pos[i][1];
                n_b += 1;
            }
        }
    }
    assert!(
        n_err > 10,
        "too few samples ({n_err}) in the averaging window"
    );
    let probe_err = err_sum / n_err as f64;
    let rms = rms_sum / n_err as f64;
    let (pb, yb) = (pb_sum / n_b as f64, yb_sum / n_b as f64);
    let expected = rho0 * g * (depth - yb);
    let own_err = (pb - expected).abs() / expected;
    let full = rho0 * g * depth;
    assert!(
        probe_err < 0.05,
        "bottom pressure error averaged over t in [{AVERAGE_FROM}, {END_TIME}] s is {:.2} % \
         (over 5 %)",
        100.0 * probe_err
    );
    assert!(
        own_err < 0.05,
        "mean bottom pressure {pb:.1} Pa at mean height {yb:.4} m, expected ρ0 g (H - y) = \
         {expected:.1} Pa (ρ0 g H = {full:.1} Pa): error {:.2} %",
        100.0 * own_err
    );
    assert!(
        rms < 0.1,
        "RMS pressure error {rms:.3} of ρ0 g H over the settled tank"
    );
    // At rest: kinetic energy small against the potential energy scale m g H of the fluid.
    let fluid_mass: f64 = (0..sim.particles.len())
        .filter(|&i| sim.particles.kind[i].is_fluid())
        .map(|i| sim.particles.mass[i])
        .sum();
    assert!(
        last_ke < 1e-3 * fluid_mass * g * depth,
        "kinetic energy {last_ke:.3e} J/m is not small against m g H = {:.3e}: not settled",
        fluid_mass * g * depth
    );
}
