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
    ob.extract()
        .map_err(|e| invalid_input(name, format!("{name} must be an array of floats: {e}")))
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
            .map(|k| f(k).map_err(|e| (k, e)))
            .collect::<std::result::Result<Vec<T>, (usize, Error)>>()
    };
    let out = if rows.is_some() {
        py.detach(run)
    } else {
        run()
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
