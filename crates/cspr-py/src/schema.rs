//! Keyword options through the core's serde schema: one definition of each
//! option set (its struct in `cspr-core`, with serde names, defaults and doc
//! comments) gives the keywords the bindings accept, their types, their
//! checks, the dict they read back as and the table `cspr._cspr.option_schema()`
//! returns (from which the stub and the docs table are generated).
//!
//! Parsing starts from the struct's current value (serialised to JSON),
//! overlays the keywords, each converted by the type the schema gives its
//! field, deserialises (the structs deny unknown fields) and calls the
//! struct's own check ([`OptionSet::check`]):
//!
//! - an unknown keyword raises `TypeError` naming the function, the keyword
//!   and the valid ones (as Python does);
//! - a value of the wrong type (a string or a bool for a number, a float for
//!   an integer, a non-string for a choice) raises `TypeError`;
//! - a bad value (NaN, out of range, not one of the choices) raises
//!   `InvalidInputError` (a `ValueError`).
//!
//! Both name the field as `group.field` (`simulation.dt`, `controller.kp`)
//! in the message and in the exception's `field`. `None` leaves a field at
//! its current value, except for a field that may be null (`controller.kp`),
//! where it sets null.

use std::any::TypeId;
use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

use cspr_core::{ControllerConfig, Error, SimOptions};
use pyo3::exceptions::{PyRuntimeError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList, PyString};
use schemars::JsonSchema;
use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_json::{Map, Value};

use crate::errors::to_py;

/// Any Python object.
type Obj<'py> = Bound<'py, PyAny>;

/// An option set defined in the core: a serde struct with a JSON schema, a
/// group name and a check.
pub trait OptionSet: Serialize + DeserializeOwned + JsonSchema + Default + 'static {
    /// The group, the prefix of field paths in errors (`simulation`).
    const GROUP: &'static str;
    /// The struct's own check (its `validate`).
    fn check(&self) -> cspr_core::Result<()>;
}

/// The type of an option, as the schema gives it.
#[derive(Debug, Clone, PartialEq)]
pub enum Kind {
    /// A real number (float or int, not bool), finite.
    Number,
    /// An integer (not bool, not float), at least `min` when given.
    Integer {
        /// The lowest value the field's type holds (0 for unsigned).
        min: Option<i64>,
    },
    /// A bool.
    Bool,
    /// One of these names.
    Choice(Vec<String>),
}

impl Kind {
    /// The Python type name, for the stub and the docs.
    pub fn python(&self) -> &'static str {
        match self {
            Kind::Number => "float",
            Kind::Integer { .. } => "int",
            Kind::Bool => "bool",
            Kind::Choice(_) => "str",
        }
    }
}

/// One field of an option set.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    /// Its serde name, also the Python keyword.
    pub name: String,
    /// Its type.
    pub kind: Kind,
    /// Whether it may be null (`Option` in the core).
    pub nullable: bool,
    /// Its default (JSON).
    pub default: Value,
    /// Its doc comment (text, unit and default).
    pub doc: String,
}

/// The keys of a JSON object, in the order of the text.
struct Keys(Vec<String>);

impl<'de> serde::Deserialize<'de> for Keys {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = Keys;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a map")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, mut m: A) -> Result<Keys, A::Error> {
                let mut keys = Vec::new();
                while let Some((k, _)) = m.next_entry::<String, serde::de::IgnoredAny>()? {
                    keys.push(k);
                }
                Ok(Keys(keys))
            }
        }
        d.deserialize_map(Visit)
    }
}

/// The field names of `T` in declaration order (the order serde writes
/// them in).
fn declared_order<T: OptionSet>() -> PyResult<Vec<String>> {
    let text =
        serde_json::to_string(&T::default()).map_err(|e| schema_error(T::GROUP, e.to_string()))?;
    let keys: Keys =
        serde_json::from_str(&text).map_err(|e| schema_error(T::GROUP, e.to_string()))?;
    Ok(keys.0)
}

/// The fields of `T`, from its schema, in declaration order, computed once
/// per type.
pub fn fields<T: OptionSet>() -> PyResult<&'static [Field]> {
    static CACHE: OnceLock<Mutex<HashMap<TypeId, &'static [Field]>>> = OnceLock::new();
    let cache = CACHE.get_or_init(Default::default);
    if let Some(f) = cache
        .lock()
        .ok()
        .and_then(|c| c.get(&TypeId::of::<T>()).copied())
    {
        return Ok(f);
    }
    let schema = schemars::schema_for!(T);
    let mut fields = read_fields(T::GROUP, schema.as_value())?;
    let order = declared_order::<T>()?;
    fields.sort_by_key(|f| order.iter().position(|n| *n == f.name));
    let fields: &'static [Field] = Box::leak(fields.into());
    if let Ok(mut c) = cache.lock() {
        c.insert(TypeId::of::<T>(), fields);
    }
    Ok(fields)
}

