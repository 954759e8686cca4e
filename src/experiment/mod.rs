//! Experiments: reading and validating definitions, expanding sweeps into runs, and running
//! them. Everything is checked before any run starts or any folder is created.

pub mod definition;
pub mod preflight;
pub mod runner;
pub mod summary;
pub mod sweep;

use definition::{Header, RunConfig};
pub use preflight::Checks;
use std::fmt;
use std::path::{Path, PathBuf};
use sweep::{Assignments, Sweep};
use toml::{Table, Value};

/// A definition that cannot be used, with the file, the key and the reason.
#[derive(Clone, Debug, PartialEq)]
pub struct DefinitionError {
    /// The definition file.
    pub file: PathBuf,
    /// The key at fault, where known.
    pub key: Option<String>,
    /// What is wrong and what is allowed (with line and column where the parser knows them).
    pub message: String,
}

impl fmt::Display for DefinitionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.key {
            Some(k) => write!(f, "{}: key `{k}`: {}", self.file.display(), self.message),
            None => write!(f, "{}: {}", self.file.display(), self.message),
        }
    }
}

impl std::error::Error for DefinitionError {}

/// One run of an experiment.
#[derive(Clone, Debug)]
pub struct RunSpec {
    /// Readable id, unique within the experiment (the folder name).
    pub id: String,
    /// Position in the expansion.
    pub index: usize,
    /// The swept values of this run.
    pub assignments: Assignments,
    /// The fully resolved configuration.
    pub config: RunConfig,
    /// What the run builds (counted on its built scene before anything runs).
    pub size: preflight::Size,
}

/// A parsed, validated and expanded experiment.
#[derive(Clone, Debug)]
pub struct Experiment {
    /// The definition file.
    pub file: PathBuf,
    /// The definition text, copied to the output folder.
    pub text: String,
    /// Name, description, charts.
    pub header: Header,
    /// The swept keys, in order (the summary's parameter columns).
    pub swept: Vec<String>,
    /// The runs.
    pub runs: Vec<RunSpec>,
}

/// The whole file, for error reporting with line numbers.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct WholeFile {
    name: String,
    #[serde(default)]
    description: String,
    scene: crate::scene::Scene,
    #[serde(default)]
    method: crate::sim::method::Method,
    #[serde(default)]
    physics: crate::physics::Physics,
    #[serde(default)]
    run: definition::RunSection,
    #[serde(default)]
    output: definition::OutputSection,
    #[serde(default)]
    sweep: Option<Table>,
    #[serde(default)]
    analysis: definition::Analysis,
    #[serde(default)]
    variant: Vec<Table>,
    #[serde(default)]
    validation: Option<definition::Section>,
}

const HEADER_KEYS: [&str; 6] = [
    "name",
    "description",
    "sweep",
    "analysis",
    "variant",
    "validation",
];

/// Applies a `[[variant]]` to a run table: each section it names (`scene`, `method`,
/// `physics`, `run`, `output`) has its keys replaced by the variant's (`run.stability` is
/// merged key by key), so a variant restates whole method parts such as `eos`.
fn apply_variant(table: &mut Table, variant: &Table) {
    for (section, value) in variant {
        if section == "name" {
            continue;
        }
        match (table.get_mut(section), value) {
            (Some(Value::Table(base)), Value::Table(over)) => {
                for (k, v) in over {
                    match (base.get_mut(k), v) {
                        (Some(Value::Table(inner)), Value::Table(vt)) if k == "stability" => {
                            for (kk, vv) in vt {
                                inner.insert(kk.clone(), vv.clone());
                            }
                        }
                        _ => {
                            base.insert(k.clone(), v.clone());
                        }
                    }
                }
            }
            _ => {
                table.insert(section.clone(), value.clone());
            }
        }
    }
}

impl Experiment {
    /// Reads `file`, applies `--set` overrides, expands the sweep, validates every run and
    /// keeps those matching every `--filter`; each kept run's scene is built and checked
    /// ([`preflight`]) as for a full run without `--force`.
    pub fn load(
        file: &Path,
        sets: &[(String, String)],
        filters: &[(String, String)],
    ) -> Result<Experiment, DefinitionError> {
        Self::load_with(file, sets, filters, &Checks::default())
    }

    /// As [`Experiment::load`], checking the runs as `checks` says they will run.
    pub fn load_with(
        file: &Path,
        sets: &[(String, String)],
        filters: &[(String, String)],
        checks: &Checks,
    ) -> Result<Experiment, DefinitionError> {
        let text = std::fs::read_to_string(file).map_err(|e| DefinitionError {
            file: file.to_path_buf(),
            key: None,
            message: format!("cannot read the file: {e}"),
        })?;
        Self::from_text_with(file, text, sets, filters, checks)
    }

