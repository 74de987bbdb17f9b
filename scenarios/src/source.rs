//! Scenario text, its line map, command-line overrides, and located errors.

use std::collections::BTreeMap;
use std::fmt;

use toml::de::{DeTable, DeValue};

/// An error in a scenario, located: `file:line:column: field: message`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScenarioError {
    /// The file (as given on the command line) or embedded scenario name.
    pub file: String,
    /// 1-based line and column, when the field appears in the file.
    pub location: Option<(usize, usize)>,
    /// Dotted field path (`boundaries.1.angle`); empty for the whole file.
    pub field: String,
    /// Where the value came from when it was not the file (`--set ...`).
    pub origin: Option<String>,
    /// What is wrong and what was expected.
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some((line, col)) = self.location {
            write!(f, ":{line}:{col}")?;
        }
        write!(f, ": ")?;
        if !self.field.is_empty() {
            write!(f, "{}: ", self.field)?;
        }
        write!(f, "{}", self.message)?;
        if let Some(origin) = &self.origin {
            write!(f, " (set by {origin})")?;
        }
        Ok(())
    }
}

impl std::error::Error for ScenarioError {}

/// Scenario text with the position of every field in it.
#[derive(Debug, Clone)]
pub struct Source {
    /// File path or embedded name, for messages.
    pub file: String,
    /// The TOML text.
    pub text: String,
    spans: BTreeMap<String, usize>,
}

impl Source {
    /// Parses `text` far enough to know where every field is.
    pub fn new(file: impl Into<String>, text: impl Into<String>) -> Result<Self, ScenarioError> {
        let file = file.into();
        let text = text.into();
        let mut spans = BTreeMap::new();
        match DeTable::parse(&text) {
            Ok(root) => walk_table(root.get_ref(), "", &mut spans),
            Err(e) => {
                return Err(ScenarioError {
                    location: e.span().map(|s| line_col(&text, s.start)),
                    file,
                    field: String::new(),
                    origin: None,
                    message: format!("not valid TOML: {}", e.message().trim_end()),
                });
            }
        }
        Ok(Self { file, text, spans })
    }

    /// Line and column of the field at `path`, or of its nearest ancestor
    /// that appears in the file.
    pub fn locate(&self, path: &str) -> Option<(usize, usize)> {
        let mut p = path;
        loop {
            if let Some(offset) = self.spans.get(p) {
                return Some(line_col(&self.text, *offset));
            }
            match p.rfind('.') {
                Some(dot) => p = &p[..dot],
                None => return None,
            }
        }
    }

    /// Whether `path` itself appears in the file.
    pub fn has(&self, path: &str) -> bool {
        self.spans.contains_key(path)
    }

    /// A located error about `field`.
    pub fn error(
        &self,
        field: &str,
        message: impl Into<String>,
        overrides: &[Override],
    ) -> ScenarioError {
        let by = overrides.iter().rev().find(|o| {
            // the override set this field, a table above it, or a part of it
            field == o.path
                || field.starts_with(&format!("{}.", o.path))
                || (!field.is_empty() && o.path.starts_with(&format!("{field}.")))
        });
        ScenarioError {
            file: self.file.clone(),
            location: match by {
                Some(o) => o.location,
                None => self.locate(field),
            },
            origin: by.map(|o| o.origin.clone()),
            field: field.to_string(),
            message: message.into(),
        }
    }

    /// A located error about a field of the file itself (no override).
    pub fn error_at(&self, field: &str, message: impl Into<String>) -> ScenarioError {
        self.error(field, message, &[])
    }
}

fn walk_table(table: &DeTable<'_>, prefix: &str, spans: &mut BTreeMap<String, usize>) {
    for (key, value) in table.iter() {
        let path = join(prefix, key.get_ref());
        spans.insert(path.clone(), key.span().start);
        walk_value(value.get_ref(), &path, spans);
    }
}

fn walk_value(value: &DeValue<'_>, path: &str, spans: &mut BTreeMap<String, usize>) {
    match value {
        DeValue::Table(t) => walk_table(t, path, spans),
        DeValue::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                let p = format!("{path}.{i}");
                spans.insert(p.clone(), item.span().start);
                walk_value(item.get_ref(), &p, spans);
            }
        }
        _ => {}
    }
}

fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

