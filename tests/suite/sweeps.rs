//! Sweep expansion: cartesian products, run ids, zipped groups, repeats, `--set` and
//! `--filter`, and the output of `sphlab list`.

use crate::harness::{expect_exit, run_sphlab, scratch, write};
use sphlab::experiment::sweep::{parse_value, run_id, set_path, Sweep};
use sphlab::experiment::Experiment;
use sphlab::sim::method::{Eos, Integrator};
use toml::{Table, Value};

const BASE: &str = "name = \"sw\"\n\n[scene]\nkind = \"box\"\nspacing = 0.05\n\n";

/// `gamma` (2 values) then `integrator` (3 values).
const PRODUCT: &str = "[sweep]\n\"method.eos.tait.gamma\" = [1, 7]\n\
    \"method.integrator\" = [\"leapfrog\", \"symplectic\", \"forward_euler\"]\n";

fn pairs(p: &[(&str, &str)]) -> Vec<(String, String)> {
    p.iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

/// Loads `BASE` + `sweep` with `--set` and `--filter` pairs.
fn load(test: &str, sweep: &str, sets: &[(&str, &str)], filters: &[(&str, &str)]) -> Experiment {
    let dir = scratch(&format!("sweep-{test}"));
    let path = write(&dir, "sw.toml", &format!("{BASE}{sweep}"));
    let exp = Experiment::load(&path, &pairs(sets), &pairs(filters))
        .unwrap_or_else(|e| panic!("{test}: {e}"));
    std::fs::remove_dir_all(&dir).ok();
    exp
}

fn ids(exp: &Experiment) -> Vec<&str> {
    exp.runs.iter().map(|r| r.id.as_str()).collect()
}

fn gamma(exp: &Experiment, i: usize) -> f64 {
    match exp.runs[i].config.method.eos {
        Eos::Tait { gamma, .. } => gamma,
        ref other => panic!("run {i}: eos {other:?}"),
    }
}

fn assert_distinct(ids: &[&str]) {
    let set: std::collections::HashSet<_> = ids.iter().collect();
    assert_eq!(set.len(), ids.len(), "ids are not distinct: {ids:?}");
}

#[test]
fn cartesian_product_expands_first_key_slowest() {
    let exp = load("product", PRODUCT, &[], &[]);
    assert_eq!(exp.runs.len(), 6);
    assert_eq!(exp.swept, ["method.eos.tait.gamma", "method.integrator"]);
    assert_eq!(
        ids(&exp),
        [
            "gamma=1,integrator=leapfrog",
            "gamma=1,integrator=symplectic",
            "gamma=1,integrator=forward_euler",
            "gamma=7,integrator=leapfrog",
            "gamma=7,integrator=symplectic",
            "gamma=7,integrator=forward_euler",
        ]
    );
    let integrators = [
        Integrator::Leapfrog,
        Integrator::Symplectic,
        Integrator::ForwardEuler,
    ];
    for (i, run) in exp.runs.iter().enumerate() {
        assert_eq!(run.index, i);
        let keys: Vec<&str> = run.assignments.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(keys, ["method.eos.tait.gamma", "method.integrator"]);
        // The assignments reach the resolved configuration.
        assert_eq!(gamma(&exp, i), if i < 3 { 1.0 } else { 7.0 }, "{}", run.id);
        assert_eq!(
            run.config.method.integrator,
            integrators[i % 3],
            "{}",
            run.id
        );
        assert_eq!(run.config.scene.spacing(), 0.05);
    }
}

#[test]
fn ids_follow_the_order_keys_are_written() {
    let exp = load(
        "order",
        "[sweep]\n\"method.integrator\" = [\"leapfrog\", \"symplectic\"]\n\
         \"method.eos.tait.gamma\" = [1, 3, 7]\n",
        &[],
        &[],
    );
    assert_eq!(exp.swept, ["method.integrator", "method.eos.tait.gamma"]);
    assert_eq!(
        ids(&exp),
        [
            "integrator=leapfrog,gamma=1",
            "integrator=leapfrog,gamma=3",
            "integrator=leapfrog,gamma=7",
            "integrator=symplectic,gamma=1",
            "integrator=symplectic,gamma=3",
            "integrator=symplectic,gamma=7",
        ]
    );
}

#[test]
fn ids_are_distinct_and_readable() {
    // Two keys with the same last part keep their full names; method tables render as
    // `tag-keyvalue`; floats print plainly.
    let exp = load(
        "clash",
        "[sweep]\n\"method.viscosity\" = [\"none\", \"morris1997\"]\n\
         \"physics.viscosity\" = [0.001, 0.01]\n\
         \"method.eos\" = [{ tait = { gamma = 7 } }, { linear = {} }]\n",
        &[],
        &[],
    );
    let ids = ids(&exp);
    assert_eq!(ids.len(), 8);
    assert_distinct(&ids);
    assert_eq!(
        ids[0],
        "method.viscosity=none,physics.viscosity=0.001,eos=tait-gamma7"
    );
    assert_eq!(
        ids[7],
        "method.viscosity=morris1997,physics.viscosity=0.01,eos=linear"
    );
    for id in &ids {
        assert!(
            id.chars()
                .all(|c| c.is_ascii_alphanumeric() || "._,=+-".contains(c)),
            "`{id}` is not a safe folder name"
        );
    }
    assert!(matches!(exp.runs[1].config.method.eos, Eos::Linear { .. }));
}

#[test]
fn run_id_of_assignments() {
    assert_eq!(run_id(&Vec::new()), "run");
    let assign = vec![
        ("method.eos.tait.gamma".to_string(), Value::Integer(7)),
        (
            "method.integrator".to_string(),
            Value::String("leapfrog".into()),
        ),
    ];
    assert_eq!(run_id(&assign), "gamma=7,integrator=leapfrog");
    let float = vec![("method.h_factor".to_string(), Value::Float(1.5))];
    assert_eq!(run_id(&float), "h_factor=1.5");
    let unsafe_chars = vec![("a.b".to_string(), Value::String("x/y z".into()))];
    assert_eq!(run_id(&unsafe_chars), "b=x_y_z");
}

#[test]
fn zipped_keys_vary_together() {
    // Two zipped keys of 3 values with a third key of 2 values between them: 3 x 2 = 6 runs,
    // the zip group is one axis at the position of its first key.
    let exp = load(
        "zip",
        "[sweep]\n\"method.h_factor\" = [1.2, 1.3, 1.5]\n\
         \"method.integrator\" = [\"leapfrog\", \"symplectic\"]\n\
         \"method.eos.tait.gamma\" = [1, 3, 7]\n\
         zip = [[\"method.h_factor\", \"method.eos.tait.gamma\"]]\n",
        &[],
        &[],
    );
    assert_eq!(exp.runs.len(), 6);
    assert_eq!(
        exp.swept,
        [
            "method.h_factor",
            "method.integrator",
            "method.eos.tait.gamma"
        ]
    );
    assert_eq!(
        ids(&exp),
        [
            "h_factor=1.2,integrator=leapfrog,gamma=1",
            "h_factor=1.2,integrator=symplectic,gamma=1",
            "h_factor=1.3,integrator=leapfrog,gamma=3",
            "h_factor=1.3,integrator=symplectic,gamma=3",
            "h_factor=1.5,integrator=leapfrog,gamma=7",
            "h_factor=1.5,integrator=symplectic,gamma=7",
        ]
    );
    let zipped = [(1.2, 1.0), (1.3, 3.0), (1.5, 7.0)];
    for (i, run) in exp.runs.iter().enumerate() {
        assert_eq!(
            (run.config.method.h_factor, gamma(&exp, i)),
            zipped[i / 2],
            "{}",
            run.id
        );
    }

    let parsed = Sweep::parse(
        &toml::from_str::<Table>(
            "a = [1, 2, 3]\nb = [4, 5, 6]\nc = [7, 8]\nzip = [[\"a\", \"b\"]]\n",
        )
        .expect("TOML"),
        1,
    )
    .expect("a valid sweep");
    assert_eq!(parsed.zip, [["a", "b"]]);
    let runs = parsed.expand();
    assert_eq!(runs.len(), 6);
    for r in &runs {
        let a = r[0].1.as_integer().expect("a");
        let b = r[1].1.as_integer().expect("b");
        assert_eq!(b, a + 3, "{r:?}");
    }
}

#[test]
fn repeats_give_seeds() {
    let exp = load("repeats", "[sweep]\nrepeats = 3\n", &[], &[]);
    assert_eq!(exp.swept, ["run.seed"]);
    assert_eq!(ids(&exp), ["seed=1", "seed=2", "seed=3"]);
    let seeds: Vec<u64> = exp.runs.iter().map(|r| r.config.run.seed).collect();
    assert_eq!(seeds, [1, 2, 3]);

    // From the definition's seed, combined with another axis.
    let exp = load(
        "repeats_seed",
        "[run]\nseed = 5\n\n[sweep]\n\"method.integrator\" = [\"leapfrog\", \"symplectic\"]\n\
         repeats = 3\n",
        &[],
        &[],
    );
    assert_eq!(exp.runs.len(), 6);
    assert_eq!(exp.swept, ["method.integrator", "run.seed"]);
    assert_eq!(exp.runs[0].id, "integrator=leapfrog,seed=5");
    let seeds: Vec<u64> = exp.runs.iter().map(|r| r.config.run.seed).collect();
    assert_eq!(seeds, [5, 6, 7, 5, 6, 7]);
    assert_distinct(&ids(&exp));
}

#[test]
fn set_overrides_a_base_key_and_fixes_a_swept_key() {
    let exp = load("set_base", PRODUCT, &[("scene.spacing", "0.1")], &[]);
    assert_eq!(exp.runs.len(), 6);
    assert!(exp.runs.iter().all(|r| r.config.scene.spacing() == 0.1));

    let exp = load(
        "set_new_key",
        PRODUCT,
        &[("method.time_step.fixed.dt", "0.002")],
        &[],
    );
    assert!(exp
        .runs
        .iter()
        .all(|r| r.config.method.time_step == sphlab::sim::method::TimeStep::Fixed { dt: 0.002 }));

    // Fixing a swept key removes its axis.
    let exp = load(
        "set_swept",
        PRODUCT,
        &[("method.integrator", "leapfrog")],
        &[],
    );
    assert_eq!(exp.swept, ["method.eos.tait.gamma"]);
    assert_eq!(ids(&exp), ["gamma=1", "gamma=7"]);
    assert!(exp
        .runs
        .iter()
        .all(|r| r.config.method.integrator == Integrator::Leapfrog));

    let exp = load(
        "set_both",
        PRODUCT,
        &[
            ("method.integrator", "leapfrog"),
            ("method.eos.tait.gamma", "3"),
        ],
        &[],
    );
    assert!(exp.swept.is_empty());
    assert_eq!(ids(&exp), ["run"]);
    assert_eq!(gamma(&exp, 0), 3.0);

    // Fixing one key of a zip group leaves the other varying.
    let exp = load(
        "set_zipped",
        "[sweep]\n\"method.h_factor\" = [1.2, 1.3, 1.5]\n\"method.eos.tait.gamma\" = [1, 3, 7]\n\
         zip = [[\"method.h_factor\", \"method.eos.tait.gamma\"]]\n",
        &[("method.eos.tait.gamma", "2")],
        &[],
    );
    assert_eq!(ids(&exp), ["h_factor=1.2", "h_factor=1.3", "h_factor=1.5"]);
    assert!((0..3).all(|i| gamma(&exp, i) == 2.0));
}

#[test]
fn filter_selects_runs() {
    let exp = load("filter", PRODUCT, &[], &[("method.integrator", "leapfrog")]);
    assert_eq!(
        ids(&exp),
        ["gamma=1,integrator=leapfrog", "gamma=7,integrator=leapfrog"]
    );
    let indices: Vec<usize> = exp.runs.iter().map(|r| r.index).collect();
    assert_eq!(indices, [0, 1]);
    assert_eq!(exp.swept.len(), 2, "filtering keeps the swept columns");

    // Numbers match numerically: 7.0 selects gamma = 7.
    let exp = load(
        "filter_num",
        PRODUCT,
        &[],
        &[("method.eos.tait.gamma", "7.0")],
    );
    assert_eq!(exp.runs.len(), 3);
    assert!(exp.runs.iter().all(|r| r.id.starts_with("gamma=7,")));

    let exp = load(
        "filter_two",
        PRODUCT,
        &[],
        &[
            ("method.eos.tait.gamma", "1"),
            ("method.integrator", "forward_euler"),
        ],
    );
    assert_eq!(ids(&exp), ["gamma=1,integrator=forward_euler"]);

    // A base key filters too.
    assert_eq!(
        load("filter_base", PRODUCT, &[], &[("scene.spacing", "0.05")])
            .runs
            .len(),
        6
    );
    assert!(
        load("filter_none", PRODUCT, &[], &[("scene.spacing", "0.1")])
            .runs
            .is_empty()
    );

    // A key that is neither set nor swept is an error naming it.
    let dir = scratch("sweep-filter_unknown");
    let path = write(&dir, "sw.toml", &format!("{BASE}{PRODUCT}"));
    let err = Experiment::load(&path, &[], &pairs(&[("method.kernal", "poly6")]))
        .expect_err("an unknown filter key");
    assert_eq!(err.key.as_deref(), Some("method.kernal"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn set_path_and_parse_value() {
    assert_eq!(parse_value("3"), Value::Integer(3));
    assert_eq!(parse_value("0.5"), Value::Float(0.5));
    assert_eq!(parse_value("true"), Value::Boolean(true));
    assert_eq!(parse_value("leapfrog"), Value::String("leapfrog".into()));
    assert_eq!(
        parse_value("\"leapfrog\""),
        Value::String("leapfrog".into())
    );
    let table = parse_value("{ tait = { gamma = 3 } }");
    assert_eq!(
        table
            .get("tait")
            .and_then(|t| t.get("gamma"))
            .and_then(Value::as_integer),
        Some(3)
    );

    // Tables are created on the way; a tag string met on the way becomes a tag table.
    let mut t: Table = toml::from_str("[method]\neos = \"tait\"\n").expect("TOML");
    set_path(&mut t, "method.eos.tait.gamma", Value::Integer(3)).expect("set");
    set_path(&mut t, "scene.spacing", Value::Float(0.1)).expect("set");
    let expected: Table =
        toml::from_str("[method.eos.tait]\ngamma = 3\n[scene]\nspacing = 0.1\n").expect("TOML");
    assert_eq!(t, expected);
    assert!(set_path(&mut t, "scene.spacing.x", Value::Integer(1)).is_err());
    assert!(set_path(&mut t, "method..h", Value::Integer(1)).is_err());
}

#[test]
fn list_prints_the_runs() {
    let dir = scratch("sweep-list");
    write(&dir, "sw.toml", &format!("{BASE}{PRODUCT}"));
    let out = run_sphlab(&dir, &["list", "sw.toml"]);
    assert!(out.status.success(), "{}", crate::harness::describe(&out));
    assert_eq!(
        String::from_utf8_lossy(&out.stdout),
        "sw: 6 runs\n\
         gamma=1,integrator=leapfrog\t200 fluid\t416 particles\n\
         gamma=1,integrator=symplectic\t200 fluid\t416 particles\n\
         gamma=1,integrator=forward_euler\t200 fluid\t416 particles\n\
         gamma=7,integrator=leapfrog\t200 fluid\t416 particles\n\
         gamma=7,integrator=symplectic\t200 fluid\t416 particles\n\
         gamma=7,integrator=forward_euler\t200 fluid\t416 particles\n"
    );
    let out = run_sphlab(
        &dir,
        &[
            "list",
            "sw.toml",
            "--set",
            "method.integrator=symplectic",
            "--filter",
            "method.eos.tait.gamma=7",
        ],
    );
    assert!(out.status.success(), "{}", crate::harness::describe(&out));
    assert_eq!(
        String::from_utf8_lossy(&out.stdout),
        "sw: 1 runs\ngamma=7\t200 fluid\t416 particles\n"
    );
    // Nothing is written by list.
    assert!(!dir.join("runs").exists());
    let stderr = expect_exit(&dir, &["list", "sw.toml", "--set", "method.h=0"], 2);
    assert!(stderr.contains("method.h"), "{stderr}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn variants_are_the_first_axis_and_restate_method_parts() {
    let dir = scratch("variants_are_the_first_axis");
    let file = write(
        &dir,
        "variants.toml",
        r#"name = "variants"
[scene]
kind = "box"
spacing = 0.1
[method]
eos = { tait = { gamma = 7 } }
[[variant]]
name = "report"
method = { eos = { linear = { k = 2.0 } }, integrator = "forward_euler" }
[[variant]]
name = "wcsph"
[sweep]
"run.seed" = [1, 2]
"#,
    );
    let exp = Experiment::load(&file, &[], &[]).expect("loads");
    assert_eq!(
        ids(&exp),
        [
            "variant=report,seed=1",
            "variant=report,seed=2",
            "variant=wcsph,seed=1",
            "variant=wcsph,seed=2"
        ]
    );
    assert_eq!(exp.swept, ["variant", "run.seed"]);
    // The variant replaces the whole `eos` (no second tag is merged in).
    assert_eq!(exp.runs[0].config.method.eos, Eos::Linear { k: Some(2.0) });
    assert_eq!(
        exp.runs[0].config.method.integrator,
        Integrator::ForwardEuler
    );
    assert_eq!(
        exp.runs[2].config.method.eos,
        Eos::Tait {
            gamma: 7.0,
            k: None
        }
    );
    let only = Experiment::load(&file, &[], &pairs(&[("variant", "wcsph")])).expect("loads");
    assert_eq!(ids(&only), ["variant=wcsph,seed=1", "variant=wcsph,seed=2"]);
    // A variant that breaks the definition is refused, naming it.
    let bad = write(
        &dir,
        "bad_variant.toml",
        "name = \"v\"\n[scene]\nkind = \"box\"\n[[variant]]\nname = \"x\"\nmethod = { kernal = \"poly6\" }\n",
    );
    let e = Experiment::load(&bad, &[], &[]).unwrap_err().to_string();
    assert!(e.contains("variant `x`") && e.contains("kernal"), "{e}");
}