    /// As [`Experiment::load`], with the definition's text given; `file` names it in errors.
    pub fn from_text(
        file: &Path,
        text: String,
        sets: &[(String, String)],
        filters: &[(String, String)],
    ) -> Result<Experiment, DefinitionError> {
        Self::from_text_with(file, text, sets, filters, &Checks::default())
    }

    /// As [`Experiment::load_with`], with the definition's text given.
    pub fn from_text_with(
        file: &Path,
        text: String,
        sets: &[(String, String)],
        filters: &[(String, String)],
        checks: &Checks,
    ) -> Result<Experiment, DefinitionError> {
        let err = |key: Option<&str>, message: String| DefinitionError {
            file: file.to_path_buf(),
            key: key.map(str::to_owned),
            message,
        };
        let mut table: Table = toml::from_str(&text).map_err(|e| err(None, e.to_string()))?;
        // Apply --set before the strict parse so overrides are checked the same way.
        for (k, v) in sets {
            sweep::set_path(&mut table, k, sweep::parse_value(v))
                .map_err(|m| err(Some(k), format!("--set: {m}")))?;
        }
        // The scene is a tagged table, whose type errors serde reports without the key:
        // find the key by trying the scene's keys one at a time.
        let parse_error = |message: String| match scene_culprit(&table) {
            Some((key, why)) => err(Some(&key), format!("{why}\n{message}")),
            None => err(sets.first().map(|(k, _)| k.as_str()), message),
        };
        if sets.is_empty() {
            toml::from_str::<WholeFile>(&text).map_err(|e| parse_error(e.to_string()))?;
        } else {
            WholeFile::deserialize_table(&table).map_err(parse_error)?;
        }
        let header_table: Table = table
            .iter()
            .filter(|(k, _)| {
                ["name", "description", "analysis", "validation"].contains(&k.as_str())
            })
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        let header: Header = Header::deserialize_table(&header_table).map_err(|e| err(None, e))?;
        if header.name.is_empty()
            || !header
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(err(
                Some("name"),
                format!(
                    "`{}` is not a valid name: use letters, digits, `_` and `-`",
                    header.name
                ),
            ));
        }
        let base: Table = table
            .iter()
            .filter(|(k, _)| !HEADER_KEYS.contains(&k.as_str()))
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        let base_config = RunConfig::deserialize_table(&base).map_err(|e| err(None, e))?;
        base_config.validate().map_err(|m| {
            let key = key_of(&m).map(str::to_owned);
            err(key.as_deref(), m)
        })?;
        let sweep_table = match table.get("sweep") {
            Some(Value::Table(t)) => t.clone(),
            Some(_) => return Err(err(Some("sweep"), "must be a table".into())),
            None => Table::new(),
        };
        let mut sw =
            Sweep::parse(&sweep_table, base_config.run.seed).map_err(|m| err(Some("sweep"), m))?;
        for (k, _) in sets {
            sw.remove(k);
        }
        // Named variants form the first sweep axis, `variant`.
        let variants: Vec<Table> = match table.get("variant") {
            Some(Value::Array(items)) => items
                .iter()
                .map(|v| {
                    v.as_table()
                        .cloned()
                        .ok_or("each [[variant]] must be a table")
                })
                .collect::<Result<_, _>>()
                .map_err(|m| err(Some("variant"), m.into()))?,
            Some(_) => {
                return Err(err(
                    Some("variant"),
                    "write variants as [[variant]] tables".into(),
                ))
            }
            None => Vec::new(),
        };
        let mut names = Vec::new();
        for (i, v) in variants.iter().enumerate() {
            let name = v.get("name").and_then(Value::as_str).ok_or_else(|| {
                err(
                    Some(&format!("variant[{i}].name")),
                    "each [[variant]] needs a name".into(),
                )
            })?;
            if names.iter().any(|n: &Value| n.as_str() == Some(name)) {
                return Err(err(
                    Some("variant"),
                    format!("two variants are named `{name}`"),
                ));
            }
            let mut t = base.clone();
            apply_variant(&mut t, v);
            let cfg = RunConfig::deserialize_table(&t)
                .map_err(|m| err(Some(&format!("variant `{name}`")), m))?;
            cfg.validate()
                .map_err(|m| err(Some(&format!("variant `{name}`")), m))?;
            names.push(Value::String(name.to_string()));
        }
        if !names.is_empty() {
            sw.axes.insert(0, ("variant".into(), names));
        }
        if sw.count() > sweep::MAX_RUNS as f64 {
            return Err(err(
                Some("sweep"),
                format!(
                    "the sweep and the variants expand to {:.3e} runs, more than the {} a sweep \
                     may have",
                    sw.count(),
                    sweep::MAX_RUNS
                ),
            ));
        }
        // Each swept value must be valid on its own, so the error names the key.
        for (key, values) in sw.axes.iter().filter(|(k, _)| k != "variant") {
            for v in values {
                let mut t = base.clone();
                sweep::set_path(&mut t, key, v.clone())
                    .map_err(|m| err(Some(&format!("sweep.\"{key}\"")), m))?;
                let cfg = RunConfig::deserialize_table(&t).map_err(|m| {
                    err(
                        Some(&format!("sweep.\"{key}\"")),
                        format!("value {v}: {m} (is `{key}` a key of the definition?)"),
                    )
                })?;
                cfg.validate().map_err(|m| {
                    err(Some(&format!("sweep.\"{key}\"")), format!("value {v}: {m}"))
                })?;
            }
        }
        let mut runs = Vec::new();
        let mut seen = std::collections::HashSet::new();
        for assignments in sw.expand() {
            let mut run_table = base.clone();
            for (k, v) in &assignments {
                if k == "variant" {
                    let chosen = variants
                        .iter()
                        .find(|t| t.get("name") == Some(v))
                        .expect("variant names come from the variants");
                    apply_variant(&mut run_table, chosen);
                } else {
                    sweep::set_path(&mut run_table, k, v.clone()).map_err(|m| err(Some(k), m))?;
                }
            }
            let id = sweep::run_id(&assignments);
            let config = RunConfig::deserialize_table(&run_table)
                .map_err(|m| err(Some(&id), format!("run `{id}`: {m}")))?;
            config
                .validate()
                .map_err(|m| err(Some(&id), format!("run `{id}`: incompatible values: {m}")))?;
            let keep = filters.iter().all(|(fk, fv)| {
                let swept = assignments.iter().find(|(k, _)| k == fk).map(|(_, v)| v);
                swept
                    .or_else(|| sweep::get_path(&run_table, fk))
                    .is_some_and(|v| sweep::values_match(v, &sweep::parse_value(fv)))
            });
            if !seen.insert(id.clone()) {
                return Err(err(
                    Some("sweep"),
                    format!("two runs would share the id `{id}`: make the swept values distinct"),
                ));
            }
            if keep {
                let size = preflight::check(&config, checks).map_err(|r| {
                    let swept = assignments.iter().any(|(k, _)| *k == r.key);
                    let key = if swept {
                        format!("sweep.\"{}\"", r.key)
                    } else {
                        r.key
                    };
                    let message = if sw.axes.is_empty() {
                        r.message
                    } else {
                        format!("run `{id}`: {}", r.message)
                    };
                    err(Some(&key), message)
                })?;
                runs.push(RunSpec {
                    id,
                    index: runs.len(),
                    assignments,
                    config,
                    size,
                });
            }
        }
        for (fk, _) in filters {
            if sweep::get_path(&base, fk).is_none() && !sw.keys().contains(fk) {
                return Err(err(
                    Some(fk),
                    "--filter names a key that is neither set in the definition nor swept".into(),
                ));
            }
        }
        Ok(Experiment {
            file: file.to_path_buf(),
            text,
            header,
            swept: sw.keys(),
            runs,
        })
    }
}

