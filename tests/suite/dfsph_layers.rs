//! DFSPH's hydrostatic reference for layered fluids (`[method.dfsph] hydrostatic_reference`,
//! `sphlab::sim::dfsph`): a stably layered pair of fluids under a lid, a third and a whole
//! density apart, stays at rest to round-off.

use crate::harness::run_to;
use sphlab::physics::Physics;
use sphlab::scene::Scene;
use sphlab::setup::{build, Setup};
use sphlab::sim::method::Method;
use sphlab::sim::stability::Limits;

fn setup(scene: &str, method: &str) -> Setup<2> {
    let scene: Scene = toml::from_str(scene).expect("scene parses");
    let method: Method = toml::from_str(method).expect("method parses");
    method.validate().expect("method is valid");
    build::<2>(&scene, &method, &Physics::default(), &Limits::default(), 1)
}

/// The two-fluid method of the dfsph variants, with the hydrostatic reference.
const LAYERS: &str = r#"
integrator = "dfsph"
h_factor = 1.3
time_step = { cfl = { courant = 0.4, max_dt = 0.004 } }
dfsph = { max_density_iterations = 1000, hydrostatic_reference = true }
"#;

#[test]
fn a_stable_pair_of_fluids_under_a_lid_stays_at_rest_with_the_hydrostatic_reference() {
    // Without the reference the same box moves at 0.017-0.030 m/s by 0.24 s at spacing 0.025
    // (width 2 m; docs/dfsph.md); with it, 3e-12 m/s. The lid makes the box filled, so the
    // solves also take their first iterations as plain Jacobi (at the default spectral radius
    // 0.99 the Chebyshev polynomial otherwise amplifies round-off by about 1.3x a step).
    for ratio in [1.0 / 3.0, 0.7, 1.0] {
        let mut s = setup(
            &format!(
                "kind = \"layered\"\nspacing = 0.025\nwidth = 0.5\nlight_thickness = 0.25\n\
                 heavy_thickness = 0.25\ndensity_ratio = {ratio}\nlid = true"
            ),
            LAYERS,
        );
        let mut vrms = 0.0f64;
        run_to(&mut s, 0.3, |d| vrms = vrms.max(d.vrms));
        assert!(
            vrms < 1e-9,
            "density ratio {ratio:.3}: vrms reached {vrms:.3e} m/s"
        );
    }
}
