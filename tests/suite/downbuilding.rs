//! Down-building (`scene.kind = "downbuilding"`): the sedimentation deposits exactly the
//! volume of the rising level on the lowest columns, a run follows the level and reports its
//! diapirs, fast sedimentation buries the salt where slow sedimentation lets diapirs reach
//! the surface (Fernandez & Kaus 2015), the regime map is drawn, and inconsistent
//! definitions are refused.

use crate::charts_common::{assert_chart, require_python};
use crate::harness::{assert_refused, col, expect_exit, read_csv, scratch, summary, write};
use sphlab::sim::particles::{Kind, Particles};
use sphlab::sim::sedimentation::Sedimentation;
use sphlab::sim::vector::Vector;
use std::path::Path;
use std::process::Command;

#[test]
fn sedimentation_deposits_the_levels_volume_on_the_lowest_columns() {
    // Ten columns 0.1 wide; the surface one row (0.1) high except a hole two rows deep at
    // column 6 (its top particle at -0.15, the others at 0.05).
    let mut p = Particles::<2>::default();
    for c in 0..10 {
        let y = if c == 6 { -0.15 } else { 0.05 };
        p.push(
            Vector([(c as f64 + 0.5) * 0.1, y]),
            1.0,
            1.0,
            Kind::fluid(0),
        );
    }
    let mut s = Sedimentation {
        rate: 0.01,
        level: 0.1,
        ceiling: 1.0,
        columns: 10,
        column_width: 0.1,
        row: 0.1,
        kind: 1,
        rest_density: 1.1,
        deposited: 0,
    };
    // By t = 3 the level has risen 0.03: 0.03 x 1.0 of area is three particles 0.1 x 0.1.
    assert_eq!(s.deposit(&mut p, 3.0), 3);
    assert_eq!(s.deposit(&mut p, 3.0), 0, "nothing twice");
    // The hole fills first, one row at a time, then the lowest spot of the flat surface.
    let new: Vec<Vector<2>> = p.pos[10..].to_vec();
    assert!(
        (new[0][0] - 0.65).abs() < 1e-12 && (new[0][1] + 0.05).abs() < 1e-12,
        "{new:?}"
    );
    assert!(
        (new[1][0] - 0.65).abs() < 1e-12 && (new[1][1] - 0.05).abs() < 1e-6,
        "{new:?}"
    );
    assert!((new[2][1] - 0.15).abs() < 1e-6, "{new:?}");
    assert!(p.kind[10..].iter().all(|&k| k == Kind::fluid(1)));
    assert!(p.mass[10..].iter().all(|&m| (m - 1.1 * 0.01).abs() < 1e-12));
    // No deposit stands closer than a row to another particle.
    for i in 10..p.len() {
        for j in 0..i {
            assert!((p.pos[i] - p.pos[j]).norm() > 0.1 - 1e-9, "{i} {j}");
        }
    }
    // The level stops at the ceiling: 0.9 of rise in all, 90 particles.
    assert_eq!(s.deposit(&mut p, 1000.0), 87);
    assert!((s.level_at(1000.0) - 1.0).abs() < 1e-12);
}

const SMALL: &str = r#"
name = "db"
[scene]
kind = "downbuilding"
spacing = 0.05
width = 1.5
height = 0.6
salt = 0.2
overburden = 0.1
sedimentation_rate = 0.01
[physics]
gravity = [0.0, -10.0]
viscosity = 0.1
[method]
integrator = "stokes"
h_factor = 2.0
time_step = { cfl = { courant = 0.2, max_dt = 1.0 } }
[run]
end_time = 30.0
diagnostics_every = 1
[output]
recording = false
"#;

fn column(h: &[String], rows: &[Vec<String>], name: &str) -> Vec<f64> {
    rows.iter()
        .map(|r| r[col(h, name)].parse().unwrap_or(f64::NAN))
        .collect()
}

#[test]
fn the_weight_above_the_level_comes_on_gradually() {
    // Without sedimentation the level stays at the initial surface. A particle rising above
    // it takes its full weight over one row, so vrms grows smoothly: at most 2.4 times in a
    // step here (measured), where switching to the full weight at the level made it jump
    // 52 times in one step at t = 10, the step then moving the particles by their
    // jumped velocity for the whole step.
    let dir = scratch("downbuilding-level");
    let text = SMALL
        .replace("sedimentation_rate = 0.01", "sedimentation_rate = 0.0")
        .replace("end_time = 30.0", "end_time = 20.0");
    write(&dir, "db.toml", &text);
    expect_exit(&dir, &["run", "db.toml", "--out", "out"], 0);
    let run = std::fs::read_dir(dir.join("out/db/runs"))
        .unwrap()
        .next()
        .expect("one run")
        .unwrap()
        .path();
    let (h, rows) = read_csv(&run.join("diagnostics.csv"));
    let vrms = column(&h, &rows, "vrms");
    let jump = vrms.windows(2).map(|w| w[1] / w[0]).fold(0.0f64, f64::max);
    assert!(jump < 4.0, "vrms grew {jump} times in a step: {vrms:?}");
}

