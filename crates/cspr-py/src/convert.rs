//! numpy in and out: argument parsing with shape and finiteness checks,
//! broadcasting of single values against batches, and row-by-row evaluation.
//!
//! Every vector argument is a single `(4,)` or a batch `(N, 4)`; every scalar
//! argument (payload) a float or `(N,)`. Single arguments broadcast against
//! batched ones; batched arguments must agree on `N`. The result is single
//! when every argument is single, else it has the leading axis `N`.

use cspr_core::error::check_finite;
use cspr_core::model::{PoseVector, StructureMatrix, CABLES, DOF, PAIRS};
use cspr_core::nalgebra::{SVector, Vector3};
use cspr_core::{Error, Result};
use numpy::{AllowTypeChange, PyArrayDyn, PyArrayLikeDyn, PyArrayMethods};
use pyo3::exceptions::{PyMemoryError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::PyFloat;

use crate::errors::{at_row, invalid_input, to_py};
use crate::guard::{attached, detached};

/// Number of rows of a batch; `None` for a single value.
pub type Rows = Option<usize>;

/// A check of one number, as the core's `check_*` helpers: `(field, value)`.
pub type Check = fn(&str, f64) -> Result<f64>;

/// A parsed argument: one value, or one per row.
#[derive(Debug, Clone)]
pub struct Arg<T> {
    /// The argument's name, for error messages.
    pub name: &'static str,
    data: Vec<T>,
    rows: Rows,
}

impl<T: Copy> Arg<T> {
    /// The same value for every row.
    pub fn single(name: &'static str, value: T) -> Self {
        Arg {
            name,
            data: vec![value],
            rows: None,
        }
    }

    /// The value for row `k` (the single value when not batched).
    #[inline]
    pub fn at(&self, k: usize) -> T {
        self.data[if self.rows.is_some() { k } else { 0 }]
    }

    /// `(name, rows)`, for [`common_rows`].
    pub fn shape(&self) -> (&'static str, Rows) {
        (self.name, self.rows)
    }
}

/// Values copied between two checks for Ctrl-C while an argument is read.
pub const SIGNAL_CHECK_EVERY: usize = 1 << 16;

/// Most nested list entries checked one by one by [`check_numeric`]
/// (larger lists are checked through the array numpy makes of them).
const LIST_CHECK_LIMIT: usize = 1 << 16;

/// A `TypeError` naming the argument: `ob` is not a real number.
fn not_a_number(name: &str, ob: &Bound<'_, PyAny>, what: &str) -> PyErr {
    let shown = ob
        .repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "?".into());
    let shown: String = shown.chars().take(80).collect();
    PyTypeError::new_err(format!(
        "{name} must be a real number or an array of real numbers (int or float), got {what} {shown}"
    ))
}

/// Checks that `ob` holds real numbers only: Python ints (not bools) and
/// floats, numpy arrays and scalars of an integer or float dtype, and
/// (nested) lists and tuples of them. Strings (even numeric ones), bools,
/// complex numbers, datetimes, object arrays and masked arrays are refused
/// with a `TypeError` naming the argument: none of them is silently
/// converted.
pub fn check_numeric(name: &str, ob: &Bound<'_, PyAny>) -> PyResult<()> {
    let mut budget = LIST_CHECK_LIMIT;
    check_numeric_in(name, ob, &mut budget)
}

