//! The regime check (issue 20): the dimensionless numbers of every run in `summary.csv`, a
//! one-line note where the method models more or less than the scene needs, `--strict`
//! turning a note into a refusal (exit 2, the file and the key, nothing written), and the
//! list of shipped definitions it flags.

use crate::harness::{col, expect_exit, scratch, summary, write};
use sphlab::experiment::regime::{self, Excess};
use sphlab::experiment::Experiment;
use std::path::{Path, PathBuf};

fn shipped(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("experiments")
        .join(name)
}

fn quickstart_text() -> String {
    std::fs::read_to_string(shipped("quickstart.toml")).expect("the quickstart")
}

/// The quickstart with a sound speed of `c` m/s.
fn with_sound_speed(c: f64) -> String {
    quickstart_text().replace("[run]", &format!("[physics]\nsound_speed = {c}\n\n[run]"))
}

fn regimes(text: &str) -> Vec<(String, regime::Regime)> {
    let exp = Experiment::from_text(Path::new("regime.toml"), text.into(), &[], &[])
        .expect("the definition loads");
    regime::check(&exp)
}

#[test]
fn the_numbers_and_notes_reach_summary_csv() {
    let dir = scratch("regime-summary");
    write(&dir, "slow_sound.toml", &with_sound_speed(20.0));
    let err = expect_exit(
        &dir,
        &[
            "run",
            "slow_sound.toml",
            "--out",
            "out",
            "--quick",
            "--threads",
            "1",
        ],
        0,
    );
    assert!(
        err.contains("regime of integrator=symplectic: Re = "),
        "{err}"
    );
    assert!(
        err.contains("models less than needed (every run): sound speed c = 20 m/s"),
        "{err}"
    );
    let (header, rows) = summary(&dir.join("out/quickstart"));
    assert_eq!(rows.len(), 2);
    let cell = |r: &[String], name: &str| r[col(&header, name)].clone();
    for r in &rows {
        // U = sqrt(2 g H) of the 2 m column, L = the 1 m column, c = 20 m/s.
        let u = (2.0f64 * 9.81 * 2.0).sqrt();
        let number = |name: &str| cell(r, name).parse::<f64>().expect(name);
        assert!((number("flow_speed") - u).abs() < 1e-9 * u);
        assert!((number("froude") - u / 9.81f64.sqrt()).abs() < 1e-9);
        assert!((number("mach") - u / 20.0).abs() < 1e-9);
        assert!(
            number("reynolds") > 1e5,
            "inviscid: only the artificial viscosity"
        );
        assert_eq!(cell(r, "bond"), "", "no method has surface tension");
        assert!(number("smallest_length_particles") > number("support_particles"));
        assert!(
            cell(r, "regime_notes").starts_with("less: sound speed c = 20 m/s"),
            "{}",
            cell(r, "regime_notes")
        );
    }
}

#[test]
fn strict_refuses_before_anything_is_written() {
    let dir = scratch("regime-strict");
    write(&dir, "slow_sound.toml", &with_sound_speed(20.0));
    // Without --strict the note is advice: check accepts the definition.
    let err = expect_exit(&dir, &["check", "slow_sound.toml"], 0);
    assert!(err.contains("models less than needed"), "{err}");
    for args in [
        vec!["check", "slow_sound.toml", "--strict"],
        vec!["run", "slow_sound.toml", "--strict", "--out", "out"],
        vec![
            "run",
            "slow_sound.toml",
            "--strict",
            "--out",
            "out",
            "--quick",
        ],
    ] {
        let err = expect_exit(&dir, &args, 2);
        assert!(
            err.contains(
                "slow_sound.toml: key `physics.sound_speed`: run `integrator=symplectic` \
                 models less than the scene needs (--strict): sound speed c = 20 m/s"
            ),
            "{args:?}: {err}"
        );
        assert!(!dir.join("out").exists(), "{args:?}: nothing is written");
    }
    // The shipped quickstart has no note: --strict runs it.
    write(&dir, "quickstart.toml", &quickstart_text());
    expect_exit(
        &dir,
        &[
            "run",
            "quickstart.toml",
            "--strict",
            "--out",
            "out",
            "--quick",
        ],
        0,
    );
}

