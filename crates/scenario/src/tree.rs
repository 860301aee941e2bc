//! A small owned YAML tree with source positions, built once from `saphyr`'s `MarkedYaml`,
//! plus typed getters whose errors name the file, line, column and object. Owning the tree
//! lets command-line overrides (`--sweep controller.stiffness_scale=0.5`) replace values
//! before the scenario is read.
use crate::error::ScenarioError;
pub use crate::origin::Origin;
use saphyr::{LoadableYamlNode, MarkedYaml, Scalar, YamlData};
use std::path::Path;

/// A YAML value.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// `null`, `~` or an empty value.
    Null,
    /// `true` / `false`.
    Bool(bool),
    /// An integer.
    Int(i64),
    /// A floating-point number.
    Float(f64),
    /// A string (plain or quoted).
    Str(String),
    /// A sequence.
    Seq(Vec<Node>),
    /// Entries in file order: key, the key's origin, value.
    Map(Vec<(String, Origin, Node)>),
}

/// A YAML value and where it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    /// The value.
    pub value: Value,
    /// Its position in the file, or the command-line override that set it.
    pub origin: Origin,
}

fn origin_of(m: &saphyr::Marker) -> Origin {
    Origin::File {
        line: m.line(),
        column: m.col() + 1,
    }
}

fn convert(n: &MarkedYaml) -> Node {
    let origin = origin_of(&n.span.start);
    let value = match &n.data {
        YamlData::Tagged(_, inner) => return convert(inner),
        YamlData::Value(s) => match s {
            Scalar::Null => Value::Null,
            Scalar::Boolean(b) => Value::Bool(*b),
            Scalar::Integer(i) => Value::Int(*i),
            Scalar::FloatingPoint(f) => Value::Float(f.into_inner()),
            Scalar::String(s) => Value::Str(s.to_string()),
        },
        YamlData::Sequence(items) => Value::Seq(items.iter().map(convert).collect()),
        YamlData::Mapping(m) => Value::Map(
            m.iter()
                .map(|(k, v)| {
                    let key = match &k.data {
                        YamlData::Value(Scalar::String(s)) => s.to_string(),
                        YamlData::Value(Scalar::Integer(i)) => i.to_string(),
                        YamlData::Value(Scalar::FloatingPoint(f)) => f.into_inner().to_string(),
                        YamlData::Value(Scalar::Boolean(b)) => b.to_string(),
                        _ => String::from("?"),
                    };
                    (key, origin_of(&k.span.start), convert(v))
                })
                .collect(),
        ),
        YamlData::Representation(s, _, _) => Value::Str(s.to_string()),
        _ => Value::Null,
    };
    Node { value, origin }
}

/// Parses a YAML text into its first document (an empty file gives `Null`).
pub fn parse(source: &str, file: &Path) -> Result<Node, ScenarioError> {
    match MarkedYaml::load_from_str(source) {
        Ok(docs) => Ok(docs.first().map(convert).unwrap_or(Node {
            value: Value::Null,
            origin: Origin::File { line: 1, column: 1 },
        })),
        Err(e) => Err(ScenarioError::at(
            file,
            &origin_of(e.marker()),
            "",
            format!("not a valid YAML file: {}", e.info()),
        )),
    }
}

/// Parses one command-line value as a YAML scalar or flow collection (`0.5`, `[1, 2]`).
pub fn parse_value(text: &str, origin: &str) -> Result<Node, String> {
    let docs = MarkedYaml::load_from_str(text).map_err(|e| format!("{origin}: {}", e.info()))?;
    let mut n = docs.first().map(convert).unwrap_or(Node {
        value: Value::Null,
        origin: Origin::Override(origin.into()),
    });
    set_origin(&mut n, origin);
    Ok(n)
}

fn set_origin(n: &mut Node, origin: &str) {
    n.origin = Origin::Override(origin.into());
    match &mut n.value {
        Value::Seq(items) => items.iter_mut().for_each(|c| set_origin(c, origin)),
        Value::Map(entries) => entries.iter_mut().for_each(|(_, o, c)| {
            *o = Origin::Override(origin.into());
            set_origin(c, origin)
        }),
        _ => {}
    }
}