/// The field names of `T`, in declaration order.
pub fn names<T: OptionSet>() -> PyResult<Vec<&'static str>> {
    Ok(fields::<T>()?.iter().map(|f| f.name.as_str()).collect())
}

fn schema_error(group: &str, what: String) -> PyErr {
    PyRuntimeError::new_err(format!(
        "internal error, please report: option schema of `{group}`: {what}"
    ))
}

/// The fields of a struct schema (`properties`, with `$defs`).
fn read_fields(group: &str, schema: &Value) -> PyResult<Vec<Field>> {
    let empty = Map::new();
    let defs = schema
        .get("$defs")
        .and_then(Value::as_object)
        .unwrap_or(&empty);
    let props = schema
        .get("properties")
        .and_then(Value::as_object)
        .ok_or_else(|| schema_error(group, "not a struct".into()))?;
    props
        .iter()
        .map(|(name, p)| {
            let mut kinds = Vec::new();
            let mut nullable = false;
            collect(p, defs, &mut kinds, &mut nullable);
            let kind = match kinds.as_slice() {
                [k] => k.clone(),
                _ => {
                    return Err(schema_error(
                        group,
                        format!("field `{name}` has no single supported type: {p}"),
                    ))
                }
            };
            Ok(Field {
                name: name.clone(),
                kind,
                nullable,
                default: p.get("default").cloned().unwrap_or(Value::Null),
                doc: description(p, defs),
            })
        })
        .collect()
}

/// The kinds a (sub)schema allows, following `$ref`, `anyOf`, `oneOf`,
/// `enum` and `const`; choices merge into one.
fn collect(s: &Value, defs: &Map<String, Value>, kinds: &mut Vec<Kind>, nullable: &mut bool) {
    if let Some(target) = s.get("$ref").and_then(Value::as_str) {
        if let Some(d) = target.strip_prefix("#/$defs/").and_then(|n| defs.get(n)) {
            collect(d, defs, kinds, nullable);
        }
    }
    for key in ["anyOf", "oneOf"] {
        for sub in s.get(key).and_then(Value::as_array).into_iter().flatten() {
            collect(sub, defs, kinds, nullable);
        }
    }
    let mut names: Vec<String> = Vec::new();
    if let Some(values) = s.get("enum").and_then(Value::as_array) {
        for v in values {
            match v {
                Value::String(n) => names.push(n.clone()),
                Value::Null => *nullable = true,
                _ => {}
            }
        }
    }
    if let Some(Value::String(n)) = s.get("const") {
        names.push(n.clone());
    }
    if !names.is_empty() {
        match kinds.iter_mut().find(|k| matches!(k, Kind::Choice(_))) {
            Some(Kind::Choice(c)) => c.extend(names),
            _ => kinds.push(Kind::Choice(names)),
        }
        return;
    }
    let types: Vec<&str> = match s.get("type") {
        Some(Value::String(t)) => vec![t.as_str()],
        Some(Value::Array(a)) => a.iter().filter_map(Value::as_str).collect(),
        _ => vec![],
    };
    for t in types {
        match t {
            "null" => *nullable = true,
            "number" => kinds.push(Kind::Number),
            "integer" => kinds.push(Kind::Integer {
                min: s.get("minimum").and_then(Value::as_f64).map(|m| m as i64),
            }),
            "boolean" => kinds.push(Kind::Bool),
            _ => {}
        }
    }
}

/// The field's description, or else that of the type it refers to.
fn description(p: &Value, defs: &Map<String, Value>) -> String {
    let own = p.get("description").and_then(Value::as_str);
    let referred = || {
        let target = p.get("$ref").and_then(Value::as_str).or_else(|| {
            p.get("anyOf")?
                .as_array()?
                .iter()
                .find_map(|s| s.get("$ref")?.as_str())
        })?;
        defs.get(target.strip_prefix("#/$defs/")?)?
            .get("description")?
            .as_str()
    };
    own.or_else(referred).unwrap_or("").to_string()
}

/// A TypeError naming `field` (message and `field` attribute).
fn type_error(field: &str, message: String) -> PyErr {
    let err = PyTypeError::new_err(message);
    Python::attach(|py| match err.value(py).setattr("field", field) {
        Ok(()) => err,
        Err(e) => e,
    })
}

