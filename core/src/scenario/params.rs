//! Typed scenario parameters: each scenario declares a [`ParamTable`] (key, unit, kind,
//! range, default, one-line doc); `KEY=VALUE` strings (`armctl scenario run --set`) are parsed
//! against it into a [`ParamSet`] the scenario reads its values from.
//!
//! Value syntax per [`ParamKind`]:
//!
//! | kind | syntax | example |
//! |---|---|---|
//! | `number` | one number | `duration=5` |
//! | `vector` (n) | n comma-separated numbers | `center=0.95,0.95` |
//! | `per_joint` | one number per joint, or one number for every joint | `kp=100,100` or `kp=100` |
//! | `tuples` (arity a) | tuples of a comma-separated numbers, `;`-separated; empty for none | `obstacles=0.5,0.2,0.1,0.05;1,1,0.2,0.1` |
//! | `choice` | one of the listed words | `robust=unit_vector` |
//! | `text` | any text | `label=run A` |
//! | `bool` | `on`/`off`, `true`/`false`, `yes`/`no`, `1`/`0` | `subtask=off` |
//!
//! Numbers must be finite and inside the declared [`Range`]. Every error names the key, the
//! value as given and the expected form.

use serde::Serialize;
use std::fmt;

/// The form a parameter's value takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParamKind {
    Number,
    /// Exactly this many numbers.
    Vector(usize),
    /// One number per joint of the scenario's robot (the table's `dof`).
    PerJoint,
    /// Zero or more tuples of this many numbers.
    Tuples(usize),
    Choice(&'static [&'static str]),
    Text,
    Bool,
}

impl ParamKind {
    /// Name used in `scenario show --json`.
    pub fn name(&self) -> &'static str {
        match self {
            ParamKind::Number => "number",
            ParamKind::Vector(_) => "vector",
            ParamKind::PerJoint => "per_joint",
            ParamKind::Tuples(_) => "tuples",
            ParamKind::Choice(_) => "choice",
            ParamKind::Text => "text",
            ParamKind::Bool => "bool",
        }
    }

    /// Whether a sweep's value list splits on `,` (one value has no comma) rather than `|`.
    pub fn is_scalar(&self) -> bool {
        matches!(
            self,
            ParamKind::Number | ParamKind::Choice(_) | ParamKind::Text | ParamKind::Bool
        )
    }
}

/// Allowed range of every number of a parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Range {
    Any,
    /// `> 0`.
    Positive,
    /// `>= 0`.
    NonNegative,
    /// `lo <= x <= hi`.
    Between(f64, f64),
}

impl Range {
    fn contains(&self, x: f64) -> bool {
        // Written so that NaN is outside every range.
        match *self {
            Range::Any => x.is_finite(),
            Range::Positive => x.is_finite() && x > 0.0,
            Range::NonNegative => x.is_finite() && x >= 0.0,
            Range::Between(lo, hi) => x >= lo && x <= hi,
        }
    }

    /// Text for `scenario show` and error messages (empty for `Any`).
    pub fn describe(&self) -> String {
        match *self {
            Range::Any => String::new(),
            Range::Positive => "> 0".into(),
            Range::NonNegative => ">= 0".into(),
            Range::Between(lo, hi) => format!("in [{lo}, {hi}]"),
        }
    }
}

/// A parameter's value.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum ParamValue {
    Number(f64),
    Numbers(Vec<f64>),
    Tuples(Vec<Vec<f64>>),
    Bool(bool),
    Text(String),
}

impl fmt::Display for ParamValue {
    /// The `KEY=VALUE` text form (parses back to the same value).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let list = |v: &[f64]| {
            v.iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(",")
        };
        match self {
            ParamValue::Number(x) => write!(f, "{x}"),
            ParamValue::Numbers(v) => write!(f, "{}", list(v)),
            ParamValue::Tuples(t) => write!(
                f,
                "{}",
                t.iter().map(|v| list(v)).collect::<Vec<_>>().join(";")
            ),
            ParamValue::Bool(b) => write!(f, "{}", if *b { "on" } else { "off" }),
            ParamValue::Text(s) => write!(f, "{s}"),
        }
    }
}