impl Node {
    /// Sets the value at a dotted path (`controller.stiffness_scale`), creating mappings as
    /// needed; fails when an intermediate value is not a mapping.
    pub fn set_path(&mut self, path: &str, value: Node) -> Result<(), String> {
        let mut cur = self;
        let parts: Vec<&str> = path.split('.').collect();
        for (i, part) in parts.iter().enumerate() {
            if matches!(cur.value, Value::Null) {
                cur.value = Value::Map(Vec::new());
            }
            let Value::Map(entries) = &mut cur.value else {
                return Err(format!(
                    "cannot set `{path}`: `{}` is not a mapping",
                    parts[..i].join(".")
                ));
            };
            let pos = match entries.iter().position(|(k, _, _)| k == part) {
                Some(p) => p,
                None => {
                    entries.push((
                        part.to_string(),
                        value.origin.clone(),
                        Node {
                            value: Value::Null,
                            origin: value.origin.clone(),
                        },
                    ));
                    entries.len() - 1
                }
            };
            if i + 1 == parts.len() {
                entries[pos].2 = value;
                return Ok(());
            }
            cur = &mut entries[pos].2;
        }
        Ok(())
    }

    /// `true` for a `null` value.
    pub fn is_null(&self) -> bool {
        matches!(self.value, Value::Null)
    }

    /// A mapping's entries (`None` for any other value).
    pub fn entries(&self) -> Option<&[(String, Origin, Node)]> {
        match &self.value {
            Value::Map(e) => Some(e),
            _ => None,
        }
    }

    /// Value of `key` (a `null` value counts as absent).
    pub fn get(&self, key: &str) -> Option<&Node> {
        self.entries()?
            .iter()
            .find(|(k, _, _)| k == key)
            .map(|(_, _, v)| v)
            .filter(|v| !v.is_null())
    }

    /// The value in words for error messages (`the string 'x'`, `a list`, …).
    pub fn describe(&self) -> String {
        match &self.value {
            Value::Null => "nothing (null)".into(),
            Value::Bool(b) => format!("the boolean {b}"),
            Value::Int(i) => format!("the integer {i}"),
            Value::Float(f) => format!("the number {f}"),
            Value::Str(s) => format!("the string '{s}'"),
            Value::Seq(_) => "a list".into(),
            Value::Map(_) => "a mapping".into(),
        }
    }

    /// The number a scalar stands for (integers, floats and numeric strings).
    pub fn as_number(&self) -> Option<f64> {
        match &self.value {
            Value::Int(i) => Some(*i as f64),
            Value::Float(f) => Some(*f),
            Value::Str(s) => s.trim().parse::<f64>().ok(),
            _ => None,
        }
    }
}

