//! The creeping-flow integrator (`integrator = "stokes"`) and the van Keken scene: the first
//! solve against linear theory, a flat layering stays nearly at rest, the solver's
//! statistics reach `diagnostics.csv`, and inconsistent definitions are refused before
//! anything runs.

use crate::charts_common::require_python;
use crate::harness::{assert_refused, col, expect_exit, read_csv, scratch, write};
use std::process::Command;

/// vrms of case 1a at t = 0 from linear theory (`analysis/van_keken_linear.py`, whose growth
/// rate is the benchmark's theoretical 0.01094019).
const VRMS_LINEAR: f64 = 1.853027e-4;

const BOX: &str = r#"
name = "vk"
[scene]
kind = "van_keken"
spacing = 0.05
amplitude = 0.0
[physics]
gravity = [0.0, -10.0]
viscosity = 0.1
[method]
integrator = "stokes"
time_step = { cfl = { courant = 0.2, max_dt = 5.0 } }
[run]
end_time = 20.0
diagnostics_every = 1
[output]
recording = false
"#;

/// `vrms` of every row of a run of `text`, with the run's diagnostics.
fn run_vrms(dir: &std::path::Path, text: &str) -> (Vec<String>, Vec<Vec<String>>, Vec<f64>) {
    write(dir, "vk.toml", text);
    expect_exit(dir, &["run", "vk.toml", "--out", "out", "--force"], 0);
    let (h, rows) = read_csv(&dir.join("out/vk/runs/run/diagnostics.csv"));
    let v = rows
        .iter()
        .map(|r| r[col(&h, "vrms")].parse().unwrap())
        .collect();
    (h, rows, v)
}

#[test]
fn a_flat_layering_stays_at_rest_and_the_solver_reports_its_cost() {
    let dir = scratch("stokes-rest");
    // Layer-mean buoyancy (the default): a flat layering's weight is a function of height
    // only, which the pressure balances up to its discretisation error (measured at 20 per
    // height: vrms 1.6e-5, steady; 2.8e-6 at 40 per height).
    let (h, rows, vrms) = run_vrms(&dir, BOX);
    assert!(rows.len() >= 4, "{} rows", rows.len());
    assert!(vrms.iter().all(|&v| v < 0.1 * VRMS_LINEAR), "{vrms:?}");
    assert!(vrms[vrms.len() - 1] < 1.1 * vrms[0], "{vrms:?}");
    for r in &rows {
        let unknowns: f64 = r[col(&h, "solver_unknowns")].parse().unwrap();
        assert_eq!(
            unknowns,
            2.0 * 18.0 * 20.0,
            "two velocity components per particle"
        );
        assert!(r[col(&h, "solver_nonzeros")].parse::<f64>().unwrap() > unknowns);
        assert!(r[col(&h, "solver_seconds")].parse::<f64>().unwrap() >= 0.0);
        // About π (2h)² / dx² = 21 neighbours at the default h = 1.3 dx, from the solver's
        // own lists.
        let neighbours: f64 = r[col(&h, "mean_neighbours")].parse().unwrap();
        assert!((15.0..30.0).contains(&neighbours), "{neighbours}");
    }
    // Nothing moves, so the neighbour lists and the symbolic factorisation are reused.
    assert_eq!(rows.last().unwrap()[col(&h, "symbolic_reused")], "1");
    // Particle shifting moves a particle by a multiple of its own displacement, so a layering
    // at rest stays at rest with it too.
    let shifted = BOX.replace(
        "time_step = { cfl = { courant = 0.2, max_dt = 5.0 } }",
        "time_step = { cfl = { courant = 0.2, max_dt = 5.0 } }\n\
             stokes = { shifting = 6.0 }",
    );
    let (_, _, vrms) = run_vrms(&dir, &shifted);
    assert!(vrms.iter().all(|&v| v < 0.1 * VRMS_LINEAR), "{vrms:?}");
    // The full weight of the dense layer against the buoyant one's density: the pressure now
    // carries a hydrostatic load, which the discrete gradient balances only to within a
    // spurious flow that then decays (measured at 40 particles per height: 7.9e-5 at the
    // first solve, 1.5e-5 at t = 20, against the benchmark's initial flow of 1.85e-4): why
    // layer-mean buoyancy is the default.
    let full = BOX.replace("spacing = 0.05", "spacing = 0.025").replace(
        "time_step = { cfl = { courant = 0.2, max_dt = 5.0 } }",
        "time_step = { cfl = { courant = 0.2, max_dt = 5.0 } }\n\
             stokes = { reference_density = 1000.0, layer_mean_buoyancy = false }",
    );
    let (_, _, vrms) = run_vrms(&dir, &full);
    assert!(vrms[0] < 1e-4, "{vrms:?}");
    assert!(
        vrms[vrms.len() - 1] < 0.5 * vrms[0],
        "the spurious flow decays: {vrms:?}"
    );
}

