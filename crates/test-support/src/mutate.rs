//! A mutation harness for fuzzing text formats (ADF YAML, URDF XML, scenario files): each
//! [`Mutation`] edits a valid file the way a user's mistake or a damaged file would — a line
//! deleted or duplicated, a value replaced by a hostile one, two values swapped, the file cut
//! short. Where the "values" of a format are is the format's business ([`yaml_values`],
//! [`xml_values`]).
use proptest::prelude::*;

/// One edit of a text.
#[derive(Clone, Debug)]
pub enum Mutation {
    /// Delete line i (modulo the number of lines).
    DeleteLine(usize),
    /// Duplicate line i.
    DuplicateLine(usize),
    /// Replace value i (modulo the number of values) by the text.
    Value(usize, String),
    /// Put value j's text in place of value i.
    SwapValues(usize, usize),
    /// Cut the text at byte n (modulo its length, on a character boundary).
    Truncate(usize),
}

/// Hostile numbers: zero, the extremes of f64, sub-normals, non-finite spellings, huge
/// integers, signs and junk.
pub const HOSTILE_NUMBERS: &[&str] = &[
    "0",
    "-0",
    "1e308",
    "-1e308",
    "1e-308",
    "5e-324",
    ".nan",
    ".inf",
    "-.inf",
    "nan",
    "inf",
    "NaN",
    "1e999",
    "18446744073709551616",
    "-1",
    "1",
    "abc",
    "",
    "1.5.5",
    "0x10",
];

/// [`HOSTILE_NUMBERS`] and the YAML values that are not numbers: null, a list, mappings (also
/// `joint limits` shapes), words the scenario files use, and integers past u32/i64.
pub const HOSTILE_YAML: &[&str] = &[
    "0",
    "-0",
    "1e308",
    "-1e308",
    "1e-308",
    "5e-324",
    ".nan",
    ".inf",
    "-.inf",
    "nan",
    "1e999",
    "18446744073709551616",
    "99999999999999999999",
    "1000000000000",
    "-1",
    "1",
    "abc",
    "",
    "0x10",
    "~",
    "[1, 2]",
    "[0, 0, 0, 0, 0, 0, 0]",
    "{x: 1}",
    "{low: 1}",
    "{high: -1, low: 1}",
    "closed",
    "exact",
];

/// An XML attribute's hostile values (URDF): non-finite and extreme numbers, junk, wrong
/// arities of vectors, joint types, names and entities.
pub const HOSTILE_XML: &[&str] = &[
    "nan",
    "-inf",
    "1e308",
    "-1e308",
    "abc",
    "",
    "0 0 0",
    "1 2",
    "1 2 3 4",
    "0",
    "-0.0",
    "1e-320",
    "floating",
    "planar",
    "fixed",
    "continuous",
    "prismatic",
    "world",
    "&amp;",
    "-1",
    "0 0 -1",
];

/// A JSON value's hostile replacements: extreme and out-of-range numbers, the non-JSON
/// spellings of non-finite numbers, and values of every other JSON type.
pub const HOSTILE_JSON: &[&str] = &[
    "0",
    "-0",
    "1e308",
    "-1e308",
    "1e-308",
    "5e-324",
    "1e999",
    "-1e999",
    "NaN",
    "Infinity",
    "18446744073709551616",
    "-9223372036854775809",
    "null",
    "true",
    "\"abc\"",
    "\"1.5\"",
    "[]",
    "[1, 2]",
    "{}",
    "{\"base-link1\": 1}",
    "{\"nope\": 1}",
    "1.5.5",
    "",
];

/// The byte ranges of a JSON text's numbers (a `-` or a digit after `:`, `[` or `,` and
/// optional spaces, up to the number's end).
pub fn json_values(src: &str) -> Vec<(usize, usize)> {
    let b = src.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if matches!(b[i], b':' | b'[' | b',') {
            let mut k = i + 1;
            while k < b.len() && b[k] == b' ' {
                k += 1;
            }
            if k < b.len() && (b[k].is_ascii_digit() || b[k] == b'-') {
                let end = src[k..]
                    .find(|c: char| !(c.is_ascii_digit() || "-.eE+".contains(c)))
                    .map_or(src.len(), |e| k + e);
                spans.push((k, end));
                i = end;
                continue;
            }
        }
        i += 1;
    }
    spans
}