#[test]
fn each_note_names_its_key_and_alternative() {
    let base = quickstart_text();
    // A wide kernel: more than needed.
    let wide = base.replace(
        "kernel = \"wendland_c2\"",
        "kernel = \"wendland_c2\"\nh_factor = 5.0",
    );
    let notes = &regimes(&wide)[0].1.notes;
    assert_eq!(notes.len(), 1, "{notes:?}");
    assert_eq!(
        (notes[0].excess, notes[0].key.as_str()),
        (Excess::More, "method.h_factor")
    );
    assert!(
        notes[0].text.contains("support spans 10 spacings"),
        "{notes:?}"
    );
    // A stiff sound speed: more than needed (time steps shorter than a 1 % error needs).
    let notes = &regimes(&with_sound_speed(1000.0))[0].1.notes;
    assert_eq!(
        (notes[0].excess, notes[0].key.as_str()),
        (Excess::More, "physics.sound_speed")
    );
    // A fixed step over the acoustic limit: less.
    let fixed = base.replace(
        "time_step = { cfl = { courant = 0.2 } }",
        "time_step = { fixed = { dt = 0.01 } }",
    );
    let notes = &regimes(&fixed)[0].1.notes;
    assert!(
        notes
            .iter()
            .any(|n| n.excess == Excess::Less && n.key == "method.time_step.fixed.dt"),
        "{notes:?}"
    );
    // The Taylor-Green case: Re = U L / nu = 1 x 1 / 0.1, Ma = U / (10 U) (none for the
    // incompressible DFSPH variants), no note.
    let tg = std::fs::read_to_string(shipped("validation/taylor_green.toml")).expect("tg");
    for (id, r) in regimes(&tg) {
        assert!((r.reynolds.expect("viscous") - 10.0).abs() < 1e-12, "{id}");
        if id.contains("dfsph") {
            assert_eq!(r.mach, None, "{id}: incompressible");
        } else {
            assert!((r.mach.expect("a sound speed") - 0.1).abs() < 1e-12, "{id}");
        }
        assert_eq!(r.froude, None, "{id}: no gravity");
        assert!(r.notes.is_empty(), "{id}: {:?}", r.notes);
    }
}

/// The flags over every shipped definition: which models more than its scene needs, which
/// less, by definition and variant (or run). This is the list docs/plan.md gives.
#[test]
fn the_shipped_definitions_flagged() {
    let mut flagged = Vec::new();
    for dir in ["", "validation/"] {
        let mut files: Vec<PathBuf> = std::fs::read_dir(shipped(dir))
            .expect("experiments/")
            .map(|e| e.expect("an entry").path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        files.sort();
        for file in files {
            let exp = Experiment::load(&file, &[], &[]).expect("a shipped definition loads");
            let mut kinds: Vec<String> = Vec::new();
            for (id, r) in regime::check(&exp) {
                let variant = id
                    .split(',')
                    .find_map(|p| p.strip_prefix("variant="))
                    .unwrap_or("*");
                for n in &r.notes {
                    let k = format!("{}:{variant}:{}", n.excess.as_str(), n.key);
                    if !kinds.contains(&k) {
                        kinds.push(k);
                    }
                }
            }
            if !kinds.is_empty() {
                flagged.push(format!("{dir}{} {}", exp.header.name, kinds.join(" ")));
            }
        }
    }
    let expected = [
        "dam_break less:report:method.eos.linear.k",
        "diapir less:report:method.eos.linear.k",
        // 3-D is coarse by design (cost): the buoyant layer under one support; and at density
        // ratio 1.04 the Stokes speed gives Re = 1.6, where inertia starts to matter.
        "diapir_3d less:*:scene.spacing less:*:method.integrator",
        "downbuilding less:*:scene.spacing",
        "free_fluid less:report:method.eos.linear.k",
        "free_fluid_tait less:report:method.eos.tait.k",
        "particle_count_stability less:report:method.eos.linear.k less:report:method.h \
         more:report:method.h more:report:method.eos.linear.k",
        "sloped_bed less:report:method.eos.linear.k",
        "validation/conservation less:report:method.eos.linear.k",
        "validation/dam_break less:report:method.eos.linear.k",
        "validation/hydrostatic less:report:method.eos.linear.k",
        "validation/rayleigh_taylor less:report:method.eos.linear.k less:wcsph:physics.sound_speed",
        "validation/van_keken_3d less:1a:scene.spacing",
    ];
    assert_eq!(flagged, expected, "{flagged:#?}");
}
