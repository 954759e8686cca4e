//! Sweep expansion: `[sweep]` maps dotted keys to value lists. Keys vary as a cartesian
//! product in the order written; `zip = [["a", "b"]]` makes listed keys vary together;
//! `repeats = N` adds `run.seed` = seed, seed + 1, ... Each run is a set of assignments
//! applied to the definition's TOML tree before it is deserialised.

use toml::{Table, Value};

/// One run's assignments, in sweep order.
pub type Assignments = Vec<(String, Value)>;

/// Most runs one sweep may expand to (with its variants): ten thousand, 280 times the largest
/// shipped sweep (36 runs).
pub const MAX_RUNS: usize = 10_000;

/// Sections that cannot be swept as a whole.
const SECTIONS: [&str; 7] = [
    "scene",
    "method",
    "physics",
    "run",
    "output",
    "run.stability",
    "sweep",
];

/// A parsed `[sweep]` table.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Sweep {
    /// Keys with their values, in the order written.
    pub axes: Vec<(String, Vec<Value>)>,
    /// Groups of keys that vary together.
    pub zip: Vec<Vec<String>>,
}

impl Sweep {
    /// Reads a `[sweep]` table; `seed` is the definition's seed, for `repeats`.
    pub fn parse(table: &Table, seed: u64) -> Result<Sweep, String> {
        let mut sweep = Sweep::default();
        for (key, value) in table {
            match key.as_str() {
                "zip" => {
                    let groups = value
                        .as_array()
                        .ok_or("sweep.zip must be a list of lists of keys")?;
                    for g in groups {
                        let keys = g
                            .as_array()
                            .ok_or("sweep.zip must be a list of lists of keys")?
                            .iter()
                            .map(|k| {
                                k.as_str()
                                    .map(str::to_owned)
                                    .ok_or("sweep.zip entries must be key strings")
                            })
                            .collect::<Result<Vec<_>, _>>()?;
                        sweep.zip.push(keys);
                    }
                }
                "repeats" => {
                    let n = value
                        .as_integer()
                        .filter(|&n| n >= 1)
                        .ok_or("sweep.repeats must be an integer >= 1")?;
                    if n as u64 > MAX_RUNS as u64 {
                        return Err(format!(
                            "sweep.repeats = {n} is more than the {MAX_RUNS} runs a sweep may have"
                        ));
                    }
                    let seeds = (0..n as u64)
                        .map(|k| Value::Integer(seed.wrapping_add(k) as i64))
                        .collect();
                    sweep.axes.push(("run.seed".into(), seeds));
                }
                _ => {
                    if SECTIONS.contains(&key.as_str()) {
                        return Err(format!(
                            "sweep key `{key}` names a whole section; sweep a scalar key inside it"
                        ));
                    }
                    let values = value
                        .as_array()
                        .ok_or_else(|| format!("sweep key `{key}` must map to a list of values"))?;
                    if values.is_empty() {
                        return Err(format!("sweep key `{key}` has an empty list"));
                    }
                    if let Some(bad) = values.iter().find(|v| v.is_array()) {
                        return Err(format!(
                            "sweep key `{key}` has a non-scalar value {bad}: values must be \
                             numbers, strings, booleans or method tables"
                        ));
                    }
                    sweep.axes.push((key.clone(), values.clone()));
                }
            }
        }
        for group in &sweep.zip {
            let mut len = None;
            for k in group {
                let axis =
                    sweep.axes.iter().find(|(key, _)| key == k).ok_or_else(|| {
                        format!("sweep.zip names `{k}`, which is not a sweep key")
                    })?;
                match len {
                    None => len = Some(axis.1.len()),
                    Some(l) if l != axis.1.len() => {
                        return Err(format!(
                            "sweep.zip group {group:?}: lists differ in length ({l} and {})",
                            axis.1.len()
                        ))
                    }
                    _ => {}
                }
            }
        }
        let runs = sweep.count();
        if runs > MAX_RUNS as f64 {
            return Err(format!(
                "the sweep expands to {runs:.3e} runs, more than the {MAX_RUNS} a sweep may have"
            ));
        }
        Ok(sweep)
    }

    /// The number of runs the sweep expands to: the product of the axes' lengths, a zip
    /// group counted once (as a float, which cannot overflow).
    pub fn count(&self) -> f64 {
        let mut groups: Vec<usize> = Vec::new();
        let mut runs = 1.0;
        for (key, values) in &self.axes {
            match self.zip.iter().position(|g| g.contains(key)) {
                Some(g) if groups.contains(&g) => {}
                Some(g) => {
                    groups.push(g);
                    runs *= values.len() as f64;
                }
                None => runs *= values.len() as f64,
            }
        }
        runs
    }

    /// Removes a key (when `--set` fixes it).
    pub fn remove(&mut self, key: &str) {
        self.axes.retain(|(k, _)| k != key);
        for g in &mut self.zip {
            g.retain(|k| k != key);
        }
        self.zip.retain(|g| !g.is_empty());
    }

    /// The swept keys in order.
    pub fn keys(&self) -> Vec<String> {
        self.axes.iter().map(|(k, _)| k.clone()).collect()
    }

