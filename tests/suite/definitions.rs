//! Experiment definitions: a valid minimal definition loads with defaults, and every class of
//! bad input (wrong type, unknown key, unknown method tag, out-of-range value, bad sweep,
//! incompatible combination) is rejected with a message naming the file and the key and
//! saying what is wrong; through the binary, `check` and `run` exit with code 2 and `run`
//! creates no output folder.

use crate::harness::{expect_exit, scratch, write};
use sphlab::experiment::definition::{OutputSection, RunSection};
use sphlab::experiment::{DefinitionError, Experiment};
use sphlab::physics::Physics;
use sphlab::scene::{BoxScene, Distribution, Scene};
use sphlab::sim::method::Method;
use std::path::PathBuf;

/// Writes `text` to `<scratch>/<test>.toml`.
fn definition(test: &str, text: &str) -> PathBuf {
    write(
        &scratch(&format!("def-{test}")),
        &format!("{test}.toml"),
        text,
    )
}

/// A box scene definition with `scene` lines added to `[scene]` and `rest` after it.
fn boxed(scene: &str, rest: &str) -> String {
    format!("name = \"t\"\n\n[scene]\nkind = \"box\"\n{scene}\n\n{rest}\n")
}

fn sets(pairs: &[(&str, &str)]) -> Vec<(String, String)> {
    pairs
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

/// Loads `text` with `--set` pairs and asserts it is rejected with a message naming the file,
/// containing `key` and every fragment of `what`. Returns the error.
fn rejected_with(
    test: &str,
    text: &str,
    set: &[(&str, &str)],
    key: &str,
    what: &[&str],
) -> DefinitionError {
    let path = definition(test, text);
    let loaded = Experiment::load(&path, &sets(set), &[]);
    if let Some(dir) = path.parent() {
        std::fs::remove_dir_all(dir).ok();
    }
    let err = match loaded {
        Ok(e) => panic!("{test}: accepted ({} runs):\n{text}", e.runs.len()),
        Err(err) => err,
    };
    let message = err.to_string();
    assert_eq!(err.file, path, "{test}: {message}");
    assert!(
        message.contains(&path.display().to_string()),
        "{test}: the message does not name the file:\n{message}"
    );
    // The file name holds the test name: look for the key and reason in the rest.
    let rest = message.replace(&path.display().to_string(), "<file>");
    assert!(
        rest.contains(key),
        "{test}: the message does not name the key `{key}`:\n{message}"
    );
    for fragment in what {
        assert!(
            rest.contains(fragment),
            "{test}: the message does not say `{fragment}`:\n{message}"
        );
    }
    err
}

fn rejected(test: &str, text: &str, key: &str, what: &[&str]) -> DefinitionError {
    rejected_with(test, text, &[], key, what)
}

#[test]
fn minimal_definition_loads_with_defaults() {
    let path = definition("minimal", "name = \"minimal\"\n[scene]\nkind = \"box\"\n");
    let exp = Experiment::load(&path, &[], &[]).expect("a minimal definition loads");
    std::fs::remove_dir_all(path.parent().expect("a folder")).ok();
    assert_eq!(exp.header.name, "minimal");
    assert_eq!(exp.header.description, "");
    assert!(exp.swept.is_empty(), "{:?}", exp.swept);
    assert_eq!(exp.runs.len(), 1);
    let run = &exp.runs[0];
    assert_eq!(run.id, "run");
    assert_eq!(run.index, 0);
    assert!(run.assignments.is_empty());
    let cfg = &run.config;
    assert_eq!(
        cfg.scene,
        Scene::Box(BoxScene {
            n_particles: None,
            spacing: None,
            distribution: Distribution::default(),
            width: 1.0,
            height: 1.0,
            fill_height: 0.5,
            lid: false,
            dim: 2,
            breadth: None,
        })
    );
    assert_eq!(cfg.method, Method::default());
    assert_eq!(cfg.physics, Physics::default());
    assert_eq!(cfg.run, RunSection::default());
    assert_eq!(cfg.output, OutputSection::default());
    assert_eq!(cfg.end_time(), Some(1.0));
    assert_eq!(cfg.run.seed, 1);
    assert_eq!(cfg.run.quick_steps, 100);
    assert!(cfg.output.recording);
    assert!(cfg.scene.spacing() > 0.0);
}

#[test]
fn wrong_type_names_the_key() {
    rejected(
        "type_h_factor",
        &boxed("", "[method]\nh_factor = \"big\""),
        "h_factor",
        &["invalid type", "\"big\"", "f64"],
    );
    rejected(
        "type_end_time",
        &boxed("", "[run]\nend_time = \"soon\""),
        "end_time",
        &["invalid type", "\"soon\""],
    );
    rejected(
        "type_recording",
        &boxed("", "[output]\nrecording = 1"),
        "recording",
        &["invalid type", "bool"],
    );
    rejected(
        "type_name",
        "name = 3\n[scene]\nkind = \"box\"\n",
        "name",
        &["invalid type"],
    );
}

/// The scene is an internally tagged enum (`kind = ...`); its fields must be reported like
/// the others.
#[test]
fn wrong_type_in_scene_names_the_key() {
    rejected(
        "type_spacing",
        &boxed("spacing = \"big\"", ""),
        "spacing",
        &["invalid type", "\"big\"", "f64"],
    );
    rejected(
        "type_n_particles",
        &boxed("n_particles = \"many\"", ""),
        "n_particles",
        &["invalid type", "\"many\""],
    );
}

#[test]
fn wrong_type_through_set_names_the_key() {
    let text = boxed("spacing = 0.05", "");
    rejected_with(
        "set_type_h_factor",
        &text,
        &[("method.h_factor", "\"big\"")],
        "h_factor",
        &["invalid type", "\"big\""],
    );
    rejected_with(
        "set_type_spacing",
        &text,
        &[("scene.spacing", "\"big\"")],
        "spacing",
        &["invalid type", "\"big\""],
    );
}

#[test]
fn unknown_keys_are_named() {
    rejected(
        "unknown_top",
        "name = \"t\"\ncolour = 1\n[scene]\nkind = \"box\"\n",
        "colour",
        &["unknown field"],
    );
    rejected(
        "unknown_method",
        &boxed("", "[method]\nkernal = \"poly6\""),
        "kernal",
        &["unknown field", "kernel"],
    );
    rejected(
        "unknown_scene",
        &boxed("widht = 1", ""),
        "widht",
        &["unknown field", "width"],
    );
    rejected(
        "unknown_run",
        &boxed("", "[run]\nend = 1"),
        "end",
        &["unknown field", "end_time"],
    );
    rejected(
        "unknown_stability",
        &boxed("", "[run.stability]\nmax_speed = 1"),
        "max_speed",
        &["unknown field", "max_speed_factor"],
    );
    rejected(
        "unknown_tag_param",
        &boxed("", "[method]\neos = { tait = { gama = 7 } }"),
        "gama",
        &["unknown field", "gamma"],
    );
    rejected_with(
        "unknown_set",
        &boxed("", ""),
        &[("method.kernal", "\"poly6\"")],
        "kernal",
        &["unknown field"],
    );
}

#[test]
fn unknown_method_tags_are_named() {
    rejected(
        "tag_kernel",
        &boxed("", "[method]\nkernel = \"gaussian\""),
        "kernel",
        &["unknown variant", "gaussian", "wendland_c2"],
    );
    rejected(
        "tag_eos",
        &boxed("", "[method]\neos = { taitt = {} }"),
        "eos",
        &["unknown variant", "taitt", "tait"],
    );
    rejected(
        "tag_integrator",
        &boxed("", "[method]\nintegrator = \"rk4\""),
        "integrator",
        &["unknown variant", "rk4", "symplectic"],
    );
    rejected(
        "tag_scene",
        "name = \"t\"\n[scene]\nkind = \"boxx\"\n",
        "kind",
        &["unknown variant", "boxx", "dam_break"],
    );
}

#[test]
fn out_of_range_values_are_named() {
    let cases: [(&str, &str, &str, &str, &str); 7] = [
        ("range_h", "", "[method]\nh = -1", "method.h", "must be > 0"),
        (
            "range_gamma",
            "",
            "[method]\neos = { tait = { gamma = 0 } }",
            "method.eos.tait.gamma",
            "must be > 0",
        ),
        (
            "range_gamma_negative",
            "",
            "[method]\neos = { tait = { gamma = -2.5 } }",
            "method.eos.tait.gamma",
            "must be > 0",
        ),
        (
            "range_n_particles",
            "n_particles = 0",
            "",
            "scene.n_particles",
            "no particles",
        ),
        (
            "range_dt",
            "",
            "[method]\ntime_step = { fixed = { dt = 0 } }",
            "method.time_step.fixed.dt",
            "must be > 0",
        ),
        (
            "range_end_time",
            "",
            "[run]\nend_time = -1",
            "run.end_time",
            "must be > 0",
        ),
        (
            "range_spacing",
            "spacing = -0.1",
            "",
            "scene.spacing",
            "must be > 0",
        ),
    ];
    for (test, scene, rest, key, what) in cases {
        let err = rejected(test, &boxed(scene, rest), key, &[what]);
        assert_eq!(err.key.as_deref(), Some(key), "{test}: {err}");
        assert!(
            err.to_string().contains(&format!("key `{key}`")),
            "{test}: {err}"
        );
    }
}

#[test]
fn bad_sweeps_are_named() {
    rejected(
        "sweep_unknown",
        &boxed("", "[sweep]\n\"method.kernal\" = [\"poly6\"]"),
        "method.kernal",
        &["sweep", "unknown field"],
    );
    rejected(
        "sweep_unknown_section",
        &boxed("", "[sweep]\n\"foo.bar\" = [1]"),
        "foo",
        &["sweep", "unknown field"],
    );
    rejected(
        "sweep_section",
        &boxed("", "[sweep]\n\"method\" = [1]"),
        "method",
        &["sweep", "whole section"],
    );
    rejected(
        "sweep_subsection",
        &boxed("", "[sweep]\n\"run.stability\" = [1]"),
        "run.stability",
        &["sweep", "whole section"],
    );
    rejected(
        "sweep_list_value",
        &boxed("", "[sweep]\n\"method.h\" = [[0.1, 0.2]]"),
        "method.h",
        &["sweep", "non-scalar"],
    );
    rejected(
        "sweep_not_a_list",
        &boxed("", "[sweep]\n\"method.kernel\" = \"poly6\""),
        "method.kernel",
        &["sweep", "list"],
    );
    rejected(
        "sweep_empty",
        &boxed("", "[sweep]\n\"method.h\" = []"),
        "method.h",
        &["sweep", "empty"],
    );
    rejected(
        "sweep_bad_tag",
        &boxed("", "[sweep]\n\"method.kernel\" = [\"poly6\", \"gaussian\"]"),
        "method.kernel",
        &["sweep", "gaussian", "unknown variant"],
    );
    rejected(
        "sweep_out_of_range",
        &boxed("", "[sweep]\n\"method.h\" = [0.1, -1]"),
        "sweep.\"method.h\"",
        &["-1", "must be > 0"],
    );
    rejected(
        "sweep_repeats",
        &boxed("", "[sweep]\nrepeats = 0"),
        "repeats",
        &["sweep", ">= 1"],
    );
}

#[test]
fn zip_groups_must_match() {
    rejected(
        "zip_lengths",
        &boxed(
            "",
            "[sweep]\n\"method.h_factor\" = [1.2, 1.3]\n\"method.eos.tait.gamma\" = [1, 3, 7]\n\
             zip = [[\"method.h_factor\", \"method.eos.tait.gamma\"]]",
        ),
        "zip",
        &[
            "method.h_factor",
            "method.eos.tait.gamma",
            "differ in length",
            "2",
            "3",
        ],
    );
    rejected(
        "zip_unknown",
        &boxed(
            "",
            "[sweep]\n\"method.h_factor\" = [1.2, 1.3]\nzip = [[\"method.h_factor\", \"method.h\"]]",
        ),
        "zip",
        &["method.h", "not a sweep key"],
    );
}

#[test]
fn incompatible_combinations_are_named() {
    rejected(
        "combo_diffusion",
        &boxed(
            "",
            "[method]\ndensity = \"summation\"\n\
             density_diffusion = { molteni_colagrossi2009 = { delta = 0.1 } }",
        ),
        "method.density_diffusion",
        &["method.density", "continuity"],
    );
    rejected(
        "combo_crespo",
        &boxed(
            "",
            "[method]\ndensity = \"summation\"\nboundary = \"crespo2007\"",
        ),
        "method.boundary",
        &["crespo2007", "method.density", "continuity"],
    );
    rejected(
        "combo_precision",
        &boxed("", "[method]\nintegrator = \"dfsph\"\nprecision = \"f32\""),
        "method.precision",
        &["f32", "dfsph", "f64 only"],
    );
    rejected(
        "combo_precision_kernel",
        &boxed("", "[method]\nkernel = \"poly6\"\nprecision = \"f32\""),
        "method.precision",
        &["f32", "wendland_c2", "cubic_spline", "poly6"],
    );
    rejected(
        "combo_sizing",
        &boxed("n_particles = 100\nspacing = 0.05", ""),
        "scene.n_particles",
        &["scene.spacing", "both set"],
    );
    rejected(
        "combo_length",
        &boxed("", "[run]\nend_time = 1\nsteps = 10"),
        "run.end_time",
        &["run.steps", "both set"],
    );
    // Each swept value is valid alone; one combination of two swept keys is not.
    let err = rejected(
        "combo_sweep",
        &boxed(
            "",
            "[sweep]\n\"method.density\" = [\"continuity\", \"summation\"]\n\
             \"method.boundary\" = [\"adami2012\", \"crespo2007\"]",
        ),
        "density=summation,boundary=crespo2007",
        &["incompatible", "crespo2007", "method.density"],
    );
    assert!(err.key.is_some(), "{err}");
    // A --set can make the base incompatible too.
    rejected_with(
        "combo_set",
        &boxed("", "[method]\nboundary = \"crespo2007\""),
        &[("method.density", "\"summation\"")],
        "method.boundary",
        &["crespo2007", "continuity"],
    );
}

#[test]
fn names_and_syntax_are_checked() {
    rejected(
        "bad_name",
        "name = \"two words\"\n[scene]\nkind = \"box\"\n",
        "name",
        &["two words", "not a valid name"],
    );
    rejected(
        "no_name",
        "[scene]\nkind = \"box\"\n",
        "name",
        &["missing field"],
    );
    rejected("no_scene", "name = \"t\"\n", "scene", &["missing field"]);
    rejected(
        "syntax",
        "name = \"t\"\n[scene]\nkind = \"box\"\nspacing = \n",
        "spacing",
        &["TOML parse error", "line 4"],
    );
}

#[test]
fn check_and_run_exit_2_on_a_bad_definition() {
    let dir = scratch("def-binary");
    write(
        &dir,
        "good.toml",
        "name = \"good\"\n[scene]\nkind = \"box\"\nspacing = 0.05\n",
    );
    write(
        &dir,
        "bad.toml",
        "name = \"bad\"\n[scene]\nkind = \"box\"\nspacing = 0.05\n[method]\nh = -1\n",
    );

    let stdout = crate::harness::run_sphlab(&dir, &["check", "good.toml"]);
    assert!(stdout.status.success(), "{stdout:?}");
    assert!(
        String::from_utf8_lossy(&stdout.stdout).contains("good.toml: ok, 1 runs"),
        "{stdout:?}"
    );

    let stderr = expect_exit(&dir, &["check", "good.toml", "bad.toml"], 2);
    assert!(
        stderr.contains("error: bad.toml: key `method.h`: method.h must be > 0, got -1"),
        "{stderr}"
    );
    assert!(!stderr.contains("good.toml"), "{stderr}");

    // Nothing runs and no folder is created, not even for the valid definition given first.
    let stderr = expect_exit(&dir, &["run", "good.toml", "bad.toml", "--out", "out"], 2);
    assert!(stderr.contains("error: bad.toml:"), "{stderr}");
    assert!(stderr.contains("method.h"), "{stderr}");
    assert!(
        !dir.join("out").exists(),
        "run created {}",
        dir.join("out").display()
    );

    // An invalid --set is checked the same way.
    let stderr = expect_exit(
        &dir,
        &[
            "run",
            "good.toml",
            "--out",
            "out",
            "--quick",
            "--set",
            "method.eos.tait.gamma=-1",
        ],
        2,
    );
    assert!(stderr.contains("error: good.toml:"), "{stderr}");
    assert!(stderr.contains("method.eos.tait.gamma"), "{stderr}");
    assert!(!dir.join("out").join("good").exists());
    assert!(!dir.join("out").exists());

    let stderr = expect_exit(&dir, &["list", "bad.toml"], 2);
    assert!(stderr.contains("error: bad.toml:"), "{stderr}");
    std::fs::remove_dir_all(&dir).ok();
}