#[test]
fn stokes_definitions_are_checked_before_running() {
    let dir = scratch("stokes-bad");
    for (text, needle) in [
        (
            BOX.replace("integrator = \"stokes\"", "integrator = \"symplectic\""),
            "free-slip",
        ),
        (BOX.replace("max_dt = 5.0", "force = 0.25"), "max_dt"),
        (
            BOX.replace("viscosity = 0.1", "viscosity = 0.0"),
            "physics.viscosity",
        ),
        (
            BOX.replace("[run]", "stokes = { stabilization = -1.0 }\n[run]"),
            "method.stokes.stabilization",
        ),
        (
            BOX.replace("[run]", "stokes = { shifting = -2.0 }\n[run]"),
            "method.stokes.shifting",
        ),
        (
            BOX.replace("[run]", "stokes = { shifting = 6.0 }\n[run]")
                .replace("amplitude = 0.0", "amplitude = 0.0\nlid = false"),
            "free surface",
        ),
    ] {
        assert_refused(&dir, &text, needle, "vk");
    }
}

#[test]
fn the_first_solve_of_van_keken_1a_matches_linear_theory() {
    let dir = scratch("stokes-linear");
    // The reference itself: the script reproduces the benchmark's theoretical growth rate.
    require_python();
    let out = Command::new("python3")
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/analysis/van_keken_linear.py"
        ))
        .output()
        .expect("run analysis/van_keken_linear.py");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    assert!(text.contains("growth_rate,0.01094019"), "{text}");
    let printed: f64 = text
        .lines()
        .find_map(|l| l.strip_prefix("vrms_initial,"))
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or_else(|| panic!("{text}"));
    assert!((printed / VRMS_LINEAR - 1.0).abs() < 1e-6, "{text}");
    // The default case 1a at 40 particles per height with h = 2 dx: the fitted lattice and
    // the layer-mean weight give the linear flow within 1.3 % (measured 1.8771e-4; 1.0 %
    // above at 80 per height). The staircase lattice (`fitted = false`) starts 37 % fast.
    let case = BOX
        .replace("spacing = 0.05\namplitude = 0.0", "spacing = 0.025")
        .replace(
            "integrator = \"stokes\"",
            "integrator = \"stokes\"\nh_factor = 2.0",
        )
        .replace("end_time = 20.0", "end_time = 1.0");
    let (_, _, vrms) = run_vrms(&dir, &case);
    let error = vrms[0] / VRMS_LINEAR - 1.0;
    assert!(error.abs() < 0.03, "vrms {} ({error:+.3})", vrms[0]);
    let staircase = case.replace("spacing = 0.025", "spacing = 0.025\nfitted = false");
    let (_, _, vrms) = run_vrms(&dir, &staircase);
    assert!(vrms[0] > 1.2 * VRMS_LINEAR, "vrms {}", vrms[0]);
}
