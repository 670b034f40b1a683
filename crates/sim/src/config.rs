//! Configuration loading: a TOML file (or the built-in default), then `--set dotted.key=value`
//! overrides, then typed deserialisation with `deny_unknown_fields` and validation. Every error
//! names the key (dotted path) or the file and line.

use std::path::{Path, PathBuf};

use paradyn_core::InputError;
use serde::de::DeserializeOwned;
use serde::Serialize;
use toml::Value;

/// Where a configuration comes from.
#[derive(Debug, Clone, Default)]
pub struct ConfigSource {
    /// `--config FILE`; `None` runs the built-in default.
    pub file: Option<PathBuf>,
    /// `--set KEY=VALUE` overrides, applied in order.
    pub sets: Vec<String>,
}

/// A configuration that can check itself after parsing.
pub trait Validate {
    /// Check every value; the error names the dotted key.
    fn validate(&self) -> Result<(), InputError>;
}

/// A loaded, validated configuration.
#[derive(Debug, Clone)]
pub struct Loaded<T> {
    /// The typed, validated configuration.
    pub config: T,
    /// Directory against which relative paths in the configuration are resolved: the config
    /// file's directory, or the current directory for the built-in default.
    pub base_dir: PathBuf,
    /// The fully resolved configuration as TOML (defaults filled in), written to `config.toml`.
    pub resolved_toml: String,
}

impl<T> Loaded<T> {
    /// Resolve a path given in the configuration.
    pub fn resolve(&self, p: &str) -> PathBuf {
        let path = Path::new(p);
        if path.is_absolute() {
            path.to_path_buf()
        } else {
            self.base_dir.join(path)
        }
    }
}

