//! The creeping-flow integrator (`integrator = "stokes"`) and the van Keken scene: the first
//! solve against linear theory, the no-slip floor, the pressure solve converged past its
//! warm start, a flat layering stays nearly at rest, the solver's statistics reach
//! `diagnostics.csv`, and inconsistent definitions are refused before anything runs.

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

/// Case 1a (the scene's default interface) at 40 particles per height with h = 2 dx.
fn case_1a_at_40() -> String {
    BOX.replace("spacing = 0.05\namplitude = 0.0", "spacing = 0.025")
        .replace(
            "integrator = \"stokes\"",
            "integrator = \"stokes\"\nh_factor = 2.0",
        )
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
    // the layer-mean weight give the linear flow within 3.5 %, closer at 60 per height
    // (measured -3.1 % and -2.4 %; -2.0 / -1.6 % at 80 / 100: the error falls like h). The
    // staircase lattice (`fitted = false`) starts 37 % fast.
    let case = case_1a_at_40().replace("end_time = 20.0", "end_time = 1.0");
    let (_, _, vrms) = run_vrms(&dir, &case);
    let error = vrms[0] / VRMS_LINEAR - 1.0;
    assert!(error.abs() < 0.035, "vrms {} ({error:+.3})", vrms[0]);
    let finer = case.replace("spacing = 0.025", "spacing = 0.016667");
    let (_, _, vrms) = run_vrms(&dir, &finer);
    let finer_error = vrms[0] / VRMS_LINEAR - 1.0;
    assert!(
        finer_error.abs() < error.abs(),
        "{error:+.4} at 40, {finer_error:+.4} at 60 per height"
    );
    let staircase = case.replace("spacing = 0.025", "spacing = 0.025\nfitted = false");
    let (_, _, vrms) = run_vrms(&dir, &staircase);
    assert!(vrms[0] > 1.2 * VRMS_LINEAR, "vrms {}", vrms[0]);
}

/// Linear theory of van Keken 1a (as `analysis/van_keken_linear.py`): the stream function
/// `ψ = f(y) sin(kx)` with `f = (a + b y) cosh ky + (c + d y) sinh ky` in each layer, `f` and
/// `f'` zero on both walls, `f`, `f'`, `f''` continuous at `y0` and `f'''` jumping by
/// `(Δρ g / η) A k`. Solves for the coefficients once and returns the vertical velocity
/// `v(x, y) = -k f(y) cos(kx)`.
fn linear_vertical_velocity() -> impl Fn(f64, f64) -> f64 {
    let (width, height, y0, amplitude) = (0.9142, 1.0, 0.2, 0.02);
    let k = std::f64::consts::PI / width;
    // Row n: the n-th derivatives of cosh, y cosh, sinh, y sinh at y.
    let basis = move |y: f64| -> [[f64; 4]; 4] {
        let (ch, sh) = ((k * y).cosh(), (k * y).sinh());
        let dc = |n: usize| k.powi(n as i32) * if n.is_multiple_of(2) { ch } else { sh };
        let ds = |n: usize| k.powi(n as i32) * if n.is_multiple_of(2) { sh } else { ch };
        std::array::from_fn(|n| {
            let lower = |d: &dyn Fn(usize) -> f64| if n > 0 { n as f64 * d(n - 1) } else { 0.0 };
            [dc(n), y * dc(n) + lower(&dc), ds(n), y * ds(n) + lower(&ds)]
        })
    };
    let mut m = [[0.0f64; 9]; 8];
    let (bottom, top, mid) = (basis(0.0), basis(height), basis(y0));
    for c in 0..4 {
        m[0][c] = bottom[0][c];
        m[1][c] = bottom[1][c];
        m[2][4 + c] = top[0][c];
        m[3][4 + c] = top[1][c];
        for n in 0..4 {
            m[4 + n][c] = mid[n][c];
            m[4 + n][4 + c] = -mid[n][c];
        }
    }
    m[7][8] = amplitude * k / (height * height);
    // Gaussian elimination with partial pivoting on the augmented matrix.
    for col in 0..8 {
        let pivot = (col..8)
            .max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs()))
            .unwrap();
        m.swap(col, pivot);
        let pivot_row = m[col];
        for (row, r) in m.iter_mut().enumerate() {
            if row != col {
                let f = r[col] / pivot_row[col];
                for (a, b) in r.iter_mut().zip(&pivot_row).skip(col) {
                    *a -= f * b;
                }
            }
        }
    }
    let coeff: Vec<f64> = (0..8).map(|r| m[r][8] / m[r][r]).collect();
    move |x, y| {
        let layer = if y < y0 { &coeff[..4] } else { &coeff[4..] };
        let f: f64 = basis(y)[0].iter().zip(layer).map(|(b, c)| b * c).sum();
        -k * f * (k * x).cos()
    }
}

