//! Span-aware access to a `saphyr` [`MarkedYaml`] tree: typed getters whose errors name the
//! file, line, column and object.
use crate::{AdfError, SourceLoc, Warning};
use ambf_spatial::{rpy_to_matrix, Mat3, Se3, Vec3};
use saphyr::{LoadableYamlNode, MarkedYaml, Marker, Scalar, YamlData};
use std::path::Path;

pub(crate) type Node<'a> = MarkedYaml<'a>;

/// Parses `source` into its first YAML document.
pub(crate) fn parse<'a>(source: &'a str, file: &Path) -> Result<Option<Node<'a>>, AdfError> {
    match Node::load_from_str(source) {
        Ok(docs) => Ok(docs.into_iter().next()),
        Err(e) => Err(AdfError {
            loc: loc_of(file, e.marker()),
            object: String::new(),
            message: format!("not a valid YAML file: {}", e.info()),
        }),
    }
}

pub(crate) fn loc_of(file: &Path, m: &Marker) -> SourceLoc {
    SourceLoc {
        file: file.to_path_buf(),
        line: m.line(),
        column: m.col() + 1,
    }
}

/// Strips (non-core) tags.
fn untag<'n, 'a>(mut n: &'n Node<'a>) -> &'n Node<'a> {
    while let YamlData::Tagged(_, inner) = &n.data {
        n = inner;
    }
    n
}

pub(crate) fn is_null(n: &Node) -> bool {
    matches!(untag(n).data, YamlData::Value(Scalar::Null))
}

/// The context of one object (a body, a joint or the file) for error messages.
#[derive(Clone, Copy)]
pub(crate) struct Ctx<'f> {
    pub file: &'f Path,
    pub object: &'f str,
}

impl<'f> Ctx<'f> {
    pub fn loc(&self, n: &Node) -> SourceLoc {
        loc_of(self.file, &n.span.start)
    }
    pub fn err_at(&self, loc: SourceLoc, message: impl Into<String>) -> AdfError {
        AdfError {
            loc,
            object: self.object.to_string(),
            message: message.into(),
        }
    }
    pub fn err(&self, n: &Node, message: impl Into<String>) -> AdfError {
        self.err_at(self.loc(n), message)
    }
    pub fn warn(&self, n: &Node, message: impl Into<String>) -> Warning {
        Warning {
            loc: self.loc(n),
            object: self.object.to_string(),
            message: message.into(),
        }
    }

    /// The value of `key` in mapping `map`, with its key node; a `null` value counts as absent.
    pub fn entry<'n, 'a>(
        &self,
        map: &'n Node<'a>,
        key: &str,
    ) -> Option<(&'n Node<'a>, &'n Node<'a>)> {
        let m = untag(map).data.as_mapping()?;
        m.iter()
            .find(|(k, _)| untag(k).data.as_str() == Some(key))
            .filter(|(_, v)| !is_null(v))
    }

    pub fn get<'n, 'a>(&self, map: &'n Node<'a>, key: &str) -> Option<&'n Node<'a>> {
        self.entry(map, key).map(|(_, v)| v)
    }

    /// A required key: the error points at `map` (use the object's own line for `at`).
    pub fn require<'n, 'a>(
        &self,
        map: &'n Node<'a>,
        key: &str,
        at: &SourceLoc,
    ) -> Result<&'n Node<'a>, AdfError> {
        self.get(map, key)
            .ok_or_else(|| self.err_at(at.clone(), format!("missing required key `{key}`")))
    }

    /// A finite number (integers, floats and numeric strings, as yaml-cpp's `as<double>`).
    pub fn f64_of(&self, n: &Node, what: &str) -> Result<f64, AdfError> {
        let v = match &untag(n).data {
            YamlData::Value(Scalar::Integer(i)) => Some(*i as f64),
            YamlData::Value(Scalar::FloatingPoint(f)) => Some(f.into_inner()),
            YamlData::Value(Scalar::String(s)) => {
                let t = s.trim();
                saphyr::parse_core_schema_fp(t).or_else(|| t.parse::<i64>().ok().map(|i| i as f64))
            }
            _ => None,
        };
        match v {
            Some(x) if x.is_finite() => Ok(x),
            Some(x) => Err(self.err(n, format!("`{what}` must be a finite number, got {x}"))),
            None => Err(self.err(n, format!("`{what}` must be a number, got {}", describe(n)))),
        }
    }