/// One declared parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamSpec {
    pub key: &'static str,
    /// SI unit of the numbers ("" for dimensionless, choices and flags).
    pub unit: &'static str,
    pub kind: ParamKind,
    pub range: Range,
    pub default: ParamValue,
    /// One line.
    pub doc: &'static str,
}

impl ParamSpec {
    pub fn number(key: &'static str, unit: &'static str, default: f64, doc: &'static str) -> Self {
        Self {
            key,
            unit,
            kind: ParamKind::Number,
            range: Range::Any,
            default: ParamValue::Number(default),
            doc,
        }
    }

    pub fn vector(
        key: &'static str,
        unit: &'static str,
        default: &[f64],
        doc: &'static str,
    ) -> Self {
        Self {
            key,
            unit,
            kind: ParamKind::Vector(default.len()),
            range: Range::Any,
            default: ParamValue::Numbers(default.to_vec()),
            doc,
        }
    }

    /// One value per joint; `default` must have the table's joint count.
    pub fn per_joint(
        key: &'static str,
        unit: &'static str,
        default: &[f64],
        doc: &'static str,
    ) -> Self {
        Self {
            key,
            unit,
            kind: ParamKind::PerJoint,
            range: Range::Any,
            default: ParamValue::Numbers(default.to_vec()),
            doc,
        }
    }

    pub fn tuples(
        key: &'static str,
        unit: &'static str,
        arity: usize,
        default: &[&[f64]],
        doc: &'static str,
    ) -> Self {
        Self {
            key,
            unit,
            kind: ParamKind::Tuples(arity),
            range: Range::Any,
            default: ParamValue::Tuples(default.iter().map(|t| t.to_vec()).collect()),
            doc,
        }
    }

    pub fn choice(
        key: &'static str,
        choices: &'static [&'static str],
        default: &'static str,
        doc: &'static str,
    ) -> Self {
        Self {
            key,
            unit: "",
            kind: ParamKind::Choice(choices),
            range: Range::Any,
            default: ParamValue::Text(default.to_string()),
            doc,
        }
    }

    pub fn text(key: &'static str, default: &str, doc: &'static str) -> Self {
        Self {
            key,
            unit: "",
            kind: ParamKind::Text,
            range: Range::Any,
            default: ParamValue::Text(default.to_string()),
            doc,
        }
    }

    pub fn flag(key: &'static str, default: bool, doc: &'static str) -> Self {
        Self {
            key,
            unit: "",
            kind: ParamKind::Bool,
            range: Range::Any,
            default: ParamValue::Bool(default),
            doc,
        }
    }

    /// Restrict every number of the value to `range`.
    pub fn range(mut self, range: Range) -> Self {
        self.range = range;
        self
    }

    /// The expected form, for errors and `scenario show`: "a number > 0 (s)",
    /// "6 comma-separated numbers (rad)", "one of on, off", ...
    pub fn expected(&self, dof: usize) -> String {
        let range = self.range.describe();
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" ({})", self.unit)
        };
        let each = if range.is_empty() {
            String::new()
        } else {
            format!(", each {range}")
        };
        match self.kind {
            ParamKind::Number if range.is_empty() => format!("a number{unit}"),
            ParamKind::Number => format!("a number {range}{unit}"),
            ParamKind::Vector(n) => format!("{n} comma-separated numbers{each}{unit}"),
            ParamKind::PerJoint => {
                format!("{dof} comma-separated numbers (one per joint) or one for all{each}{unit}")
            }
            ParamKind::Tuples(a) => format!(
                "';'-separated tuples of {a} comma-separated numbers{each}{unit} (empty for none)"
            ),
            ParamKind::Choice(c) => format!("one of {}", c.join(", ")),
            ParamKind::Text => "any text".into(),
            ParamKind::Bool => "on or off (true/false, yes/no, 1/0)".into(),
        }
    }
}