fn check_numeric_in(name: &str, ob: &Bound<'_, PyAny>, budget: &mut usize) -> PyResult<()> {
    use pyo3::types::{PyBool, PyInt, PyList, PyTuple};
    if ob.is_instance_of::<PyBool>() {
        return Err(not_a_number(name, ob, "a bool"));
    }
    if ob.is_exact_instance_of::<PyFloat>() || ob.is_exact_instance_of::<PyInt>() {
        return Ok(());
    }
    let py = ob.py();
    let numpy = py.import("numpy")?;
    if ob.is_instance(&numpy.getattr("ma")?.getattr("MaskedArray")?)? {
        return Err(not_a_number(
            name,
            ob,
            "a masked array (pass its data with .filled() or .compressed())",
        ));
    }
    if ob.is_instance_of::<PyList>() || ob.is_instance_of::<PyTuple>() {
        if *budget > 0 {
            for item in ob.try_iter()? {
                *budget = budget.saturating_sub(1);
                check_numeric_in(name, &item?, budget)?;
            }
            return Ok(());
        }
    } else if let Ok(dtype) = ob.getattr("dtype") {
        // A numpy array or scalar.
        let kind: String = dtype.getattr("kind")?.extract()?;
        return match kind.as_str() {
            "f" | "i" | "u" => Ok(()),
            _ => Err(not_a_number(name, ob, &format!("dtype {}", dtype.str()?))),
        };
    } else if ob.is_instance_of::<PyFloat>() || ob.is_instance_of::<PyInt>() {
        return Ok(());
    } else if !ob.hasattr("__array__")? && !ob.hasattr("__array_interface__")? {
        let type_name = ob.get_type().name()?.to_string();
        return Err(not_a_number(name, ob, &format!("a {type_name}")));
    }
    // A long list, or another array-like: check the array numpy makes.
    let array = numpy.call_method1("asarray", (ob,))?;
    check_numeric_in(name, &array, budget)
}

/// The array behind `ob`, as float64, or an error naming the argument.
pub(crate) fn read_array<'py>(
    name: &str,
    ob: &Bound<'py, PyAny>,
) -> PyResult<PyArrayLikeDyn<'py, f64, AllowTypeChange>> {
    if ob.is_none() {
        return Err(PyTypeError::new_err(format!(
            "{name} must be an array of floats, got None"
        )));
    }
    check_numeric(name, ob)?;
    ob.extract().map_err(|e: PyErr| {
        if e.is_instance_of::<PyMemoryError>(ob.py()) {
            e
        } else {
            invalid_input(name, format!("{name} must be an array of floats: {e}"))
        }
    })
}

/// An empty vector with room for `n` values, or a `MemoryError` naming
/// `name` (never the abort of a failed allocation).
pub fn try_vec<T>(name: &str, n: usize) -> PyResult<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| {
        PyMemoryError::new_err(format!(
            "{name}: cannot allocate {n} values ({:.3e} bytes)",
            n as f64 * std::mem::size_of::<T>() as f64
        ))
    })?;
    Ok(v)
}

/// A new float64 numpy array of `shape`, uninitialised, allocated by numpy
/// (a `MemoryError` naming `name` when it cannot be).
pub fn numpy_empty<'py>(
    py: Python<'py>,
    name: &str,
    shape: &[usize],
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let shape = pyo3::types::PyTuple::new(py, shape)?;
    let a = py
        .import("numpy")?
        .call_method1("empty", (shape,))
        .map_err(|e| {
            if e.is_instance_of::<PyMemoryError>(py) {
                PyMemoryError::new_err(format!("{name}: {e}"))
            } else {
                e
            }
        })?;
    Ok(a.cast_into::<PyArrayDyn<f64>>()?)
}

/// A real number argument (`float` or `int`, or a numpy scalar of a float
/// or integer dtype): a bool, a string, a complex number is refused with a
/// `TypeError` naming the argument (unlike a plain `f64` argument, which
/// takes `True` as 1.0).
///
/// As a `#[pyfunction]` argument (`payload: Real`, default `Real::of(0.0)`)
/// a wrong type is a `TypeError` that pyo3 prefixes with the argument's
/// name; an int beyond the float range is kept until [`Real::named`] gives
/// the value, whose `InvalidInputError` names the argument.
#[derive(Debug, Clone, PartialEq)]
pub struct Real {
    value: f64,
    /// The repr of an int beyond the float range, if it was one.
    too_large: Option<String>,
}