/// `repr(value)`, for messages.
fn repr(value: &Obj<'_>) -> String {
    value
        .repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "?".into())
}

/// Whether `value` is a Python or numpy bool.
fn is_bool(value: &Obj<'_>) -> PyResult<bool> {
    if value.is_instance_of::<PyBool>() {
        return Ok(true);
    }
    let ty = value.get_type();
    Ok(ty.module()?.to_cow()? == "numpy" && ty.name()?.to_cow()?.starts_with("bool"))
}

/// Whether `value` is an instance of `numbers.<abc>`.
fn is_number(value: &Obj<'_>, abc: &str) -> PyResult<bool> {
    let class = value.py().import("numbers")?.getattr(abc)?;
    value.is_instance(&class)
}

/// `value` as the JSON value of `field` (path `path`); `None` when it
/// leaves the field as it is.
fn to_json(field: &Field, path: &str, value: &Obj<'_>) -> PyResult<Option<Value>> {
    if value.is_none() {
        return Ok(field.nullable.then_some(Value::Null));
    }
    let invalid = |reason: String| {
        to_py(Error::InvalidArgument {
            field: path.into(),
            value: repr(value),
            reason,
        })
    };
    let wrong_type = |what: &str| {
        type_error(
            path,
            format!("`{path}` must be {what}, got {}", repr(value)),
        )
    };
    Ok(Some(match &field.kind {
        Kind::Number => {
            if is_bool(value)? || !is_number(value, "Real")? {
                return Err(wrong_type("a real number"));
            }
            let x = crate::convert::Real::parse(path, value)?;
            let n = serde_json::Number::from_f64(x).ok_or_else(|| {
                to_py(Error::NonFinite {
                    field: path.into(),
                    value: x,
                })
            })?;
            Value::Number(n)
        }
        Kind::Integer { min } => {
            if is_bool(value)? || !is_number(value, "Integral")? {
                return Err(wrong_type("an integer"));
            }
            let n: i64 = value
                .call_method0("__index__")?
                .extract()
                .map_err(|_| invalid("out of range".into()))?;
            if let Some(m) = *min {
                if n < m {
                    return Err(invalid(format!("must be an integer >= {m}")));
                }
            }
            Value::from(n)
        }
        Kind::Bool => {
            if !value.is_instance_of::<PyBool>() {
                return Err(wrong_type("a bool"));
            }
            Value::Bool(value.is_truthy()?)
        }
        Kind::Choice(choices) => {
            let list = || {
                choices
                    .iter()
                    .map(|c| format!("'{c}'"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let Ok(s) = value.cast::<PyString>() else {
                return Err(wrong_type(&format!("one of the strings {}", list())));
            };
            let s = s.to_cow()?;
            if !choices.iter().any(|c| c == &*s) {
                return Err(invalid(format!("must be one of {}", list())));
            }
            Value::String(s.into_owned())
        }
    }))
}

/// `e` with its field named `group.field` (a field already under a group
/// is left as it is).
pub fn in_group(group: &str, e: Error) -> Error {
    let prefix = |f: String| {
        if f.contains('.') {
            f
        } else {
            format!("{group}.{f}")
        }
    };
    match e {
        Error::NonFinite { field, value } => Error::NonFinite {
            field: prefix(field),
            value,
        },
        Error::NonPositive { field, value } => Error::NonPositive {
            field: prefix(field),
            value,
        },
        Error::Negative { field, value } => Error::Negative {
            field: prefix(field),
            value,
        },
        Error::InvalidArgument {
            field,
            value,
            reason,
        } => Error::InvalidArgument {
            field: prefix(field),
            value,
            reason,
        },
        e => e,
    }
}

/// `base` with the options `items` (keyword, value) applied and checked.
/// `function` names the caller in the TypeError of an unknown keyword.
pub fn apply<'py, T: OptionSet>(
    function: &str,
    base: &T,
    items: impl IntoIterator<Item = (String, Obj<'py>)>,
) -> PyResult<T> {
    let fields = fields::<T>()?;
    let internal = |e: serde_json::Error| schema_error(T::GROUP, e.to_string());
    let mut json = serde_json::to_value(base).map_err(internal)?;
    let obj = json
        .as_object_mut()
        .ok_or_else(|| schema_error(T::GROUP, "does not serialise to a map".into()))?;
    for (key, value) in items {
        let Some(field) = fields.iter().find(|f| f.name == key) else {
            let valid: Vec<&str> = fields.iter().map(|f| f.name.as_str()).collect();
            return Err(PyTypeError::new_err(format!(
                "{function}() got an unexpected keyword argument '{key}' (valid {} options: {})",
                T::GROUP,
                valid.join(", ")
            )));
        };
        let path = format!("{}.{key}", T::GROUP);
        if let Some(v) = to_json(field, &path, &value)? {
            obj.insert(key, v);
        }
    }
    let parsed: T = serde_json::from_value(json).map_err(|e| {
        to_py(Error::InvalidArgument {
            field: T::GROUP.into(),
            value: "(options)".into(),
            reason: e.to_string(),
        })
    })?;
    parsed.check().map_err(|e| to_py(in_group(T::GROUP, e)))?;
    Ok(parsed)
}

/// `base` with the keyword arguments `kwargs` applied and checked (see
/// [`apply`]).
pub fn parse<T: OptionSet>(
    function: &str,
    base: &T,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<T> {
    let mut items = Vec::new();
    for (k, v) in kwargs.into_iter().flat_map(|d| d.iter()) {
        let key: String = k.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "{function}() keywords must be strings, got {}",
                repr(&k)
            ))
        })?;
        items.push((key, v));
    }
    apply(function, base, items)
}