    /// Every run's assignments: the cartesian product over axes (zip groups count as one
    /// axis, at the position of their first key), first axis slowest.
    pub fn expand(&self) -> Vec<Assignments> {
        // Build the axes: each a list of assignment tuples.
        let mut axes: Vec<Vec<Assignments>> = Vec::new();
        let mut done: Vec<&str> = Vec::new();
        for (key, values) in &self.axes {
            if done.contains(&key.as_str()) {
                continue;
            }
            let group = self.zip.iter().find(|g| g.contains(key));
            match group {
                Some(g) => {
                    let n = values.len();
                    let tuples = (0..n)
                        .map(|i| {
                            g.iter()
                                .map(|k| {
                                    let vals = &self.axes.iter().find(|(kk, _)| kk == k).unwrap().1;
                                    (k.clone(), vals[i].clone())
                                })
                                .collect()
                        })
                        .collect();
                    axes.push(tuples);
                    done.extend(g.iter().map(String::as_str));
                }
                None => {
                    axes.push(
                        values
                            .iter()
                            .map(|v| vec![(key.clone(), v.clone())])
                            .collect(),
                    );
                    done.push(key);
                }
            }
        }
        let mut runs: Vec<Assignments> = vec![Vec::new()];
        for axis in axes {
            let mut next = Vec::with_capacity(runs.len() * axis.len());
            for r in &runs {
                for a in &axis {
                    let mut x = r.clone();
                    x.extend(a.iter().cloned());
                    next.push(x);
                }
            }
            runs = next;
        }
        // Report assignments in the order the keys were written.
        let order = self.keys();
        for r in &mut runs {
            r.sort_by_key(|(k, _)| order.iter().position(|o| o == k));
        }
        runs
    }
}

/// Sets the dotted `key` in `table` to `value`, creating tables on the way. A string met on
/// the way (a method tag shorthand such as `eos = "tait"`) becomes the table `{ tait = {} }`.
pub fn set_path(table: &mut Table, key: &str, value: Value) -> Result<(), String> {
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(format!("`{key}` is not a dotted key"));
    }
    let mut t = table;
    for part in &parts[..parts.len() - 1] {
        let entry = t
            .entry(part.to_string())
            .or_insert_with(|| Value::Table(Table::new()));
        if let Value::String(tag) = entry {
            let mut inner = Table::new();
            inner.insert(tag.clone(), Value::Table(Table::new()));
            *entry = Value::Table(inner);
        }
        t = match entry {
            Value::Table(inner) => inner,
            other => {
                return Err(format!(
                    "`{key}`: `{part}` holds the value {other}, not a table"
                ))
            }
        };
    }
    let last = parts[parts.len() - 1];
    t.insert(last.to_string(), value);
    Ok(())
}

/// Reads the dotted `key` from `table`.
pub fn get_path<'a>(table: &'a Table, key: &str) -> Option<&'a Value> {
    let mut parts = key.split('.');
    let mut v = table.get(parts.next()?)?;
    for part in parts {
        v = match v {
            Value::Table(t) => t.get(part)?,
            Value::String(s) if s == part => return Some(v),
            _ => return None,
        };
    }
    Some(v)
}

/// A value as it appears in run ids and summary columns: numbers and strings plain, tables
/// as `tag-key1value1-...`.
pub fn render(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        Value::Integer(i) => i.to_string(),
        Value::Float(f) => format!("{f}"),
        Value::Boolean(b) => b.to_string(),
        Value::Datetime(d) => d.to_string(),
        Value::Array(a) => a.iter().map(render).collect::<Vec<_>>().join("+"),
        Value::Table(t) => t
            .iter()
            .map(|(k, v)| match v {
                Value::Table(inner) if inner.is_empty() => k.clone(),
                Value::Table(_) => format!("{k}-{}", render(v)),
                _ => format!("{k}{}", render(v)),
            })
            .collect::<Vec<_>>()
            .join("-"),
    }
}

/// Readable run id from the assignments: `gamma=7,integrator=leapfrog`, using the last part
/// of each key unless two keys share it; characters unsafe in file names become `_`.
pub fn run_id(assign: &Assignments) -> String {
    if assign.is_empty() {
        return "run".into();
    }
    let short = |k: &str| k.rsplit('.').next().unwrap_or(k).to_string();
    let names: Vec<String> = assign
        .iter()
        .map(|(k, _)| {
            let s = short(k);
            if assign.iter().filter(|(o, _)| short(o) == s).count() > 1 {
                k.clone()
            } else {
                s
            }
        })
        .collect();
    let raw = names
        .iter()
        .zip(assign)
        .map(|(n, (_, v))| format!("{n}={}", render(v)))
        .collect::<Vec<_>>()
        .join(",");
    raw.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._,=+-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Parses the value of `--set key=value` or `--filter key=value`: TOML if it parses, else a
/// plain string.
pub fn parse_value(text: &str) -> Value {
    toml::from_str::<Table>(&format!("v = {text}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| Value::String(text.to_string()))
}

/// True when two values are equal as rendered, or numerically.
pub fn values_match(a: &Value, b: &Value) -> bool {
    let num = |v: &Value| match v {
        Value::Integer(i) => Some(*i as f64),
        Value::Float(f) => Some(*f),
        _ => None,
    };
    match (num(a), num(b)) {
        (Some(x), Some(y)) => x == y,
        _ => render(a) == render(b),
    }
}