impl Real {
    /// The argument with value `value` (a signature's default).
    pub const fn of(value: f64) -> Self {
        Self {
            value,
            too_large: None,
        }
    }

    /// The value of the argument `name`: an int that was beyond the float
    /// range is an `InvalidInputError` naming it.
    pub fn named(&self, name: &str) -> PyResult<f64> {
        match &self.too_large {
            None => Ok(self.value),
            Some(shown) => Err(too_large_for_a_float(name, shown)),
        }
    }

    /// Parses the argument `name`.
    pub fn parse(name: &str, ob: &Bound<'_, PyAny>) -> PyResult<f64> {
        if ob
            .getattr("shape")
            .is_ok_and(|s| !s.is_none() && s.len().unwrap_or(0) > 0)
        {
            return Err(not_a_number(name, ob, "an array"));
        }
        check_numeric(name, ob)?;
        ob.extract::<f64>()
            .map_err(|_| too_large_for_a_float(name, &shown(ob)))
    }
}

/// `repr(value)`, for messages.
pub fn repr(value: &Bound<'_, PyAny>) -> String {
    value
        .repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "?".into())
}

/// The first 40 characters of `ob`'s repr, for a message.
fn shown(ob: &Bound<'_, PyAny>) -> String {
    repr(ob).chars().take(40).collect()
}

fn too_large_for_a_float(name: &str, shown: &str) -> PyErr {
    invalid_input(
        name,
        format!("{name} = {shown}... is too large for a float (beyond 1.8e308)"),
    )
}

/// A real-number argument `name` ([`Real::parse`]), `None` giving `default`.
pub fn real_or(name: &str, ob: Option<&Bound<'_, PyAny>>, default: f64) -> PyResult<f64> {
    match ob {
        Some(ob) if !ob.is_none() => Real::parse(name, ob),
        _ => Ok(default),
    }
}

impl<'py> FromPyObject<'_, 'py> for Real {
    type Error = PyErr;

    fn extract(ob: pyo3::Borrowed<'_, 'py, PyAny>) -> PyResult<Self> {
        let ob = ob.to_owned();
        match Real::parse("the argument", &ob) {
            Ok(value) => Ok(Real::of(value)),
            // Not a TypeError: the type was right, the value too large; it
            // is reported by `named`, with the argument's name.
            Err(e) if !e.is_instance_of::<PyTypeError>(ob.py()) => Ok(Real {
                value: f64::NAN,
                too_large: Some(shown(&ob)),
            }),
            Err(e) => Err(e),
        }
    }
}

/// An integer argument: a Python int or a numpy integer, not a bool (nor a
/// float, even a whole one).
///
/// As a `#[pyfunction]` argument it works as [`Real`] does: an int beyond
/// 64 bits is reported by [`Integer::named`], with the argument's name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Integer {
    value: i64,
    out_of_range: Option<String>,
}

impl Integer {
    /// The argument with value `value` (a signature's default).
    pub const fn of(value: i64) -> Self {
        Self {
            value,
            out_of_range: None,
        }
    }

    /// The value of the argument `name`: an int beyond 64 bits is an
    /// `InvalidInputError` naming it.
    pub fn named(&self, name: &str) -> PyResult<i64> {
        match &self.out_of_range {
            None => Ok(self.value),
            Some(shown) => Err(out_of_range(name, shown)),
        }
    }

    /// The value of the argument `name` as a count (>= 0).
    pub fn count(&self, name: &str) -> PyResult<usize> {
        let v = self.named(name)?;
        usize::try_from(v).map_err(|_| invalid_input(name, format!("{name} = {v} must be >= 0")))
    }

    /// Parses the integer argument `name` (a Python int or a numpy integer,
    /// not a bool or a float); the errors name it.
    pub fn parse(name: &str, ob: &Bound<'_, PyAny>) -> PyResult<i64> {
        Self::extract_named(name, ob)?.named(name)
    }