/// The number of cases of a long fuzz run: `AMBF_FUZZ_CASES` if set, else `default` (the
/// suite's short form).
pub fn fuzz_cases(default: u32) -> u32 {
    std::env::var("AMBF_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

/// Any mutation, with replacement values drawn from `vocabulary` (a format's hostile values;
/// [`HOSTILE_NUMBERS`] is a start).
pub fn mutation(vocabulary: &'static [&'static str]) -> impl Strategy<Value = Mutation> {
    let value = prop::sample::select(vocabulary).prop_map(str::to_string);
    prop_oneof![
        any::<usize>().prop_map(Mutation::DeleteLine),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        (any::<usize>(), value).prop_map(|(i, v)| Mutation::Value(i, v)),
        (any::<usize>(), any::<usize>()).prop_map(|(i, j)| Mutation::SwapValues(i, j)),
        any::<usize>().prop_map(Mutation::Truncate),
    ]
}

/// The mutations without [`Mutation::SwapValues`] (for formats whose values are all numbers,
/// where a swap is one more number).
pub fn line_or_value_mutation(
    vocabulary: &'static [&'static str],
) -> impl Strategy<Value = Mutation> {
    let value = prop::sample::select(vocabulary).prop_map(str::to_string);
    prop_oneof![
        any::<usize>().prop_map(Mutation::DeleteLine),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        (any::<usize>(), value).prop_map(|(i, v)| Mutation::Value(i, v)),
        any::<usize>().prop_map(Mutation::Truncate),
    ]
}

/// The byte ranges of the numbers of a YAML text that follow `key: `.
pub fn yaml_values(src: &str) -> Vec<(usize, usize)> {
    src.match_indices(": ")
        .map(|(k, _)| k + 2)
        .filter(|&k| {
            src[k..]
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_digit() || c == '-' || c == '.')
        })
        .map(|k| {
            let end = src[k..]
                .find(|c: char| !(c.is_ascii_digit() || "-.eE+".contains(c)))
                .map_or(src.len(), |e| k + e);
            (k, end)
        })
        .collect()
}

/// The byte ranges of an XML text's attribute values (between the quotes after `="`).
pub fn xml_values(src: &str) -> Vec<(usize, usize)> {
    src.match_indices("=\"")
        .filter_map(|(k, _)| {
            let start = k + 2;
            src[start..].find('"').map(|e| (start, start + e))
        })
        .collect()
}

/// `src` with `m` applied; `values` are the spans [`Mutation::Value`] and
/// [`Mutation::SwapValues`] refer to.
pub fn apply(src: &str, m: &Mutation, values: &[(usize, usize)]) -> String {
    let lines: Vec<&str> = src.lines().collect();
    match m {
        Mutation::DeleteLine(i) if !lines.is_empty() => {
            let mut l = lines.clone();
            l.remove(i % lines.len());
            l.join("\n")
        }
        Mutation::DuplicateLine(i) if !lines.is_empty() => {
            let i = i % lines.len();
            let mut l = lines.clone();
            l.insert(i, lines[i]);
            l.join("\n")
        }
        Mutation::Value(i, v) if !values.is_empty() => {
            let (a, b) = values[i % values.len()];
            format!("{}{}{}", &src[..a], v, &src[b..])
        }
        Mutation::SwapValues(i, j) if !values.is_empty() => {
            let (a, b) = values[i % values.len()];
            let (c, d) = values[j % values.len()];
            format!("{}{}{}", &src[..a], &src[c..d], &src[b..])
        }
        Mutation::Truncate(n) => {
            let mut k = n % (src.len() + 1);
            while !src.is_char_boundary(k) {
                k -= 1;
            }
            src[..k].to_string()
        }
        _ => src.to_string(),
    }
}

/// `src` with every mutation of `muts` applied in turn (value spans recomputed each time).
pub fn apply_all(
    src: &str,
    muts: &[Mutation],
    values: impl Fn(&str) -> Vec<(usize, usize)>,
) -> String {
    let mut s = src.to_string();
    for m in muts {
        let spans = values(&s);
        s = apply(&s, m, &spans);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_values_are_the_numbers() {
        let src = r#"{"a": [1, -2.5e3], "b": {"c": 0.1, "d": "x1"}}"#;
        let found: Vec<&str> = json_values(src).iter().map(|&(a, b)| &src[a..b]).collect();
        assert_eq!(found, ["1", "-2.5e3", "0.1"]);
    }
}
