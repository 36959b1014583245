//! numpy in and out: argument parsing with shape and finiteness checks,
//! broadcasting of single values against batches, and row-by-row evaluation.
//!
//! Every vector argument is a single `(4,)` or a batch `(N, 4)`; every scalar
//! argument (payload) a float or `(N,)`. Single arguments broadcast against
//! batched ones; batched arguments must agree on `N`. The result is single
//! when every argument is single, else it has the leading axis `N`.

use cspr_core::error::check_finite;
use cspr_core::nalgebra::{Matrix4, Vector3, Vector4};
use cspr_core::{Error, Result};
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{AllowTypeChange, IntoPyArray, PyArrayLikeDyn};
use pyo3::exceptions::PyTypeError;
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
fn read_array<'py>(
    name: &str,
    ob: &Bound<'py, PyAny>,
) -> PyResult<PyArrayLikeDyn<'py, f64, AllowTypeChange>> {
    if ob.is_none() {
        return Err(PyTypeError::new_err(format!(
            "{name} must be an array of floats, got None"
        )));
    }
    check_numeric(name, ob)?;
    ob.extract()
        .map_err(|e| invalid_input(name, format!("{name} must be an array of floats: {e}")))
}

/// A real number argument (`float` or `int`, or a numpy scalar of a float
/// or integer dtype): a bool, a string, a complex number is refused with a
/// `TypeError` naming the argument (unlike a plain `f64` argument, which
/// takes `True` as 1.0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Real(pub f64);

impl Real {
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
    }
}

impl<'py> FromPyObject<'_, 'py> for Real {
    type Error = PyErr;

    fn extract(ob: pyo3::Borrowed<'_, 'py, PyAny>) -> PyResult<Self> {
        Real::parse("the argument", &ob.to_owned()).map(Real)
    }
}

/// An integer argument: a Python int or a numpy integer, not a bool (nor a
/// float, even a whole one).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Integer(pub i64);

impl<'py> FromPyObject<'_, 'py> for Integer {
    type Error = PyErr;

    fn extract(ob: pyo3::Borrowed<'_, 'py, PyAny>) -> PyResult<Self> {
        let ob = ob.to_owned();
        let integral = !ob.is_instance_of::<pyo3::types::PyBool>()
            && (ob.is_instance_of::<pyo3::types::PyInt>()
                || ob
                    .getattr("dtype")
                    .and_then(|d| d.getattr("kind"))
                    .and_then(|k| k.extract::<String>())
                    .is_ok_and(|k| k == "i" || k == "u"));
        if !integral {
            return Err(PyTypeError::new_err(format!(
                "expected an integer (not a bool or a float), got {}",
                ob.repr().map(|r| r.to_string()).unwrap_or_default()
            )));
        }
        ob.extract::<i64>().map(Integer).map_err(|_| {
            crate::errors::new_error(
                crate::errors::Kind::InvalidInput,
                format!(
                    "integer {} is out of range (beyond 64 bits)",
                    ob.repr().map(|r| r.to_string()).unwrap_or_default()
                ),
                None,
                None,
            )
        })
    }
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
    let array = read_array(name, ob)?;
    let view = array.as_array();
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
    let mut data = Vec::with_capacity(view.len());
    for (i, &v) in view.iter().enumerate() {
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
    Ok((data, rows))
}

/// A `(4,)` or `(N, 4)` argument with finite entries.
pub fn vec4(name: &'static str, ob: &Bound<'_, PyAny>) -> PyResult<Arg<Vector4<f64>>> {
    let (flat, rows) = parse(name, ob, 4, check_finite)?;
    let data = flat
        .chunks_exact(4)
        .map(Vector4::from_column_slice)
        .collect();
    Ok(Arg { name, data, rows })
}

/// Like [`vec4`], `None` giving `default` for every row.
pub fn vec4_or(
    name: &'static str,
    ob: Option<&Bound<'_, PyAny>>,
    default: Vector4<f64>,
) -> PyResult<Arg<Vector4<f64>>> {
    match ob {
        Some(ob) if !ob.is_none() => vec4(name, ob),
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
    let run = || {
        (0..rows.unwrap_or(1))
            .map(|k| {
                cspr_core::interrupt::poll(k, "a batch of rows").map_err(|e| (k, e))?;
                f(k).map_err(|e| (k, e))
            })
            .collect::<std::result::Result<Vec<T>, (usize, Error)>>()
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
    /// Appends the entries in row-major (C) order.
    fn write(&self, out: &mut Vec<f64>);
    /// `true` if every entry is finite.
    fn all_finite(&self) -> bool;
}

impl Item for f64 {
    const SHAPE: &'static [usize] = &[];
    fn write(&self, out: &mut Vec<f64>) {
        out.push(*self);
    }
    fn all_finite(&self) -> bool {
        self.is_finite()
    }
}

impl Item for Vector4<f64> {
    const SHAPE: &'static [usize] = &[4];
    fn write(&self, out: &mut Vec<f64>) {
        out.extend_from_slice(self.as_slice());
    }
    fn all_finite(&self) -> bool {
        self.iter().all(|v| v.is_finite())
    }
}

impl Item for Matrix4<f64> {
    const SHAPE: &'static [usize] = &[4, 4];
    fn write(&self, out: &mut Vec<f64>) {
        for i in 0..4 {
            out.extend(self.row(i).iter());
        }
    }
    fn all_finite(&self) -> bool {
        self.iter().all(|v| v.is_finite())
    }
}

/// Four 3-vectors (one per cable pair): shape (4, 3).
impl Item for [Vector3<f64>; 4] {
    const SHAPE: &'static [usize] = &[4, 3];
    fn write(&self, out: &mut Vec<f64>) {
        for v in self {
            out.extend_from_slice(v.as_slice());
        }
    }
    fn all_finite(&self) -> bool {
        self.iter().flatten().all(|v| v.is_finite())
    }
}

/// Eight cable values by pair, `[upper, lower]`: shape (4, 2).
impl Item for [[f64; 2]; 4] {
    const SHAPE: &'static [usize] = &[4, 2];
    fn write(&self, out: &mut Vec<f64>) {
        out.extend(self.iter().flatten());
    }
    fn all_finite(&self) -> bool {
        self.iter().flatten().all(|v| v.is_finite())
    }
}

/// `value` if it is finite, else [`Error::Singular`] naming `what` at pose `q`
/// (e.g. a zero cable length): a finite input must never give a NaN result.
pub fn finite<T: Item>(what: &'static str, q: &Vector4<f64>, value: T) -> Result<T> {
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
/// Python float for a single scalar).
pub fn to_numpy<'py, T: Item>(
    py: Python<'py>,
    rows: Rows,
    items: &[T],
) -> PyResult<Bound<'py, PyAny>> {
    if rows.is_none() && T::SHAPE.is_empty() {
        let mut one = Vec::with_capacity(1);
        items[0].write(&mut one);
        return Ok(PyFloat::new(py, one[0]).into_any());
    }
    let shape: Vec<usize> = rows.into_iter().chain(T::SHAPE.iter().copied()).collect();
    let mut flat = Vec::with_capacity(items.len() * T::SHAPE.iter().product::<usize>());
    for item in items {
        item.write(&mut flat);
    }
    let array = ArrayD::from_shape_vec(IxDyn(&shape), flat)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok(array.into_pyarray(py).into_any())
}

/// Parses nothing itself: finds the common rows of `shapes`, evaluates `f`
/// per row with [`map_rows`] and returns the result with [`to_numpy`].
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
    let out = map_rows(py, rows, f)?;
    to_numpy(py, rows, &out)
}