/// A JSON value as a Python object.
pub fn json_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Obj<'py>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => match (n.as_i64(), n.as_f64()) {
            (Some(i), _) => i.into_pyobject(py)?.into_any(),
            (None, Some(f)) => f.into_pyobject(py)?.into_any(),
            _ => n.to_string().into_pyobject(py)?.into_any(),
        },
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(json_to_py(py, x)?)?;
            }
            l.into_any()
        }
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// The serde name of a unit enum value (`Feedforward::Paper` -> `paper`).
pub fn serde_name<T: Serialize>(value: &T) -> String {
    match serde_json::to_value(value) {
        Ok(Value::String(s)) => s,
        _ => "?".into(),
    }
}

/// The options as a dict of their Python values (the keywords that give
/// them back).
pub fn to_dict<'py, T: OptionSet>(py: Python<'py>, options: &T) -> PyResult<Bound<'py, PyDict>> {
    let json = serde_json::to_value(options).map_err(|e| schema_error(T::GROUP, e.to_string()))?;
    Ok(json_to_py(py, &json)?.cast_into::<PyDict>()?)
}

/// The schema of `T` as a dict: field name -> {"type", "choices",
/// "nullable", "default", "doc"}.
pub fn schema_dict<'py, T: OptionSet>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for f in fields::<T>()? {
        let e = PyDict::new(py);
        e.set_item("type", f.kind.python())?;
        match &f.kind {
            Kind::Choice(c) => e.set_item("choices", c.clone())?,
            _ => e.set_item("choices", py.None())?,
        }
        if let Kind::Integer { min: Some(m) } = f.kind {
            e.set_item("minimum", m)?;
        }
        e.set_item("nullable", f.nullable)?;
        e.set_item("default", json_to_py(py, &f.default)?)?;
        e.set_item("doc", &f.doc)?;
        d.set_item(&f.name, e)?;
    }
    Ok(d)
}

impl OptionSet for ControllerConfig {
    const GROUP: &'static str = "controller";
    fn check(&self) -> cspr_core::Result<()> {
        self.validate()
    }
}

impl OptionSet for SimOptions {
    const GROUP: &'static str = "simulation";
    fn check(&self) -> cspr_core::Result<()> {
        self.validate()
    }
}

/// Every option set: group name and schema dict (a set added here is listed
/// by `option_schema()`, the stub and docs/options.md).
type SchemaFn = for<'py> fn(Python<'py>) -> PyResult<Bound<'py, PyDict>>;
const GROUPS: &[(&str, SchemaFn)] = &[
    (ControllerConfig::GROUP, schema_dict::<ControllerConfig>),
    (SimOptions::GROUP, schema_dict::<SimOptions>),
    (
        cspr_core::ModelError::GROUP,
        schema_dict::<cspr_core::ModelError>,
    ),
    (
        cspr_core::PlannerOptions::GROUP,
        schema_dict::<cspr_core::PlannerOptions>,
    ),
];

/// The option sets and their fields, from the core's schema: a dict group
/// -> field -> {"type": "float" | "int" | "bool" | "str", "choices": list
/// or None, "nullable", "default", "doc"} (and "minimum" for integers).
#[pyfunction]
pub fn option_schema(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    for (group, schema) in GROUPS {
        d.set_item(*group, schema(py)?)?;
    }
    Ok(d)
}

impl OptionSet for cspr_core::ModelError {
    const GROUP: &'static str = "model_error";
    fn check(&self) -> cspr_core::Result<()> {
        self.validate()
    }
}