/// Why a parameter assignment was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ParamError {
    #[error("--set {text:?}: expected KEY=VALUE")]
    Syntax { text: String },
    #[error("unknown parameter {key:?} (known: {known})")]
    Unknown { key: String, known: String },
    #[error("parameter {key} = {value:?}: expected {expected}")]
    Value {
        key: String,
        value: String,
        expected: String,
    },
    #[error("parameter {key} is set twice")]
    Repeated { key: String },
    /// A scenario read a parameter its table does not declare, or as another kind (a bug in
    /// the scenario, caught by the tests that run every scenario).
    #[error("scenario code read parameter {key:?} as {wanted}, but the table declares {declared}")]
    Access {
        key: String,
        wanted: &'static str,
        declared: String,
    },
}

/// The parameters a scenario declares.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamTable {
    dof: usize,
    specs: Vec<ParamSpec>,
}

impl ParamTable {
    /// An empty table for a robot with `dof` joints.
    pub fn new(dof: usize) -> Self {
        Self {
            dof,
            specs: Vec::new(),
        }
    }

    /// Add a parameter. Keys must be unique and defaults valid (checked by
    /// [`ParamTable::check`], which the scenario tests run on every table).
    pub fn with(mut self, spec: ParamSpec) -> Self {
        self.specs.push(spec);
        self
    }

    pub fn dof(&self) -> usize {
        self.dof
    }

    pub fn specs(&self) -> &[ParamSpec] {
        &self.specs
    }

    pub fn spec(&self, key: &str) -> Option<&ParamSpec> {
        self.specs.iter().find(|s| s.key == key)
    }

    /// Unique keys, and every default parses back from its own text form to itself.
    pub fn check(&self) -> Result<(), ParamError> {
        for (i, s) in self.specs.iter().enumerate() {
            if self.specs[..i].iter().any(|o| o.key == s.key) {
                return Err(ParamError::Repeated {
                    key: s.key.to_string(),
                });
            }
            let parsed = self.parse_value(s, &s.default.to_string())?;
            if parsed != s.default {
                return Err(ParamError::Value {
                    key: s.key.to_string(),
                    value: s.default.to_string(),
                    expected: format!("the default to round-trip (got {parsed})"),
                });
            }
        }
        Ok(())
    }

    pub(crate) fn unknown(&self, key: &str) -> ParamError {
        ParamError::Unknown {
            key: key.to_string(),
            known: self
                .specs
                .iter()
                .map(|s| s.key)
                .collect::<Vec<_>>()
                .join(", "),
        }
    }