    /// The argument `name`: a TypeError unless an integer; one beyond 64
    /// bits is kept for [`Integer::named`].
    fn extract_named(name: &str, ob: &Bound<'_, PyAny>) -> PyResult<Self> {
        let shown = || shown(ob);
        let integral = !ob.is_instance_of::<pyo3::types::PyBool>()
            && (ob.is_instance_of::<pyo3::types::PyInt>()
                || ob
                    .getattr("dtype")
                    .and_then(|d| d.getattr("kind"))
                    .and_then(|k| k.extract::<String>())
                    .is_ok_and(|k| k == "i" || k == "u"));
        if !integral {
            return Err(PyTypeError::new_err(format!(
                "{name} must be an integer (not a bool or a float), got {}",
                shown()
            )));
        }
        Ok(match ob.extract::<i64>() {
            Ok(value) => Integer::of(value),
            Err(_) => Integer {
                value: 0,
                out_of_range: Some(shown()),
            },
        })
    }
}

fn out_of_range(name: &str, shown: &str) -> PyErr {
    invalid_input(
        name,
        format!("{name} = {shown}... is out of range (beyond 64 bits)"),
    )
}

impl<'py> FromPyObject<'_, 'py> for Integer {
    type Error = PyErr;

    fn extract(ob: pyo3::Borrowed<'_, 'py, PyAny>) -> PyResult<Self> {
        Integer::extract_named("the argument", &ob.to_owned())
    }
}

/// A `(n,)` argument of indices >= 0: a list or an array of an integer
/// dtype (a float, bool or other dtype is a TypeError naming `name`; a
/// negative entry an InvalidInputError naming `name[k]`). The length is
/// checked from the shape before anything is copied.
pub fn indices(name: &str, ob: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<usize>> {
    use numpy::PyUntypedArrayMethods;
    let numpy = ob.py().import("numpy")?;
    let array = numpy.call_method1("asarray", (ob,))?;
    let kind: String = array.getattr("dtype")?.getattr("kind")?.extract()?;
    if kind != "i" && kind != "u" {
        return Err(PyTypeError::new_err(format!(
            "{name} must be integers (a list of ints or an integer array), got dtype {}",
            array.getattr("dtype")?.str()?
        )));
    }
    let array: numpy::PyArrayLike1<'_, i64, AllowTypeChange> = array
        .extract()
        .map_err(|e| invalid_input(name, format!("{name} must be a 1-D array of integers: {e}")))?;
    if array.len() != n {
        return Err(invalid_input(
            name,
            format!(
                "{name} has {} entries but the reference has {n} rows",
                array.len()
            ),
        ));
    }
    let mut out = try_vec(name, n)?;
    for (k, &v) in array.as_array().iter().enumerate() {
        out.push(usize::try_from(v).map_err(|_| {
            to_py(Error::InvalidArgument {
                field: format!("{name}[{k}]"),
                value: v.to_string(),
                reason: "must be >= 0".into(),
            })
        })?);
    }
    Ok(out)
}

fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Parses `ob` as one value of `width` numbers (`width = 0`: a scalar) or a
/// batch of them, checking every number with `check`; a failing number is
/// named `name[i]`, `name[k, i]` or `name[k]`.
pub(crate) fn parse<'py>(
    name: &'static str,
    ob: &Bound<'py, PyAny>,
    width: usize,
    check: Check,
) -> PyResult<(Vec<f64>, Rows)> {
    parse_at_most(name, ob, width, check, usize::MAX)
}