/// The scene key whose value does not deserialise, with the reason: each key is tried alone
/// with the scene's `kind`.
fn scene_culprit(table: &Table) -> Option<(String, String)> {
    let scene = table.get("scene")?.as_table()?;
    let kind = scene.get("kind")?.clone();
    for (k, v) in scene {
        if k == "kind" {
            continue;
        }
        let mut one = Table::new();
        one.insert("kind".into(), kind.clone());
        one.insert(k.clone(), v.clone());
        if let Err(e) = crate::scene::Scene::deserialize_table(&one) {
            return Some((format!("scene.{k}"), e));
        }
    }
    None
}

/// The key named at the start of a validation message (`scene.spacing must be ...`).
fn key_of(message: &str) -> Option<&str> {
    message.split_whitespace().next().filter(|w| {
        w.contains('.')
            && w.chars()
                .all(|c| c.is_ascii_alphanumeric() || "._".contains(c))
    })
}

/// Deserialising a type from a TOML table, with the error as text.
trait FromTable: Sized {
    fn deserialize_table(t: &Table) -> Result<Self, String>;
}

impl<T: serde::de::DeserializeOwned> FromTable for T {
    fn deserialize_table(t: &Table) -> Result<Self, String> {
        T::deserialize(Value::Table(t.clone())).map_err(|e| e.to_string().trim().to_string())
    }
}