    /// Optional number with a default.
    pub fn f64_or(&self, map: &Node, key: &str, default: f64) -> Result<f64, AdfError> {
        match self.get(map, key) {
            Some(n) => self.f64_of(n, key),
            None => Ok(default),
        }
    }

    pub fn opt_f64(&self, map: &Node, key: &str) -> Result<Option<f64>, AdfError> {
        self.get(map, key).map(|n| self.f64_of(n, key)).transpose()
    }

    /// `n` itself if it is a mapping, else an error naming `what`.
    pub fn mapping_of<'n, 'a>(
        &self,
        n: &'n Node<'a>,
        what: &str,
    ) -> Result<&'n Node<'a>, AdfError> {
        if untag(n).data.is_mapping() {
            Ok(untag(n))
        } else {
            Err(self.err(
                n,
                format!("`{what}` must be a mapping, got {}", describe(n)),
            ))
        }
    }

    /// `{x, y, z}`, all three required.
    pub fn vec3_of(&self, n: &Node, what: &str) -> Result<Vec3, AdfError> {
        self.triple(n, what, ["x", "y", "z"])
    }

    /// Three named numbers of a mapping, all required.
    pub fn triple(&self, n: &Node, what: &str, keys: [&str; 3]) -> Result<Vec3, AdfError> {
        let m = self.mapping_of(n, what)?;
        let mut out = [0.0; 3];
        for (o, k) in out.iter_mut().zip(keys) {
            let v = self
                .get(m, k)
                .ok_or_else(|| self.err(n, format!("`{what}` is missing its `{k}` component")))?;
            *o = self.f64_of(v, &format!("{what}.{k}"))?;
        }
        Ok(Vec3::new(out[0], out[1], out[2]))
    }

    /// `{r, p, y}` → `afMatrix3d::setRPY`.
    pub fn rpy_of(&self, n: &Node, what: &str) -> Result<Mat3, AdfError> {
        let v = self.triple(n, what, ["r", "p", "y"])?;
        Ok(rpy_to_matrix(v.x, v.y, v.z))
    }

    /// `{position {x,y,z}, orientation {r,p,y}}`; a missing part is zero / identity.
    pub fn pose_of(&self, n: &Node, what: &str) -> Result<Se3, AdfError> {
        let m = self.mapping_of(n, what)?;
        let mut t = Se3::identity();
        if let Some(p) = self.get(m, "position") {
            t.trans = self.vec3_of(p, &format!("{what}.position"))?;
        }
        if let Some(o) = self.get(m, "orientation") {
            t.rot = self.rpy_of(o, &format!("{what}.orientation"))?;
        }
        Ok(t)
    }

    /// A boolean (`true/false`, and yaml-cpp's `yes/no/on/off`, `y/n`).
    pub fn bool_of(&self, n: &Node, what: &str) -> Result<bool, AdfError> {
        match &untag(n).data {
            YamlData::Value(Scalar::Boolean(b)) => Ok(*b),
            YamlData::Value(Scalar::String(s)) => match s.as_ref() {
                "y" | "Y" | "yes" | "Yes" | "YES" | "on" | "On" | "ON" | "true" => Ok(true),
                "n" | "N" | "no" | "No" | "NO" | "off" | "Off" | "OFF" | "false" => Ok(false),
                _ => Err(self.err(n, format!("`{what}` must be a boolean, got '{s}'"))),
            },
            _ => Err(self.err(
                n,
                format!("`{what}` must be a boolean, got {}", describe(n)),
            )),
        }
    }

    pub fn bool_or(&self, map: &Node, key: &str, default: bool) -> Result<bool, AdfError> {
        match self.get(map, key) {
            Some(n) => self.bool_of(n, key),
            None => Ok(default),
        }
    }