/// [`parse`], refusing more than `limit` numbers from the shape, before
/// anything is copied (`TooLarge` naming `name`).
pub(crate) fn parse_at_most<'py>(
    name: &'static str,
    ob: &Bound<'py, PyAny>,
    width: usize,
    check: Check,
    limit: usize,
) -> PyResult<(Vec<f64>, Rows)> {
    let array = read_array(name, ob)?;
    let view = array.as_array();
    if view.len() > limit {
        return Err(to_py(Error::TooLarge {
            field: name.into(),
            value: format!("an array of shape {}", shape_text(view.shape())),
            size: view.len() as f64,
            limit: limit as f64,
            unit: "values",
        }));
    }
    let rows = match (view.shape(), width) {
        ([], 0) => None,
        ([n], 0) => Some(*n),
        ([w], _) if *w == width => None,
        ([n, w], _) if *w == width => Some(*n),
        (s, _) => {
            let expected = if width == 0 {
                "be a float or have shape (N,)".to_string()
            } else {
                format!("have shape ({width},) or (N, {width})")
            };
            return Err(invalid_input(
                name,
                format!("{name} must {expected}, got {}", shape_text(s)),
            ));
        }
    };
    let mut data = try_vec(name, view.len())?;
    let copy = |values: &mut dyn Iterator<Item = f64>, data: &mut Vec<f64>| {
        let py = ob.py();
        for (i, v) in values.enumerate() {
            // A long copy answers Ctrl-C too (the GIL is held here).
            if i % SIGNAL_CHECK_EVERY == 0 {
                py.check_signals()?;
            }
            if let Err(e) = check(name, v) {
                let field = match (rows, width) {
                    (None, 0) => name.to_string(),
                    (Some(_), 0) => format!("{name}[{i}]"),
                    (None, w) => format!("{name}[{}]", i % w),
                    (Some(_), w) => format!("{name}[{}, {}]", i / w, i % w),
                };
                return Err(to_py(check(&field, v).err().unwrap_or(e)));
            }
            data.push(v);
        }
        Ok(())
    };
    // The same order (row-major) on every path; a contiguous array is read
    // as a slice and a strided one (a broadcast, a transpose) with its fixed
    // number of dimensions, both many times faster than a dynamic-dimension
    // iterator.
    if let Some(slice) = view.as_slice() {
        copy(&mut slice.iter().copied(), &mut data)?;
    } else if let Ok(v) = view.view().into_dimensionality::<numpy::ndarray::Ix1>() {
        copy(&mut v.iter().copied(), &mut data)?;
    } else if let Ok(v) = view.view().into_dimensionality::<numpy::ndarray::Ix2>() {
        copy(&mut v.iter().copied(), &mut data)?;
    } else {
        copy(&mut view.iter().copied(), &mut data)?;
    }
    Ok((data, rows))
}

/// One `(n,)` argument `name` of real numbers (a list, a tuple, an array
/// of any integer or float dtype) with finite entries, `n` known only at
/// run time (a general robot's DOF, cables or winches); a batch is
/// refused, and every error names `name`.
pub fn single_dyn(name: &'static str, ob: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<f64>> {
    let (v, rows) = parse(name, ob, n, check_finite)?;
    if rows.is_some() {
        return Err(invalid_input(
            name,
            format!("{name} must have shape ({n},), not a batch"),
        ));
    }
    Ok(v)
}

/// A `(L,)` or `(N, L)` argument with finite entries: a vector of `L`
/// entries (a pose, a pose rate, pair tensions, drum torques or angles:
/// `L` is their size, [`DOF`] or [`PAIRS`]), one or a batch of `N`.
pub fn vector<const L: usize>(
    name: &'static str,
    ob: &Bound<'_, PyAny>,
) -> PyResult<Arg<SVector<f64, L>>> {
    let (flat, rows) = parse(name, ob, L, check_finite)?;
    let data = flat
        .chunks_exact(L)
        .map(SVector::<f64, L>::from_column_slice)
        .collect();
    Ok(Arg { name, data, rows })
}

/// Like [`vector`], `None` giving `default` for every row.
pub fn vector_or<const L: usize>(
    name: &'static str,
    ob: Option<&Bound<'_, PyAny>>,
    default: SVector<f64, L>,
) -> PyResult<Arg<SVector<f64, L>>> {
    match ob {
        Some(ob) if !ob.is_none() => vector(name, ob),
        _ => Ok(Arg::single(name, default)),
    }
}