/// Levenshtein distance (for "did you mean").
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.to_lowercase().chars().collect();
    let b: Vec<char> = b.to_lowercase().chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for i in 1..=a.len() {
        let mut cur = vec![i; b.len() + 1];
        for j in 1..=b.len() {
            let sub = prev[j - 1] + usize::from(a[i - 1] != b[j - 1]);
            cur[j] = sub.min(prev[j] + 1).min(cur[j - 1] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// The candidate nearest to `name`, if reasonably near.
pub fn nearest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    candidates
        .into_iter()
        .map(|c| (edit_distance(name, c), c))
        .min_by_key(|(d, _)| *d)
        .filter(|(d, c)| *d <= (c.len().max(name.len()) / 2).max(2))
        .map(|(_, c)| c)
}

/// The reading context of one object of the scenario (for error messages).
#[derive(Clone, Copy)]
pub struct Ctx<'f> {
    /// The scenario file.
    pub file: &'f Path,
    /// The object being read (`controller`, `disturbances[1]`, …).
    pub object: &'f str,
}

impl<'f> Ctx<'f> {
    /// The same file, another object.
    pub fn with<'g>(&self, object: &'g str) -> Ctx<'g>
    where
        'f: 'g,
    {
        Ctx {
            file: self.file,
            object,
        }
    }

    /// An error about this object at the position of `n`.
    pub fn err(&self, n: &Node, message: impl Into<String>) -> ScenarioError {
        ScenarioError::at(self.file, &n.origin, self.object, message)
    }

    /// An error about this object at `origin`.
    pub fn err_at(&self, origin: &Origin, message: impl Into<String>) -> ScenarioError {
        ScenarioError::at(self.file, origin, self.object, message)
    }

    /// A mapping whose keys must all be in `allowed`.
    pub fn map<'n>(
        &self,
        n: &'n Node,
        what: &str,
        allowed: &[&str],
    ) -> Result<&'n [(String, Origin, Node)], ScenarioError> {
        let entries = n.entries().ok_or_else(|| {
            self.err(
                n,
                format!("`{what}` must be a mapping, got {}", n.describe()),
            )
        })?;
        for (k, o, _) in entries {
            if !allowed.contains(&k.as_str()) {
                let hint = nearest(k, allowed.iter().copied())
                    .map(|s| format!(" (did you mean `{s}`?)"))
                    .unwrap_or_default();
                return Err(self.err_at(
                    o,
                    format!(
                        "unknown key `{k}` in `{what}`{hint}; valid keys: {}",
                        allowed.join(", ")
                    ),
                ));
            }
        }
        Ok(entries)
    }

    /// The value of `key` in the mapping `map` (the object `what`); an error when missing.
    pub fn require<'n>(
        &self,
        map: &'n Node,
        key: &str,
        what: &str,
    ) -> Result<&'n Node, ScenarioError> {
        map.get(key)
            .ok_or_else(|| self.err(map, format!("`{what}` is missing the required key `{key}`")))
    }

    /// A finite number (integers and numeric strings included).
    pub fn f64(&self, n: &Node, what: &str) -> Result<f64, ScenarioError> {
        match n.as_number() {
            Some(x) if x.is_finite() => Ok(x),
            Some(x) => Err(self.err(n, format!("`{what}` must be a finite number, got {x}"))),
            None => Err(self.err(
                n,
                format!("`{what}` must be a number, got {}", n.describe()),
            )),
        }
    }

    /// The number at `key` of `map`, or `default` when absent.
    pub fn f64_or(&self, map: &Node, key: &str, default: f64) -> Result<f64, ScenarioError> {
        map.get(key).map_or(Ok(default), |n| self.f64(n, key))
    }

    /// The number at `key` of `map`, if present.
    pub fn opt_f64(&self, map: &Node, key: &str) -> Result<Option<f64>, ScenarioError> {
        map.get(key).map(|n| self.f64(n, key)).transpose()
    }

    /// A non-negative number.
    pub fn nonneg(&self, n: &Node, what: &str) -> Result<f64, ScenarioError> {
        let x = self.f64(n, what)?;
        if x < 0.0 {
            return Err(self.err(n, format!("`{what}` must not be negative, got {x}")));
        }
        Ok(x)
    }

    /// A positive number.
    pub fn positive(&self, n: &Node, what: &str) -> Result<f64, ScenarioError> {
        let x = self.f64(n, what)?;
        if x <= 0.0 {
            return Err(self.err(n, format!("`{what}` must be positive, got {x}")));
        }
        Ok(x)
    }

    /// A non-negative integer.
    pub fn usize(&self, n: &Node, what: &str) -> Result<usize, ScenarioError> {
        match &n.value {
            Value::Int(i) if *i >= 0 => Ok(*i as usize),
            _ => Err(self.err(
                n,
                format!(
                    "`{what}` must be a non-negative integer, got {}",
                    n.describe()
                ),
            )),
        }
    }

    /// A boolean (`true`/`false`, or the strings `yes`/`on`/`true`, `no`/`off`/`false`).
    pub fn bool(&self, n: &Node, what: &str) -> Result<bool, ScenarioError> {
        match &n.value {
            Value::Bool(b) => Ok(*b),
            Value::Str(s) if matches!(s.as_str(), "yes" | "on" | "true") => Ok(true),
            Value::Str(s) if matches!(s.as_str(), "no" | "off" | "false") => Ok(false),
            _ => Err(self.err(
                n,
                format!("`{what}` must be a boolean, got {}", n.describe()),
            )),
        }
    }

    /// The boolean at `key` of `map`, or `default` when absent.
    pub fn bool_or(&self, map: &Node, key: &str, default: bool) -> Result<bool, ScenarioError> {
        map.get(key).map_or(Ok(default), |n| self.bool(n, key))
    }

    /// A string.
    pub fn str<'n>(&self, n: &'n Node, what: &str) -> Result<&'n str, ScenarioError> {
        match &n.value {
            Value::Str(s) => Ok(s),
            _ => Err(self.err(
                n,
                format!("`{what}` must be a string, got {}", n.describe()),
            )),
        }
    }

    /// One of a fixed set of words.
    pub fn choice<'c>(
        &self,
        n: &Node,
        what: &str,
        choices: &[&'c str],
    ) -> Result<&'c str, ScenarioError> {
        let s = self.str(n, what)?;
        choices.iter().find(|c| **c == s).copied().ok_or_else(|| {
            let hint = nearest(s, choices.iter().copied())
                .map(|c| format!(" (did you mean `{c}`?)"))
                .unwrap_or_default();
            self.err(
                n,
                format!(
                    "`{what}` is '{s}'{hint}; valid values: {}",
                    choices.join(", ")
                ),
            )
        })
    }

    /// A list.
    pub fn seq<'n>(&self, n: &'n Node, what: &str) -> Result<&'n [Node], ScenarioError> {
        match &n.value {
            Value::Seq(items) => Ok(items),
            _ => Err(self.err(n, format!("`{what}` must be a list, got {}", n.describe()))),
        }
    }

    /// `[a, b, ...]` of exactly `len` numbers.
    pub fn numbers(&self, n: &Node, what: &str, len: usize) -> Result<Vec<f64>, ScenarioError> {
        let items = self.seq(n, what)?;
        if items.len() != len {
            return Err(self.err(
                n,
                format!("`{what}` must have {len} numbers, got {}", items.len()),
            ));
        }
        items
            .iter()
            .enumerate()
            .map(|(k, c)| self.f64(c, &format!("{what}[{k}]")))
            .collect()
    }

    /// `[x, y, z]` or `{x, y, z}`.
    pub fn vec3(&self, n: &Node, what: &str) -> Result<nalgebra::Vector3<f64>, ScenarioError> {
        if n.entries().is_some() {
            self.map(n, what, &["x", "y", "z"])?;
            let mut v = [0.0; 3];
            for (k, key) in ["x", "y", "z"].iter().enumerate() {
                v[k] = self.f64(self.require(n, key, what)?, &format!("{what}.{key}"))?;
            }
            return Ok(nalgebra::Vector3::new(v[0], v[1], v[2]));
        }
        let v = self.numbers(n, what, 3)?;
        Ok(nalgebra::Vector3::new(v[0], v[1], v[2]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_overrides_and_suggestions() {
        let mut n = parse("a: 1\nb:\n  c: [1, 2]\n", Path::new("t.yaml")).unwrap();
        assert_eq!(
            n.get("b").unwrap().get("c").unwrap().origin,
            Origin::File { line: 3, column: 6 }
        );
        n.set_path("b.c", parse_value("0.5", "b.c=0.5").unwrap())
            .unwrap();
        n.set_path("d.e", parse_value("[1, 2]", "d.e=[1, 2]").unwrap())
            .unwrap();
        assert_eq!(n.get("b").unwrap().get("c").unwrap().as_number(), Some(0.5));
        assert!(matches!(
            n.get("d").unwrap().get("e").unwrap().value,
            Value::Seq(_)
        ));
        assert!(n
            .set_path("a.x", parse_value("1", "a.x=1").unwrap())
            .is_err());
        assert_eq!(edit_distance("durration", "duration"), 1);
        assert_eq!(nearest("lnik7", ["link1", "link7"]), Some("link7"));
        assert_eq!(nearest("zzzzzz", ["link1", "link7"]), None);
    }
}