#[test]
fn slow_sedimentation_lets_diapirs_surface_and_fast_sedimentation_buries_the_salt() {
    let dir = scratch("downbuilding-regimes");
    let text = format!(
        "{SMALL}\n[sweep]\n\"scene.sedimentation_rate\" = [0.005, 0.3]\n\
         \"run.end_time\" = [60.0, 1.0]\nzip = [[\"scene.sedimentation_rate\", \"run.end_time\"]]\n\
         [[analysis.chart]]\nkind = \"regime_map\"\nx = \"scene.sedimentation_rate\"\n\
         y = \"run.end_time\"\nvalue = \"buried_fraction\"\n"
    );
    write(&dir, "db.toml", &text);
    expect_exit(&dir, &["run", "db.toml", "--out", "out"], 0);
    let root = dir.join("out/db");
    let (h, rows) = summary(&root);
    assert_eq!(rows.len(), 2);
    for r in &rows {
        assert_eq!(r[col(&h, "status")], "completed", "{r:?}");
        let buried: f64 = r[col(&h, "buried_fraction")].parse().unwrap();
        assert!((0.0..=1.0).contains(&buried));
    }
    let by_rate = |rate: &str| {
        rows.iter()
            .find(|r| r[col(&h, "run_id")].contains(&format!("sedimentation_rate={rate},")))
            .unwrap_or_else(|| panic!("run at rate {rate}: {rows:?}"))
    };
    // The level rises 0.3 m in either run: 0.3 m at 0.3 m/s in 1 s buries the salt before it
    // moves; at 0.005 m/s the instability (growth about 0.14 /s) brings salt to the surface
    // (measured: 1 exposure, buried fraction 0.17).
    let fast = by_rate("0.3");
    assert_eq!(fast[col(&h, "buried_fraction")], "1");
    assert_eq!(fast[col(&h, "surface_diapirs")], "0");
    let slow = by_rate("0.005");
    let diapirs: f64 = slow[col(&h, "surface_diapirs")].parse().unwrap();
    let buried: f64 = slow[col(&h, "buried_fraction")].parse().unwrap();
    assert!(diapirs >= 1.0 && buried < 1.0, "{slow:?}");
    // The surface follows the level (within two rows, the deposit fills to within one), and
    // sediment is added: the fluid's unknowns grow by the level's volume.
    let id = &slow[col(&h, "run_id")];
    let (dh, drows) = read_csv(&root.join("runs").join(id).join("diagnostics.csv"));
    let time = column(&dh, &drows, "time");
    let surface = column(&dh, &drows, "surface_height");
    for (t, s) in time.iter().zip(&surface) {
        let level = 0.3 + 0.005 * t;
        assert!(
            (s - level).abs() < 2.0 * 0.05,
            "t = {t}: surface {s}, level {level}"
        );
    }
    let unknowns = column(&dh, &drows, "solver_unknowns");
    let added = (unknowns[unknowns.len() - 1] - unknowns[0]) / 2.0;
    let expected = (0.005 * time[time.len() - 1] * 1.5 / (0.05 * 0.05)).floor();
    assert!(
        (added - expected).abs() <= 1.0,
        "{added} particles for {expected}"
    );
    // The regime map.
    require_python();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("analysis/analyse.py");
    let out = Command::new("python3")
        .arg(script)
        .arg(&root)
        .output()
        .expect("run analyse.py");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_chart(&root.join("analysis"), "regime_map_buried_fraction");
}

#[test]
fn downbuilding_definitions_are_checked_before_running() {
    let dir = scratch("downbuilding-bad");
    for (text, needle) in [
        (
            SMALL.replace("integrator = \"stokes\"", "integrator = \"symplectic\""),
            "free-slip",
        ),
        (
            SMALL.replace("sedimentation_rate = 0.01", "sedimentation_rate = -1.0"),
            "scene.sedimentation_rate",
        ),
        (
            SMALL.replace("overburden = 0.1", "overburden = 0.5"),
            "scene.height",
        ),
        (
            SMALL.replace("salt = 0.2", "salt = 0.2\namplitude = 0.15"),
            "scene.amplitude",
        ),
    ] {
        assert_refused(&dir, &text, needle, "db");
    }
}