/// A float or `(N,)` argument, each entry passing `check` (e.g. the core's
/// `check_non_negative`).
pub fn scalar(name: &'static str, ob: &Bound<'_, PyAny>, check: Check) -> PyResult<Arg<f64>> {
    let (data, rows) = parse(name, ob, 0, check)?;
    Ok(Arg { name, data, rows })
}

/// Like [`scalar`], `None` giving `default`.
pub fn scalar_or(
    name: &'static str,
    ob: Option<&Bound<'_, PyAny>>,
    default: f64,
    check: Check,
) -> PyResult<Arg<f64>> {
    match ob {
        Some(ob) => scalar(name, ob, check),
        None => Ok(Arg::single(name, default)),
    }
}

/// The common number of rows of the arguments: `None` if all are single,
/// else the `N` that every batched argument shares.
pub fn common_rows(shapes: &[(&'static str, Rows)]) -> PyResult<Rows> {
    let mut common: Option<(&str, usize)> = None;
    for &(name, rows) in shapes {
        match (common, rows) {
            (_, None) => {}
            (None, Some(n)) => common = Some((name, n)),
            (Some((first, m)), Some(n)) if m != n => {
                return Err(invalid_input(
                    name,
                    format!("{first} has {m} rows but {name} has {n}: batched arguments must have the same N"),
                ))
            }
            _ => {}
        }
    }
    Ok(common.map(|(_, n)| n))
}

/// Evaluates `f` for every row (once when `rows` is `None`), without the
/// GIL for batches. The first error is raised with its row.
pub fn map_rows<T, F>(py: Python<'_>, rows: Rows, f: F) -> PyResult<Vec<T>>
where
    T: Send,
    F: Fn(usize) -> Result<T> + Sync,
{
    let n = rows.unwrap_or(1);
    let mut out = try_vec::<T>("the result", n)?;
    let run = || {
        for k in 0..n {
            cspr_core::interrupt::poll(k, "a batch of rows").map_err(|e| (k, e))?;
            out.push(f(k).map_err(|e| (k, e))?);
        }
        Ok::<_, (usize, Error)>(out)
    };
    let out = if rows.is_some() {
        detached(py, run)?
    } else {
        attached(py, run)?
    };
    out.map_err(|(k, e)| at_row(e, rows.map(|_| k)))
}

/// A value that becomes a float64 array of shape [`Item::SHAPE`].
pub trait Item {
    /// Shape of one value (`[]` for a scalar).
    const SHAPE: &'static [usize];
    /// Number of entries (the product of [`Item::SHAPE`]).
    const LEN: usize;
    /// Writes the `LEN` entries in row-major (C) order.
    fn write(&self, out: &mut [f64]);
    /// `true` if every entry is finite.
    fn all_finite(&self) -> bool;
}

impl Item for f64 {
    const SHAPE: &'static [usize] = &[];
    const LEN: usize = 1;
    fn write(&self, out: &mut [f64]) {
        out[0] = *self;
    }
    fn all_finite(&self) -> bool {
        self.is_finite()
    }
}

impl<const L: usize> Item for SVector<f64, L> {
    const SHAPE: &'static [usize] = &[L];
    const LEN: usize = L;
    fn write(&self, out: &mut [f64]) {
        out.copy_from_slice(self.as_slice());
    }
    fn all_finite(&self) -> bool {
        self.iter().all(|v| v.is_finite())
    }
}

impl Item for StructureMatrix {
    const SHAPE: &'static [usize] = &[DOF, PAIRS];
    const LEN: usize = DOF * PAIRS;
    fn write(&self, out: &mut [f64]) {
        for i in 0..DOF {
            for j in 0..PAIRS {
                out[PAIRS * i + j] = self[(i, j)];
            }
        }
    }
    fn all_finite(&self) -> bool {
        self.iter().all(|v| v.is_finite())
    }
}

/// Four 3-vectors (one per cable pair): shape (4, 3).
impl Item for [Vector3<f64>; PAIRS] {
    const SHAPE: &'static [usize] = &[PAIRS, 3];
    const LEN: usize = 3 * PAIRS;
    fn write(&self, out: &mut [f64]) {
        for (i, v) in self.iter().enumerate() {
            out[3 * i..3 * i + 3].copy_from_slice(v.as_slice());
        }
    }
    fn all_finite(&self) -> bool {
        self.iter().flatten().all(|v| v.is_finite())
    }
}

/// Eight cable values by pair, `[upper, lower]`: shape (4, 2).
impl Item for [[f64; 2]; PAIRS] {
    const SHAPE: &'static [usize] = &[PAIRS, 2];
    const LEN: usize = CABLES;
    fn write(&self, out: &mut [f64]) {
        for (o, v) in out.iter_mut().zip(self.iter().flatten()) {
            *o = *v;
        }
    }
    fn all_finite(&self) -> bool {
        self.iter().flatten().all(|v| v.is_finite())
    }
}

/// `value` if it is finite, else [`Error::Singular`] naming `what` at pose `q`
/// (e.g. a zero cable length): a finite input must never give a NaN result.
pub fn finite<T: Item>(what: &'static str, q: &PoseVector, value: T) -> Result<T> {
    if value.all_finite() {
        Ok(value)
    } else {
        Err(Error::Singular {
            what,
            q: (*q).into(),
        })
    }
}

/// The values as a numpy array with the leading axis `N` for a batch (a
/// Python float for a single scalar), written straight into the array
/// numpy allocates (a `MemoryError` when it cannot).
pub fn to_numpy<'py, T: Item>(
    py: Python<'py>,
    rows: Rows,
    items: &[T],
) -> PyResult<Bound<'py, PyAny>> {
    let mut one = [0.0];
    if rows.is_none() && T::SHAPE.is_empty() {
        items[0].write(&mut one);
        return Ok(PyFloat::new(py, one[0]).into_any());
    }
    let array = output::<T>(py, rows)?;
    {
        let mut rw = array.readwrite();
        let flat = rw.as_slice_mut()?;
        for (item, out) in items.iter().zip(flat.chunks_exact_mut(T::LEN.max(1))) {
            item.write(out);
        }
    }
    Ok(array.into_any())
}

/// The uninitialised output array of `rows` items of `T`.
pub fn output<'py, T: Item>(py: Python<'py>, rows: Rows) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let shape: Vec<usize> = rows.into_iter().chain(T::SHAPE.iter().copied()).collect();
    numpy_empty(py, "the result", &shape)
}

/// Finds the common rows of `shapes`, evaluates `f` per row (without the
/// GIL for batches, interruptible) and writes each result straight into the
/// numpy array of the result, allocated first (no copy of the rows).
pub fn evaluate<'py, T, F>(
    py: Python<'py>,
    shapes: &[(&'static str, Rows)],
    f: F,
) -> PyResult<Bound<'py, PyAny>>
where
    T: Item + Send,
    F: Fn(usize) -> Result<T> + Sync,
{
    let rows = common_rows(shapes)?;
    let Some(n) = rows else {
        let out = map_rows(py, rows, f)?;
        return to_numpy(py, rows, &out);
    };
    let array = output::<T>(py, rows)?;
    {
        let mut rw = array.readwrite();
        let flat = rw.as_slice_mut()?;
        let run = || {
            for (k, out) in (0..n).zip(flat.chunks_exact_mut(T::LEN)) {
                cspr_core::interrupt::poll(k, "a batch of rows").map_err(|e| (k, e))?;
                f(k).map_err(|e| (k, e))?.write(out);
            }
            Ok::<_, (usize, Error)>(())
        };
        detached(py, run)?.map_err(|(k, e)| at_row(e, Some(k)))?;
    }
    Ok(array.into_any())
}