/// 1-based line and column of a byte offset.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before.rfind('\n').map_or(before.chars().count(), |nl| {
        before[nl + 1..].chars().count()
    }) + 1;
    (line, col)
}

/// One `--set PATH=VALUE` from the command line.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// Where it came from, for messages (`--set run.measure=5`).
    pub origin: String,
    /// Dotted path, array elements by index (`boundaries.1.height`).
    pub path: String,
    /// The value, parsed as TOML.
    pub value: toml::Value,
    /// Where the value is written in the file, when it comes from the file
    /// itself (a `[sweep]` entry).
    pub location: Option<(usize, usize)>,
}

impl Override {
    /// Parses `PATH=VALUE`. The value is TOML (`0.5`, `true`, `"text"`,
    /// `[1, 2]`); a bare word such as `GaussianTetris` is taken as a string.
    pub fn parse(arg: &str) -> Result<Self, String> {
        let Some((path, raw)) = arg.split_once('=') else {
            return Err(format!(
                "--set {arg}: expected PATH=VALUE, for example run.measure=50000"
            ));
        };
        let path = path.trim();
        if path.is_empty() {
            return Err(format!("--set {arg}: the path `{path}` has an empty part"));
        }
        let raw = raw.trim();
        let value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
            Ok(mut t) => t.remove("v"),
            Err(_) => None,
        };
        let value = match value {
            Some(v) => v,
            None if is_bare_word(raw) => toml::Value::String(raw.to_string()),
            None => {
                return Err(format!(
                    "--set {arg}: `{raw}` is not a TOML value (numbers as 0.5, strings as '\"text\"', lists as [1, 2])"
                ));
            }
        };
        if let Err(m) = split_path(path) {
            return Err(format!("--set {arg}: {m}"));
        }
        Ok(Self {
            origin: format!("--set {arg}"),
            path: path.to_string(),
            value,
            location: None,
        })
    }

    /// An override from a dedicated option (`--replicas 5`).
    pub fn from_option(origin: impl Into<String>, path: &str, value: toml::Value) -> Self {
        Self {
            origin: origin.into(),
            path: path.to_string(),
            value,
            location: None,
        }
    }

    /// `PATH=VALUE` with the value in TOML, as `Override::parse` reads it:
    /// on one line, a table inline (`{ type = "Kick" }`), so that a run's
    /// record of its overrides can be read back (`discflow plot`, resume).
    pub fn to_arg(&self) -> String {
        format!("{}={}", self.path, self.value)
    }

    /// Writes the value into `doc`, creating missing tables on the way.
    pub fn apply(&self, doc: &mut toml::Table) -> Result<(), String> {
        set_path(doc, &self.path, self.value.clone()).map_err(|m| format!("{}: {m}", self.origin))
    }
}