    /// Parse `text` as the value of `spec`.
    pub fn parse_value(&self, spec: &ParamSpec, text: &str) -> Result<ParamValue, ParamError> {
        let bad = || ParamError::Value {
            key: spec.key.to_string(),
            value: text.to_string(),
            expected: spec.expected(self.dof),
        };
        let number = |t: &str| -> Result<f64, ParamError> {
            let v: f64 = t.trim().parse().map_err(|_| bad())?;
            if spec.range.contains(v) {
                Ok(v)
            } else {
                Err(bad())
            }
        };
        let numbers =
            |t: &str| -> Result<Vec<f64>, ParamError> { t.split(',').map(number).collect() };
        let t = text.trim();
        match spec.kind {
            ParamKind::Number => Ok(ParamValue::Number(number(t)?)),
            ParamKind::Vector(n) => {
                let v = numbers(t)?;
                if v.len() == n {
                    Ok(ParamValue::Numbers(v))
                } else {
                    Err(bad())
                }
            }
            ParamKind::PerJoint => {
                let v = numbers(t)?;
                match v.len() {
                    1 => Ok(ParamValue::Numbers(vec![v[0]; self.dof])),
                    n if n == self.dof => Ok(ParamValue::Numbers(v)),
                    _ => Err(bad()),
                }
            }
            ParamKind::Tuples(arity) => {
                if t.is_empty() {
                    return Ok(ParamValue::Tuples(Vec::new()));
                }
                let tuples = t
                    .split(';')
                    .map(|tuple| {
                        let v = numbers(tuple)?;
                        if v.len() == arity {
                            Ok(v)
                        } else {
                            Err(bad())
                        }
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                Ok(ParamValue::Tuples(tuples))
            }
            ParamKind::Choice(choices) => {
                if choices.contains(&t) {
                    Ok(ParamValue::Text(t.to_string()))
                } else {
                    Err(bad())
                }
            }
            ParamKind::Text => Ok(ParamValue::Text(text.to_string())),
            ParamKind::Bool => match t.to_ascii_lowercase().as_str() {
                "on" | "true" | "yes" | "1" => Ok(ParamValue::Bool(true)),
                "off" | "false" | "no" | "0" => Ok(ParamValue::Bool(false)),
                _ => Err(bad()),
            },
        }
    }

    /// Split `KEY=VALUE` (the key trimmed; the value as given).
    pub fn split_assignment(text: &str) -> Result<(&str, &str), ParamError> {
        match text.split_once('=') {
            Some((k, v)) if !k.trim().is_empty() => Ok((k.trim(), v)),
            _ => Err(ParamError::Syntax {
                text: text.to_string(),
            }),
        }
    }

    /// The defaults with `assignments` (`KEY=VALUE` each, a key at most once) applied.
    pub fn apply<S: AsRef<str>>(&self, assignments: &[S]) -> Result<ParamSet, ParamError> {
        let mut set = ParamSet {
            values: self
                .specs
                .iter()
                .map(|s| (s.key, s.default.clone(), false))
                .collect(),
            kinds: self.specs.iter().map(|s| s.kind).collect(),
        };
        for a in assignments {
            let (key, value) = Self::split_assignment(a.as_ref())?;
            let Some(index) = self.specs.iter().position(|s| s.key == key) else {
                return Err(self.unknown(key));
            };
            if set.values[index].2 {
                return Err(ParamError::Repeated {
                    key: key.to_string(),
                });
            }
            set.values[index] = (
                self.specs[index].key,
                self.parse_value(&self.specs[index], value)?,
                true,
            );
        }
        Ok(set)
    }

    /// The defaults.
    pub fn defaults(&self) -> ParamSet {
        self.apply::<&str>(&[]).expect("no assignments cannot fail")
    }

    /// `scenario show --json`'s list of parameters.
    pub fn to_json(&self) -> serde_json::Value {
        let rows = self
            .specs
            .iter()
            .map(|s| {
                let mut row = serde_json::json!({
                    "key": s.key,
                    "unit": s.unit,
                    "kind": s.kind.name(),
                    "default": s.default,
                    "expected": s.expected(self.dof),
                    "doc": s.doc,
                });
                let obj = row.as_object_mut().expect("object literal");
                match s.kind {
                    ParamKind::Vector(n) => {
                        obj.insert("length".into(), n.into());
                    }
                    ParamKind::PerJoint => {
                        obj.insert("length".into(), self.dof.into());
                    }
                    ParamKind::Tuples(a) => {
                        obj.insert("arity".into(), a.into());
                    }
                    ParamKind::Choice(c) => {
                        obj.insert("choices".into(), c.into());
                    }
                    _ => {}
                }
                let range = s.range.describe();
                if !range.is_empty() {
                    obj.insert("range".into(), range.into());
                }
                row
            })
            .collect();
        serde_json::Value::Array(rows)
    }
}

/// Parameter values of one run: the table's defaults with the user's assignments applied.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamSet {
    /// In table order: key, value, set by the user.
    values: Vec<(&'static str, ParamValue, bool)>,
    kinds: Vec<ParamKind>,
}

impl ParamSet {
    fn entry(
        &self,
        key: &str,
        wanted: &'static str,
    ) -> Result<(&ParamValue, ParamKind), ParamError> {
        match self.values.iter().position(|(k, _, _)| *k == key) {
            Some(i) => Ok((&self.values[i].1, self.kinds[i])),
            None => Err(ParamError::Access {
                key: key.to_string(),
                wanted,
                declared: "nothing".into(),
            }),
        }
    }

    fn wrong(key: &str, wanted: &'static str, kind: ParamKind) -> ParamError {
        ParamError::Access {
            key: key.to_string(),
            wanted,
            declared: kind.name().to_string(),
        }
    }

    /// A `number` parameter.
    pub fn number(&self, key: &str) -> Result<f64, ParamError> {
        match self.entry(key, "number")? {
            (ParamValue::Number(x), _) => Ok(*x),
            (_, kind) => Err(Self::wrong(key, "number", kind)),
        }
    }

    /// A `vector` or `per_joint` parameter.
    pub fn numbers(&self, key: &str) -> Result<&[f64], ParamError> {
        match self.entry(key, "numbers")? {
            (ParamValue::Numbers(v), _) => Ok(v),
            (_, kind) => Err(Self::wrong(key, "numbers", kind)),
        }
    }

    /// A `vector` or `per_joint` parameter of exactly `N` numbers as a fixed-size array.
    pub fn array<const N: usize>(&self, key: &str) -> Result<[f64; N], ParamError> {
        let v = self.numbers(key)?;
        <[f64; N]>::try_from(v).map_err(|_| ParamError::Access {
            key: key.to_string(),
            wanted: "a fixed number of values",
            declared: format!("{} values", v.len()),
        })
    }

    /// A `tuples` parameter.
    pub fn tuples(&self, key: &str) -> Result<&[Vec<f64>], ParamError> {
        match self.entry(key, "tuples")? {
            (ParamValue::Tuples(v), _) => Ok(v),
            (_, kind) => Err(Self::wrong(key, "tuples", kind)),
        }
    }

    /// A `choice` or `text` parameter.
    pub fn text(&self, key: &str) -> Result<&str, ParamError> {
        match self.entry(key, "text")? {
            (ParamValue::Text(s), _) => Ok(s),
            (_, kind) => Err(Self::wrong(key, "text", kind)),
        }
    }

    /// A `bool` parameter.
    pub fn flag(&self, key: &str) -> Result<bool, ParamError> {
        match self.entry(key, "bool")? {
            (ParamValue::Bool(b), _) => Ok(*b),
            (_, kind) => Err(Self::wrong(key, "bool", kind)),
        }
    }

    /// Whether the user set `key` (rather than taking the default).
    pub fn is_set(&self, key: &str) -> bool {
        self.values.iter().any(|(k, _, set)| *k == key && *set)
    }

    /// Every value, in table order, with whether the user set it.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, &ParamValue, bool)> + '_ {
        self.values.iter().map(|(k, v, s)| (*k, v, *s))
    }

    /// The values as one JSON object (table order is not kept by `serde_json::Map`).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::Value::Object(
            self.values
                .iter()
                .map(|(k, v, _)| (k.to_string(), serde_json::to_value(v).unwrap_or_default()))
                .collect(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> ParamTable {
        ParamTable::new(2)
            .with(ParamSpec::number("duration", "s", 5.0, "run length").range(Range::Positive))
            .with(ParamSpec::vector(
                "center",
                "m",
                &[0.95, 0.95],
                "circle centre",
            ))
            .with(ParamSpec::per_joint(
                "kp",
                "1/s^2",
                &[100.0, 100.0],
                "stiffness",
            ))
            .with(ParamSpec::tuples(
                "obstacles",
                "m",
                4,
                &[],
                "x,y,R,r per obstacle",
            ))
            .with(ParamSpec::choice(
                "robust",
                &["linear", "unit_vector"],
                "unit_vector",
                "form",
            ))
            .with(ParamSpec::flag("subtask", true, "null-space subtask"))
            .with(ParamSpec::text("label", "", "free text"))
    }

    #[test]
    fn defaults_round_trip_and_keys_are_unique() {
        table().check().unwrap();
        let dup = table().with(ParamSpec::number("kp", "", 1.0, "again"));
        assert_eq!(
            dup.check().unwrap_err().to_string(),
            "parameter kp is set twice"
        );
    }

    #[test]
    fn assignments_of_every_kind() {
        let t = table();
        let p = t
            .apply(&[
                "duration=2.5",
                "center = 1,-0.5",
                "kp=50",
                "obstacles=0.5,0.2,0.1,0.05;1,1,0.2,0.1",
                "robust=linear",
                "subtask=off",
                "label=run A=B",
            ])
            .unwrap();
        assert_eq!(p.number("duration").unwrap(), 2.5);
        assert_eq!(p.numbers("center").unwrap(), &[1.0, -0.5]);
        assert_eq!(p.array::<2>("kp").unwrap(), [50.0, 50.0]);
        assert_eq!(p.tuples("obstacles").unwrap().len(), 2);
        assert_eq!(p.tuples("obstacles").unwrap()[1], vec![1.0, 1.0, 0.2, 0.1]);
        assert_eq!(p.text("robust").unwrap(), "linear");
        assert!(!p.flag("subtask").unwrap());
        assert_eq!(p.text("label").unwrap(), "run A=B");
        assert!(p.is_set("kp") && !t.defaults().is_set("kp"));
        let empty = t.apply(&["obstacles="]).unwrap();
        assert!(empty.tuples("obstacles").unwrap().is_empty());
    }

    #[test]
    fn errors_name_the_key_the_value_and_the_expected_form() {
        let t = table();
        let err = |a: &str| t.apply(&[a]).unwrap_err().to_string();
        assert_eq!(err("duration"), "--set \"duration\": expected KEY=VALUE");
        assert_eq!(
            err("speed=3"),
            "unknown parameter \"speed\" (known: duration, center, kp, obstacles, robust, subtask, label)"
        );
        assert_eq!(
            err("duration=-1"),
            "parameter duration = \"-1\": expected a number > 0 (s)"
        );
        assert_eq!(
            err("duration=NaN"),
            "parameter duration = \"NaN\": expected a number > 0 (s)"
        );
        assert_eq!(
            err("center=1,2,3"),
            "parameter center = \"1,2,3\": expected 2 comma-separated numbers (m)"
        );
        assert_eq!(
            err("kp=1,2,3"),
            "parameter kp = \"1,2,3\": expected 2 comma-separated numbers (one per joint) or one \
             for all (1/s^2)"
        );
        assert_eq!(
            err("obstacles=1,2,3"),
            "parameter obstacles = \"1,2,3\": expected ';'-separated tuples of 4 comma-separated \
             numbers (m) (empty for none)"
        );
        assert_eq!(
            err("robust=sign"),
            "parameter robust = \"sign\": expected one of linear, unit_vector"
        );
        assert_eq!(
            err("subtask=maybe"),
            "parameter subtask = \"maybe\": expected on or off (true/false, yes/no, 1/0)"
        );
        let e = t.apply(&["kp=1", "kp=2"]).unwrap_err();
        assert_eq!(e.to_string(), "parameter kp is set twice");
    }

    #[test]
    fn reading_as_the_wrong_kind_is_a_named_error() {
        let p = table().defaults();
        assert_eq!(
            p.number("kp").unwrap_err().to_string(),
            "scenario code read parameter \"kp\" as number, but the table declares per_joint"
        );
        assert!(p.flag("nope").is_err());
    }

    #[test]
    fn show_json_lists_units_defaults_and_forms() {
        let j = table().to_json();
        assert_eq!(j[0]["key"], "duration");
        assert_eq!(j[0]["unit"], "s");
        assert_eq!(j[0]["default"], 5.0);
        assert_eq!(j[0]["range"], "> 0");
        assert_eq!(j[2]["kind"], "per_joint");
        assert_eq!(j[2]["length"], 2);
        assert_eq!(j[4]["choices"][1], "unit_vector");
        assert_eq!(j[5]["default"], true);
    }
}
