//! One source of defaults per key (issue 13): setting any key of the resolved default
//! configuration to its own resolved value, by `--set` or in a config file holding just that
//! key, gives the default configuration back. Before the fix, a partial section took its
//! missing keys from the inner struct's serde defaults (`--set fsi.fluid.cfl=0.8` reset the
//! grid to 32^3 cells, `--set fsi.coupling.sides="inner"` the penalty factor to 0.1).

use paradyn_sim::config::{load, ConfigSource};
use paradyn_sim::Config;
use toml::Value;

/// Every leaf of `t` (arrays are leaves) as `(dotted path, value)`.
fn leaves(prefix: &str, t: &toml::Table, out: &mut Vec<(String, Value)>) {
    for (k, v) in t {
        let p = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            Value::Table(s) => leaves(&p, s, out),
            _ => out.push((p, v.clone())),
        }
    }
}

/// A table holding only `path = value`.
fn nested(path: &str, value: &Value) -> toml::Table {
    let parts: Vec<&str> = path.split('.').collect();
    let mut t = toml::Table::new();
    t.insert(parts[parts.len() - 1].to_string(), value.clone());
    for p in parts[..parts.len() - 1].iter().rev() {
        let mut up = toml::Table::new();
        up.insert(p.to_string(), Value::Table(t));
        t = up;
    }
    t
}

#[test]
fn setting_any_key_to_its_default_changes_nothing() {
    let base = load::<Config>(&ConfigSource::default())
        .unwrap()
        .resolved_toml;
    let table: toml::Table = toml::from_str(&base).unwrap();
    let mut all = Vec::new();
    leaves("", &table, &mut all);
    assert!(all.len() > 100, "{} keys", all.len());
    let dir = std::env::temp_dir().join(format!("paradyn-cfgdef-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("one.toml");
    let mut bad = Vec::new();
    for (path, value) in &all {
        let set = ConfigSource {
            file: None,
            sets: vec![format!("{path}={value}")],
        };
        match load::<Config>(&set) {
            Ok(l) if l.resolved_toml == base => {}
            Ok(_) => bad.push(format!("--set {path}={value}: resolved config differs")),
            Err(e) => bad.push(format!("--set {path}={value}: {e}")),
        }
        std::fs::write(&file, toml::to_string(&nested(path, value)).unwrap()).unwrap();
        let from_file = ConfigSource {
            file: Some(file.clone()),
            sets: vec![],
        };
        match load::<Config>(&from_file) {
            Ok(l) if l.resolved_toml == base => {}
            Ok(_) => bad.push(format!("file with {path}: resolved config differs")),
            Err(e) => bad.push(format!("file with {path}: {e}")),
        }
    }
    assert!(
        bad.is_empty(),
        "{} of {} keys:\n{}",
        bad.len(),
        all.len(),
        bad.join("\n")
    );
}

/// Every floating-point key refuses a non-finite value, and the message names exactly that
/// key (issue 13: keys were prefixed twice, `wind.wind.*`, or not at all, `coupling.*` for
/// `fsi.coupling.*`, and whole sections went unchecked).
#[test]
fn every_float_key_refuses_nan_naming_exactly_that_key() {
    let base = load::<Config>(&ConfigSource::default())
        .unwrap()
        .resolved_toml;
    let table: toml::Table = toml::from_str(&base).unwrap();
    let mut all = Vec::new();
    leaves("", &table, &mut all);
    let floats: Vec<String> = all
        .iter()
        .flat_map(|(path, v)| match v {
            Value::Float(_) => vec![path.clone()],
            Value::Array(a) if a.iter().all(|x| matches!(x, Value::Float(_))) && !a.is_empty() => {
                vec![path.clone()]
            }
            _ => vec![],
        })
        .collect();
    assert!(floats.len() > 60, "{} float keys", floats.len());
    let mut bad = Vec::new();
    for path in &floats {
        let v = match all.iter().find(|(p, _)| p == path).map(|(_, v)| v) {
            Some(Value::Array(a)) => {
                let mut a = a.clone();
                a[0] = Value::Float(f64::NAN);
                Value::Array(a).to_string()
            }
            _ => "nan".to_string(),
        };
        let set = ConfigSource {
            file: None,
            sets: vec![format!("{path}={v}")],
        };
        match load::<Config>(&set) {
            Ok(_) => bad.push(format!("--set {path}={v}: accepted")),
            Err(e) if e.key == *path || e.key.starts_with(&format!("{path}[")) => {}
            Err(e) => bad.push(format!(
                "--set {path}={v}: names `{}` ({})",
                e.key, e.reason
            )),
        }
    }
    assert!(
        bad.is_empty(),
        "{} of {} float keys:\n{}",
        bad.len(),
        floats.len(),
        bad.join("\n")
    );
}

/// Every key that is not a string refuses a string, naming exactly that key.
#[test]
fn every_non_string_key_refuses_a_string_naming_exactly_that_key() {
    let base = load::<Config>(&ConfigSource::default())
        .unwrap()
        .resolved_toml;
    let table: toml::Table = toml::from_str(&base).unwrap();
    let mut all = Vec::new();
    leaves("", &table, &mut all);
    let mut bad = Vec::new();
    let mut tried = 0;
    for (path, v) in &all {
        if matches!(v, Value::String(_)) {
            continue;
        }
        tried += 1;
        let set = ConfigSource {
            file: None,
            sets: vec![format!("{path}=\"bad\"")],
        };
        match load::<Config>(&set) {
            Ok(_) => bad.push(format!("--set {path}=\"bad\": accepted")),
            Err(e) if e.key == *path => {}
            Err(e) => bad.push(format!(
                "--set {path}=\"bad\": names `{}` ({})",
                e.key, e.reason
            )),
        }
    }
    assert!(tried > 150, "{tried} keys");
    assert!(
        bad.is_empty(),
        "{} of {tried} keys:\n{}",
        bad.len(),
        bad.join("\n")
    );
}