#[test]
fn the_no_slip_floor_holds_the_buoyant_layer_of_van_keken_1a() {
    // The first solve at 40 particles per height, projected on linear theory's vertical
    // velocity over the buoyant layer's particles more than two spacings below the interface
    // (the drainage the diapir feeds on). Morris et al.'s bound on the wall extrapolation
    // (β <= 1.5) let this layer flow 11 % fast (against the reference solution); the full
    // extrapolation gives 1.010 here.
    let scene: sphlab::scene::Scene =
        toml::from_str("kind = \"van_keken\"\nspacing = 0.025").unwrap();
    let method: sphlab::sim::method::Method =
        toml::from_str("integrator = \"stokes\"\nh_factor = 2.0").unwrap();
    let physics: sphlab::physics::Physics =
        toml::from_str("gravity = [0.0, -10.0]\nrest_density = 1000.0\nviscosity = 0.1").unwrap();
    let s = sphlab::setup::build::<2>(
        &scene,
        &method,
        &physics,
        &sphlab::sim::stability::Limits::default(),
        1,
    );
    let p = &s.sim.particles;
    let linear = linear_vertical_velocity();
    let (mut vw, mut ww) = (0.0, 0.0);
    for i in 0..p.len() {
        let (x, y) = (p.pos[i][0], p.pos[i][1]);
        let interface = 0.2 + 0.02 * (std::f64::consts::PI * x / 0.9142).cos();
        if p.kind[i].is_fluid() && p.kind[i].index() == 0 && y < interface - 0.05 {
            let w = linear(x, y);
            vw += p.vel[i][1] * w;
            ww += w * w;
        }
    }
    let ratio = vw / ww;
    assert!(
        (ratio - 1.0).abs() < 0.04,
        "buoyant layer at {ratio:.4} of linear theory"
    );
    // The reference itself: linear theory's interface velocity is the growth rate times the
    // amplitude (0.01094019 x 0.02).
    let growth = linear(0.0, 0.2) / 0.02;
    assert!((growth / 0.01094019 - 1.0).abs() < 1e-6, "{growth}");
}

#[test]
fn the_pressure_solve_does_not_drift_with_its_warm_start() {
    // Each step's pressure iterations start from the last step's pressure and stop at the
    // default tolerance. The residual weighs the smooth pressure modes that carry the
    // buoyant flow lightly, so a loose tolerance accepts the warm start after a few
    // iterations and its error builds up. Van Keken 1a at 40 particles per height to
    // t = 100 against a solve converged a hundred times further: measured 6.9e-6 at the
    // default 1e-5; 1e-4 drifts 2.5e-3 by t = 100 (past the bound from t = 40).
    let dir = scratch("stokes-warm-start");
    let case = case_1a_at_40()
        .replace("max_dt = 5.0", "max_dt = 2.0")
        .replace("end_time = 20.0", "end_time = 100.0");
    let (_, _, default) = run_vrms(&dir, &case);
    let tight = case.replace(
        "max_dt = 2.0 } }",
        "max_dt = 2.0 } }\nstokes = { tolerance = 1e-7, max_iterations = 500 }",
    );
    let (_, _, converged) = run_vrms(&dir, &tight);
    assert_eq!(default.len(), converged.len());
    let drift = default
        .iter()
        .zip(&converged)
        .map(|(a, b)| (a / b - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(
        drift < 4e-4,
        "vrms drifts {drift:.2e} from the converged solve"
    );
}