/// Read a TOML document; syntax errors name `file:line:column`.
pub fn parse_toml(text: &str, source: &str) -> Result<toml::Table, InputError> {
    text.parse::<toml::Table>().map_err(|e| {
        let loc = e
            .span()
            .map(|s| {
                let (line, col) = line_col(text, s.start);
                format!("{source}:{line}:{col}")
            })
            .unwrap_or_else(|| source.to_string());
        InputError::new(loc, format!("invalid TOML: {}", e.message()))
    })
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Apply one `dotted.key=value` override. The value is read as a TOML value (`120`, `[4,0,0]`,
/// `"rk4"`, `true`); anything that is not valid TOML is taken as a bare string.
pub fn apply_set(table: &mut toml::Table, set: &str) -> Result<(), InputError> {
    let (key, raw) = set
        .split_once('=')
        .ok_or_else(|| InputError::new("--set", format!("expected KEY=VALUE, got `{set}`")))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(|p| p.trim().is_empty()) {
        return Err(InputError::new(
            "--set",
            format!("malformed key in `{set}`"),
        ));
    }
    let raw = raw.trim();
    if raw.contains(['\n', '\r']) {
        return Err(InputError::new(
            key,
            format!(
                "the --set value must be one line; `{}` continues after a line break \
                 (give each key its own --set)",
                shorten(raw.lines().next().unwrap_or(""))
            ),
        ));
    }
    let value = match format!("v = {raw}").parse::<toml::Table>() {
        Ok(mut t) if t.len() == 1 => t.remove("v").expect("parsed key"),
        Ok(_) => {
            return Err(InputError::new(
                key,
                format!(
                    "`{}` holds more than one value (give each key its own --set)",
                    shorten(raw)
                ),
            ))
        }
        // A value written as a number, an array, a table or a quoted string must parse as
        // one: `[1e400,0,0]` is an out-of-range number, not the string "[1e400,0,0]".
        Err(e) if looks_like_toml_value(raw) => {
            return Err(InputError::new(
                key,
                format!(
                    "`{}` is not a valid TOML value: {}",
                    shorten(raw),
                    e.message().lines().next().unwrap_or("").trim()
                ),
            ))
        }
        Err(_) => Value::String(raw.to_string()),
    };
    let parts: Vec<&str> = key.split('.').map(str::trim).collect();
    let mut cur = table;
    for (i, part) in parts[..parts.len() - 1].iter().enumerate() {
        let entry = cur
            .entry(part.to_string())
            .or_insert_with(|| Value::Table(toml::Table::new()));
        cur = match entry {
            Value::Table(t) => t,
            _ => {
                return Err(InputError::new(
                    parts[..=i].join("."),
                    "is a value, not a section, so it cannot take sub-keys",
                ))
            }
        };
    }
    cur.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}

/// A `--set` value meant as a TOML number, array, inline table or quoted string (not a bare
/// word such as `rk4` or a path).
fn looks_like_toml_value(raw: &str) -> bool {
    let numeric = raw.starts_with(|c: char| c.is_ascii_digit() || c == '+' || c == '-')
        && raw
            .chars()
            .all(|c| c.is_ascii_digit() || "+-._eE".contains(c));
    numeric || raw.starts_with(['[', '{', '"', '\''])
}

/// Longest value echoed in a message, in characters.
const ECHO_CHARS: usize = 80;

/// `s`, or its start and its length when it is longer than [`ECHO_CHARS`] (a 100 KB value is
/// not echoed in full).
pub fn shorten(s: &str) -> String {
    let n = s.chars().count();
    if n <= ECHO_CHARS {
        s.to_string()
    } else {
        let head: String = s.chars().take(ECHO_CHARS).collect();
        format!("{head}... ({n} characters)")
    }
}

/// Shorten every double-quoted run in a serde message (the echoed values).
fn shorten_quoted(msg: &str) -> String {
    let mut out = String::new();
    let mut parts = msg.split('"');
    if let Some(first) = parts.next() {
        out.push_str(first);
    }
    for (i, p) in parts.enumerate() {
        out.push('"');
        out.push_str(&if i % 2 == 0 {
            shorten(p)
        } else {
            p.to_string()
        });
    }
    out
}

/// Deserialise a TOML table into `T`, reporting the dotted path of the first bad key.
pub fn from_table<T: DeserializeOwned>(table: toml::Table) -> Result<T, InputError> {
    let de = Value::Table(table.clone());
    serde_path_to_error::deserialize::<_, T>(de).map_err(|e| {
        let path = e.path().to_string();
        let key = if path == "." { String::new() } else { path };
        // toml appends "in `section`" on a second line: the key already says where.
        let msg = e.into_inner().to_string();
        let msg = shorten_quoted(msg.lines().next().unwrap_or("").trim());
        let key = if key.is_empty() {
            "config".to_string()
        } else {
            tagged_field::<T>(&table, &key, &msg).unwrap_or(key)
        };
        InputError::new(key, msg)
    })
}

/// The field of the internally tagged enum table at `key` that makes the error `msg`: serde
/// buffers such a table whole, so its path stops at the table. Each field is left out in
/// turn; the one whose absence changes the error is named.
fn tagged_field<T: DeserializeOwned>(table: &toml::Table, key: &str, msg: &str) -> Option<String> {
    let parts: Vec<&str> = key.split('.').collect();
    let mut t = table.clone();
    let Some(Value::Table(inner)) = lookup(&mut t, &parts) else {
        return None;
    };
    if !TAG_KEYS.iter().any(|k| inner.contains_key(*k)) {
        return None;
    }
    let fields: Vec<String> = inner
        .keys()
        .filter(|k| !TAG_KEYS.contains(&k.as_str()))
        .cloned()
        .collect();
    fields.into_iter().find_map(|f| {
        let mut t = table.clone();
        if let Some(Value::Table(inner)) = lookup(&mut t, &parts) {
            inner.remove(&f);
        }
        let changed = match serde_path_to_error::deserialize::<_, T>(Value::Table(t)) {
            Ok(_) => true,
            Err(e) => {
                let m = e.into_inner().to_string();
                shorten_quoted(m.lines().next().unwrap_or("").trim()) != msg
            }
        };
        changed.then(|| format!("{key}.{f}"))
    })
}

/// Keys that name the variant of an internally tagged enum section (`porosity.model`,
/// `problem.kind`, a distribution's `dist`): a user table with another variant replaces the
/// default's whole instead of merging into it.
const TAG_KEYS: [&str; 3] = ["model", "kind", "dist"];

/// Merge `user` into `base` (the resolved defaults): tables merge key by key, any other value
/// (and a table of another enum variant) replaces. So a key the user leaves out always takes
/// the outer default (issue 13: `--set fsi.fluid.cfl=0.7` used to reset `fsi.fluid.cells` to
/// the fluid solver's own default, and `--set fsi.coupling.sides=...` the penalty factor).
pub fn merge_into_defaults(base: &mut toml::Table, user: toml::Table) {
    for (k, uv) in user {
        match (base.get_mut(&k), uv) {
            (Some(Value::Table(bt)), Value::Table(ut))
                if !TAG_KEYS
                    .iter()
                    .any(|t| ut.get(*t).is_some_and(|v| bt.get(*t) != Some(v))) =>
            {
                merge_into_defaults(bt, ut)
            }
            (_, uv) => {
                base.insert(k, uv);
            }
        }
    }
}

/// Keys holding file paths (or `builtin:NAME`). A relative path is made absolute against the
/// config file's directory when loading, so the resolved `config.toml` a run writes replays
/// from any directory (issue 13). Each is `section.key`.
const PATH_KEYS: [&str; 6] = [
    "flight.canopy_table",
    "flight.payload_table",
    "wind.profile_table",
    "wind.sounding",
    "mesh.import_file",
    "coeffs.body.mesh",
];

/// The value at the dotted path `parts` in `t`, if every section on the way is a table.
fn lookup<'a>(t: &'a mut toml::Table, parts: &[&str]) -> Option<&'a mut Value> {
    let (first, rest) = parts.split_first()?;
    let v = t.get_mut(*first)?;
    match v {
        _ if rest.is_empty() => Some(v),
        Value::Table(inner) => lookup(inner, rest),
        _ => None,
    }
}