fn is_bare_word(s: &str) -> bool {
    let mut chars = s.chars();
    chars.next().is_some_and(|c| c.is_ascii_alphabetic())
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

/// Sets `path` (dotted; numbers index arrays) in `doc` to `value`. An
/// index one past the end of a list appends to it.
pub fn set_path(doc: &mut toml::Table, path: &str, value: toml::Value) -> Result<(), String> {
    let parts = split_path(path)?;
    let parts: Vec<&str> = parts.iter().map(String::as_str).collect();
    let mut node = TableOrValue::Table(doc);
    for (k, part) in parts.iter().enumerate() {
        let last = k + 1 == parts.len();
        let here = parts[..k].join(".");
        node = match node {
            TableOrValue::Table(t) => {
                if last {
                    t.insert(part.to_string(), value);
                    return Ok(());
                }
                let next = t
                    .entry(part.to_string())
                    .or_insert_with(|| missing(parts[k + 1]));
                TableOrValue::Value(next)
            }
            TableOrValue::Value(v) => match v {
                toml::Value::Table(t) => {
                    if last {
                        t.insert(part.to_string(), value);
                        return Ok(());
                    }
                    let next = t
                        .entry(part.to_string())
                        .or_insert_with(|| missing(parts[k + 1]));
                    TableOrValue::Value(next)
                }
                toml::Value::Array(items) => {
                    let len = items.len();
                    let Ok(i) = part.parse::<usize>() else {
                        return Err(format!(
                            "`{here}` is a list: expected an index 0..{len}, got `{part}`"
                        ));
                    };
                    if last && i == len {
                        // one past the end appends: `boundaries.2` adds a third boundary
                        items.push(value);
                        return Ok(());
                    }
                    let Some(item) = items.get_mut(i) else {
                        return Err(format!(
                            "`{here}` has {len} entries: index {i} is out of range"
                        ));
                    };
                    if last {
                        *item = value;
                        return Ok(());
                    }
                    TableOrValue::Value(item)
                }
                other => {
                    let kind = other.type_str();
                    let article = if kind.starts_with(['a', 'e', 'i', 'o', 'u']) {
                        "an"
                    } else {
                        "a"
                    };
                    return Err(format!("`{here}` is {article} {kind}, not a table or list"));
                }
            },
        };
    }
    Ok(())
}

/// A container created on the way to a path that does not exist yet: a
/// list when the next key is an index (`observers.0` with no
/// `[[observers]]` starts the list), else a table.
fn missing(next: &str) -> toml::Value {
    if next.parse::<usize>().is_ok() {
        toml::Value::Array(Vec::new())
    } else {
        toml::Value::Table(toml::Table::new())
    }
}

/// Splits a dotted path into keys; a key in double quotes may contain dots
/// (`sweep."model.proposal.alpha"`).
pub fn split_path(path: &str) -> Result<Vec<String>, String> {
    let mut parts = Vec::new();
    let mut current = String::new();
    let mut quoted = false;
    for c in path.chars() {
        match c {
            '"' => quoted = !quoted,
            '.' if !quoted => parts.push(std::mem::take(&mut current)),
            c => current.push(c),
        }
    }
    if quoted {
        return Err(format!("the path `{path}` has an unclosed quote"));
    }
    parts.push(current);
    let parts: Vec<String> = parts.into_iter().map(|p| p.trim().to_string()).collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(format!("the path `{path}` has an empty part"));
    }
    Ok(parts)
}

/// The value at a dotted path.
pub fn get_path(doc: &toml::Table, path: &str) -> Option<toml::Value> {
    let parts = split_path(path).ok()?;
    let mut node = doc.get(&parts[0])?;
    for part in &parts[1..] {
        node = match node {
            toml::Value::Table(t) => t.get(part.as_str())?,
            toml::Value::Array(a) => a.get(part.parse::<usize>().ok()?)?,
            _ => return None,
        };
    }
    Some(node.clone())
}

/// Orders dotted paths part by part, list indices as numbers:
/// `boundaries.9` before `boundaries.10`.
pub fn compare_paths(a: &str, b: &str) -> std::cmp::Ordering {
    let parts = |p: &str| split_path(p).unwrap_or_else(|_| vec![p.to_string()]);
    let (a, b) = (parts(a), parts(b));
    for (x, y) in a.iter().zip(&b) {
        let order = match (x.parse::<u64>(), y.parse::<u64>()) {
            (Ok(i), Ok(j)) => i.cmp(&j),
            _ => x.cmp(y),
        };
        if order.is_ne() {
            return order;
        }
    }
    a.len().cmp(&b.len())
}

/// Removes the entry at `path` (an array element or a table key).
pub fn remove_path(doc: &mut toml::Table, path: &str) -> Result<(), String> {
    let parts = split_path(path)?;
    let (last, parents) = parts.split_last().ok_or("empty path")?;
    let mut node: &mut toml::Value = doc
        .get_mut(&parts[0])
        .ok_or_else(|| format!("there is no `{}`", parts[0]))?;
    if parents.is_empty() {
        doc.remove(last);
        return Ok(());
    }
    for (k, part) in parents.iter().enumerate().skip(1) {
        let here = parts[..k].join(".");
        node = match node {
            toml::Value::Table(t) => t
                .get_mut(part.as_str())
                .ok_or_else(|| format!("`{here}` has no `{part}`"))?,
            toml::Value::Array(a) => {
                let i: usize = part
                    .parse()
                    .map_err(|_| format!("`{here}` is a list: expected an index, got `{part}`"))?;
                let len = a.len();
                a.get_mut(i).ok_or_else(|| {
                    format!("`{here}` has {len} entries: index {i} is out of range")
                })?
            }
            _ => return Err(format!("`{here}` is not a table or list")),
        };
    }
    let here = parents.join(".");
    match node {
        toml::Value::Table(t) => t
            .remove(last.as_str())
            .map(|_| ())
            .ok_or_else(|| format!("`{here}` has no `{last}`")),
        toml::Value::Array(a) => {
            let i: usize = last
                .parse()
                .map_err(|_| format!("`{here}` is a list: expected an index, got `{last}`"))?;
            if i < a.len() {
                a.remove(i);
                Ok(())
            } else {
                Err(format!(
                    "`{here}` has {} entries: index {i} is out of range",
                    a.len()
                ))
            }
        }
        _ => Err(format!("`{here}` is not a table or list")),
    }
}