    /// A string scalar (numbers and booleans are rendered, as yaml-cpp's `as<std::string>`).
    pub fn str_of(&self, n: &Node, what: &str) -> Result<String, AdfError> {
        scalar_string(n)
            .ok_or_else(|| self.err(n, format!("`{what}` must be a string, got {}", describe(n))))
    }

    pub fn opt_str(&self, map: &Node, key: &str) -> Result<Option<String>, AdfError> {
        self.get(map, key).map(|n| self.str_of(n, key)).transpose()
    }
}

pub(crate) fn scalar_string(n: &Node) -> Option<String> {
    match &untag(n).data {
        YamlData::Value(Scalar::String(s)) => Some(s.to_string()),
        YamlData::Value(Scalar::Integer(i)) => Some(i.to_string()),
        YamlData::Value(Scalar::FloatingPoint(f)) => Some(f.into_inner().to_string()),
        YamlData::Value(Scalar::Boolean(b)) => Some(b.to_string()),
        _ => None,
    }
}

/// A short description of a node for error messages.
pub(crate) fn describe(n: &Node) -> String {
    match &untag(n).data {
        YamlData::Value(Scalar::Null) => "nothing (null)".into(),
        YamlData::Value(Scalar::Boolean(b)) => format!("the boolean {b}"),
        YamlData::Value(Scalar::String(s)) => format!("the string '{s}'"),
        YamlData::Value(Scalar::Integer(i)) => format!("the integer {i}"),
        YamlData::Value(Scalar::FloatingPoint(f)) => format!("the number {f}"),
        YamlData::Sequence(_) => "a list".into(),
        YamlData::Mapping(_) => "a mapping".into(),
        _ => "an invalid value".into(),
    }
}

pub(crate) fn as_mapping_node<'n, 'a>(n: &'n Node<'a>) -> Option<&'n Node<'a>> {
    let u = untag(n);
    u.data.is_mapping().then_some(u)
}

pub(crate) fn as_sequence<'n, 'a>(n: &'n Node<'a>) -> Option<&'n [Node<'a>]> {
    untag(n).data.as_sequence().map(|v| v.as_slice())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc(s: &str) -> Node<'_> {
        parse(s, Path::new("t.yaml")).unwrap().unwrap()
    }

    #[test]
    fn typed_getters_and_locations() {
        let d = doc("a: 1\nb: 2.5\nc: {x: 1, y: 2, z: 3}\nd: yes\ne: hello\nf: .nan\ng: [1]\n");
        let c = Ctx {
            file: Path::new("t.yaml"),
            object: "BODY x",
        };
        assert_eq!(c.f64_or(&d, "a", 0.0).unwrap(), 1.0);
        assert_eq!(c.f64_or(&d, "b", 0.0).unwrap(), 2.5);
        assert_eq!(c.f64_or(&d, "zz", 7.0).unwrap(), 7.0);
        let v = c.vec3_of(c.get(&d, "c").unwrap(), "c").unwrap();
        assert_eq!(v, Vec3::new(1.0, 2.0, 3.0));
        assert!(c.bool_of(c.get(&d, "d").unwrap(), "d").unwrap());
        assert_eq!(c.str_of(c.get(&d, "e").unwrap(), "e").unwrap(), "hello");
        let e = c.f64_of(c.get(&d, "f").unwrap(), "f").unwrap_err();
        assert_eq!((e.loc.line, e.loc.column), (6, 4));
        assert_eq!(e.object, "BODY x");
        let e = c.f64_of(c.get(&d, "e").unwrap(), "e").unwrap_err();
        assert!(e.message.contains("must be a number"), "{e}");
        let e = c.vec3_of(c.get(&d, "g").unwrap(), "g").unwrap_err();
        assert_eq!(e.loc.line, 7);
    }

    #[test]
    fn scan_error_has_a_line() {
        let e = parse("a: 1\nb: [1, 2\nc: 3\n", Path::new("t.yaml")).unwrap_err();
        assert!(e.loc.line >= 2, "{e}");
        assert!(e.message.contains("YAML"));
    }
}