fn absolute_paths(table: &mut toml::Table, base_dir: &Path) {
    for key in PATH_KEYS {
        let parts: Vec<&str> = key.split('.').collect();
        if let Some(Value::String(v)) = lookup(table, &parts) {
            let path = Path::new(v.as_str());
            if !v.starts_with("builtin:") && path.is_relative() {
                if let Ok(abs) = std::path::absolute(base_dir.join(path)) {
                    *v = abs.display().to_string();
                }
            }
        }
    }
}

/// Load, override, deserialise and validate a configuration.
pub fn load<T>(src: &ConfigSource) -> Result<Loaded<T>, InputError>
where
    T: DeserializeOwned + Serialize + Validate + Default,
{
    let (mut table, base_dir) = match &src.file {
        Some(path) => {
            let name = path.display().to_string();
            let text = std::fs::read_to_string(path).map_err(|e| {
                InputError::new(name.clone(), format!("cannot read config file: {e}"))
            })?;
            let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
            (
                parse_toml(&text, &name)?,
                if dir.as_os_str().is_empty() {
                    PathBuf::from(".")
                } else {
                    dir
                },
            )
        }
        None => (toml::Table::new(), PathBuf::from(".")),
    };
    for set in &src.sets {
        apply_set(&mut table, set)?;
    }
    let mut base = toml::Table::try_from(T::default())
        .map_err(|e| InputError::new("config", format!("cannot serialise the defaults: {e}")))?;
    merge_into_defaults(&mut base, table);
    absolute_paths(&mut base, &base_dir);
    let config: T = from_table(base)?;
    config.validate()?;
    let resolved_toml = toml::to_string(&config)
        .map_err(|e| InputError::new("config", format!("cannot serialise resolved config: {e}")))?;
    Ok(Loaded {
        config,
        base_dir,
        resolved_toml,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize, Serialize, Default, PartialEq)]
    #[serde(deny_unknown_fields, default)]
    struct Inner {
        mass_kg: f64,
        v: Vec<f64>,
    }

    #[derive(Debug, Deserialize, Serialize, Default, PartialEq)]
    #[serde(deny_unknown_fields, default)]
    struct Top {
        payload: Inner,
        name: String,
    }

    #[test]
    fn set_overrides_nested_values_with_toml_types() {
        let mut t = toml::Table::new();
        apply_set(&mut t, "payload.mass_kg=120").unwrap();
        apply_set(&mut t, "payload.v=[4,0,0]").unwrap();
        apply_set(&mut t, "name=rk4").unwrap();
        let top: Top = from_table(t).unwrap();
        assert_eq!(top.payload.mass_kg, 120.0);
        assert_eq!(top.payload.v, vec![4.0, 0.0, 0.0]);
        assert_eq!(top.name, "rk4");
    }

    #[test]
    fn wrong_type_names_the_dotted_key() {
        let mut t = toml::Table::new();
        apply_set(&mut t, "payload.mass_kg=\"heavy\"").unwrap();
        let e = from_table::<Top>(t).unwrap_err();
        assert_eq!(e.key, "payload.mass_kg");
    }

    #[test]
    fn unknown_key_is_named() {
        let mut t = toml::Table::new();
        apply_set(&mut t, "payload.mas_kg=1").unwrap();
        let e = from_table::<Top>(t).unwrap_err();
        assert!(e.to_string().contains("mas_kg"), "{e}");
        assert!(e.key.starts_with("payload"), "{e}");
    }

    #[test]
    fn syntax_error_gives_line() {
        let e = parse_toml("a = 1\nb = = 2\n", "x.toml").unwrap_err();
        assert!(e.key.starts_with("x.toml:2:"), "{e}");
    }

    #[test]
    fn set_without_equals_is_rejected() {
        let mut t = toml::Table::new();
        assert_eq!(
            apply_set(&mut t, "payload.mass_kg").unwrap_err().key,
            "--set"
        );
        assert_eq!(apply_set(&mut t, ".x=1").unwrap_err().key, "--set");
        apply_set(&mut t, "name=1").unwrap();
        assert!(apply_set(&mut t, "name.sub=1").is_err());
    }

    /// A value that goes on after a line break (a pasted TOML fragment) is refused, naming the
    /// key, instead of keeping the first line and dropping the rest silently (issue 13).
    #[test]
    fn set_with_trailing_lines_is_refused() {
        let mut t = toml::Table::new();
        let e =
            apply_set(&mut t, "payload.mass_kg=120\n[wind]\nvelocity_mps=[40,0,0]").unwrap_err();
        assert_eq!(e.key, "payload.mass_kg");
        assert!(e.reason.contains("one line"), "{e}");
        assert!(t.is_empty());
        // Inline tables and arrays are one value.
        apply_set(&mut t, "payload={ mass_kg = 3, v = [1, 2] }").unwrap();
        let top: Top = from_table(t).unwrap();
        assert_eq!(top.payload.v, vec![1.0, 2.0]);
    }

    #[test]
    fn out_of_range_numbers_are_not_strings() {
        let mut t = toml::Table::new();
        let e = apply_set(&mut t, "wind.velocity_mps=[1e400,0,0]").unwrap_err();
        assert_eq!(e.key, "wind.velocity_mps");
        assert!(e.reason.contains("not a valid TOML value"), "{e}");
        let e = apply_set(&mut t, "payload.mass_kg=1e400").unwrap_err();
        assert_eq!(e.key, "payload.mass_kg");
        // Bare words and paths stay strings.
        apply_set(&mut t, "flight.integrator=rk4").unwrap();
        apply_set(&mut t, "flight.canopy_table=./tables/2024-dgb.csv").unwrap();
        apply_set(&mut t, "payload.name=2024-dgb.csv").unwrap();
        assert_eq!(t["payload"]["name"].as_str(), Some("2024-dgb.csv"));
    }

    #[test]
    fn long_values_are_not_echoed_in_full() {
        let mut t = toml::Table::new();
        let long = "a".repeat(100_000);
        apply_set(&mut t, &format!("payload.mass_kg={long}")).unwrap();
        let e = from_table::<Top>(t).unwrap_err();
        assert_eq!(e.key, "payload.mass_kg");
        assert!(e.reason.len() < 300, "{} characters", e.reason.len());
        assert!(e.reason.contains("100000 characters"), "{e}");
    }
}