enum TableOrValue<'a> {
    Table(&'a mut toml::Table),
    Value(&'a mut toml::Value),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locates_fields_and_array_elements() {
        let s = Source::new(
            "t.toml",
            "name = \"x\"\n\n[[boundaries]]\ntype = \"Hopper\"\nheight = 83.0\n\n[[boundaries]]\nheight = 1\n",
        )
        .unwrap();
        assert_eq!(s.locate("name"), Some((1, 1)));
        assert_eq!(s.locate("boundaries.0.height"), Some((5, 1)));
        assert_eq!(s.locate("boundaries.1.height"), Some((8, 1)));
        assert_eq!(s.locate("boundaries.1.missing"), s.locate("boundaries.1"));
    }

    #[test]
    fn overrides_parse_and_apply() {
        let mut doc: toml::Table =
            toml::from_str("[run]\nmeasure = 10\n[[b]]\nh = 1.0\n[[b]]\nh = 2.0\n").unwrap();
        Override::parse("run.measure=50000")
            .unwrap()
            .apply(&mut doc)
            .unwrap();
        Override::parse("b.1.h = 12.5")
            .unwrap()
            .apply(&mut doc)
            .unwrap();
        Override::parse("model.proposal.type=UniformSquare")
            .unwrap()
            .apply(&mut doc)
            .unwrap();
        assert_eq!(doc["run"]["measure"].as_integer(), Some(50000));
        assert_eq!(doc["b"][1]["h"].as_float(), Some(12.5));
        assert_eq!(
            doc["model"]["proposal"]["type"].as_str(),
            Some("UniformSquare")
        );
        assert_eq!(
            Override::parse("b.5.h=1")
                .unwrap()
                .apply(&mut doc)
                .unwrap_err(),
            "--set b.5.h=1: `b` has 2 entries: index 5 is out of range"
        );
        assert_eq!(
            Override::parse("run.measure.x=1")
                .unwrap()
                .apply(&mut doc)
                .unwrap_err(),
            "--set run.measure.x=1: `run.measure` is an integer, not a table or list"
        );
        Override::parse(r#"sweep."m.alpha"=[1, 2]"#)
            .unwrap()
            .apply(&mut doc)
            .unwrap();
        assert_eq!(doc["sweep"]["m.alpha"].as_array().map(|a| a.len()), Some(2));
        remove_path(&mut doc, "b.0").unwrap();
        assert_eq!(doc["b"].as_array().unwrap().len(), 1);
        assert_eq!(
            remove_path(&mut doc, "b.3").unwrap_err(),
            "`b` has 1 entries: index 3 is out of range"
        );
        assert_eq!(Override::parse("x=1").unwrap().to_arg(), "x=1");
        assert_eq!(
            Override::parse("run.name=\"a b\"").unwrap().to_arg(),
            "run.name=\"a b\""
        );
        assert!(Override::parse("run.measure").is_err());
        assert!(Override::parse("run.measure=[1,").is_err());
    }

    #[test]
    fn every_override_reads_back_from_its_argument() {
        for arg in [
            "x=1",
            "run.measure=0.5",
            "run.name=\"a b\"",
            "sweep.\"boundaries.1.height\"=[9.0, 13.5]",
            "observers.0={type = \"EgressIntervals\"}",
            "observers.1={type = \"HitStatistics\", every = 10}",
            "companions=[{name = \"cut\", copy = {\"boundaries.0.cut\" = \"boundaries.1.height\"}}]",
        ] {
            let o = Override::parse(arg).unwrap();
            let back = o.to_arg();
            assert!(!back.contains('\n'), "{arg} -> {back}");
            let again = Override::parse(&back).unwrap_or_else(|e| panic!("{arg} -> {back}: {e}"));
            assert_eq!(
                (again.path, again.value),
                (o.path, o.value),
                "{arg} -> {back}"
            );
        }
    }
}
