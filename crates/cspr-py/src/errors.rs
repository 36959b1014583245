//! The Python exception hierarchy and the mapping from [`cspr_core::Error`].
//!
//! ```text
//! CsprError(Exception)
//! |-- InvalidInputError(CsprError, ValueError)   bad numbers, geometry, poses, shapes
//! |   `-- ParseError(InvalidInputError)          bad TOML / JSON documents
//! |-- SingularError(CsprError)                   singular or ill-conditioned matrix at a pose
//! |-- ConvergenceError(CsprError)                forward kinematics did not converge
//! |-- InfeasibleError(CsprError)                 no cable tensions within bounds hold the wrench
//! |-- InternalError(CsprError)                   a bug: a Rust panic caught at the boundary
//! |-- BusyError(CsprError, RuntimeError)         an object in use by another thread
//! `-- FileError(CsprError, OSError)              a file could not be read or written
//!     |-- MissingFileError(FileError, FileNotFoundError)
//!     `-- ExistingFileError(FileError, FileExistsError)
//! ```
//!
//! The message of every exception is the Rust error's message. Where the
//! error names a field or argument, the exception has it as `field`; an error
//! in row `k` of a batch has `row = k`. An `InfeasibleError` also has
//! `margin` (N, < 0) and `method`, and for a reference refused before a
//! run (`cspr.track` of a CableRobot) `pose` (`method` None).

use cspr_core::Error;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

/// One exception class of the hierarchy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// `CsprError`, the base.
    Cspr,
    /// `InvalidInputError`.
    InvalidInput,
    /// `ParseError`.
    Parse,
    /// `SingularError`.
    Singular,
    /// `ConvergenceError`.
    Convergence,
    /// `InfeasibleError`.
    Infeasible,
    /// `FileError`.
    File,
    /// `MissingFileError`.
    MissingFile,
    /// `ExistingFileError`.
    ExistingFile,
    /// `InternalError`.
    Internal,
    /// `BusyError`.
    Busy,
}

/// A parent class: one of ours or a Python builtin.
enum Base {
    Own(Kind),
    Builtin(&'static str),
}

impl Kind {
    /// Every class, parents before children.
    pub const ALL: [Kind; 11] = [
        Kind::Cspr,
        Kind::InvalidInput,
        Kind::Parse,
        Kind::Singular,
        Kind::Convergence,
        Kind::Infeasible,
        Kind::File,
        Kind::MissingFile,
        Kind::ExistingFile,
        Kind::Internal,
        Kind::Busy,
    ];

    fn name(self) -> &'static str {
        match self {
            Kind::Cspr => "CsprError",
            Kind::InvalidInput => "InvalidInputError",
            Kind::Parse => "ParseError",
            Kind::Singular => "SingularError",
            Kind::Convergence => "ConvergenceError",
            Kind::Infeasible => "InfeasibleError",
            Kind::File => "FileError",
            Kind::MissingFile => "MissingFileError",
            Kind::ExistingFile => "ExistingFileError",
            Kind::Internal => "InternalError",
            Kind::Busy => "BusyError",
        }
    }

    fn bases(self) -> &'static [Base] {
        match self {
            Kind::Cspr => &[Base::Builtin("Exception")],
            Kind::InvalidInput => &[Base::Own(Kind::Cspr), Base::Builtin("ValueError")],
            Kind::Parse => &[Base::Own(Kind::InvalidInput)],
            Kind::Singular | Kind::Convergence | Kind::Infeasible | Kind::Internal => {
                &[Base::Own(Kind::Cspr)]
            }
            Kind::File => &[Base::Own(Kind::Cspr), Base::Builtin("OSError")],
            Kind::MissingFile => &[Base::Own(Kind::File), Base::Builtin("FileNotFoundError")],
            Kind::Busy => &[Base::Own(Kind::Cspr), Base::Builtin("RuntimeError")],
            Kind::ExistingFile => &[Base::Own(Kind::File), Base::Builtin("FileExistsError")],
        }
    }

    fn doc(self) -> &'static str {
        match self {
            Kind::Cspr => "Base class of every cspr error.",
            Kind::InvalidInput => {
                "Bad input: a non-finite, non-positive or negative number, a wrong array shape, \
                 degenerate geometry, a pose outside the frame. Also a ValueError."
            }
            Kind::Parse => {
                "A TOML or JSON document could not be parsed or has a bad or missing key."
            }
            Kind::Singular => {
                "A matrix is singular or ill-conditioned at the given pose: the structure \
                 matrix's reciprocal condition number (1-norm) is below 1e-8 (e.g. every cable \
                 horizontal), a cable is shorter than 1e-6 m, or the result is not finite."
            }
            Kind::Convergence => {
                "An iteration (forward kinematics, an equilibrium, a tension-distribution \
                 solver) did not converge."
            }
            Kind::Infeasible => {
                "No cable tensions within their bounds hold the wrench at this pose (or the \
                 closed-form method found none). `margin` (N, < 0) says how far from \
                 feasible, `method` names the tension-distribution method."
            }
            Kind::File => "A file could not be read or written. Also an OSError.",
            Kind::MissingFile => "The file does not exist. Also a FileNotFoundError.",
            Kind::ExistingFile => {
                "The file exists and overwriting was not asked for. Also a FileExistsError."
            }
            Kind::Busy => {
                "The object is in use by another thread (for example an ElasticPlant during \
                 its step()): use one per thread. Also a RuntimeError."
            }
            Kind::Internal => {
                "A bug in cspr (a Rust panic, caught before it reached Python): internal error, \
                 please report it with the message."
            }
        }
    }

    /// The class for a core error. `Error` is non-exhaustive: a variant added
    /// later maps to the base class until it gets its own.
    pub fn of(e: &Error) -> Kind {
        match e {
            Error::NonFinite { .. }
            | Error::NonPositive { .. }
            | Error::Negative { .. }
            | Error::InvalidArgument { .. }
            | Error::CoincidentAnchors { .. }
            | Error::NotParallelogram { .. }
            | Error::YawUncontrollable { .. }
            | Error::OutsideFrame { .. }
            | Error::TooLarge { .. }
            | Error::NonFiniteResult { .. }
            | Error::NonUnitQuaternion { .. }
            | Error::TimestepTooLarge { .. }
            | Error::WrongSize { .. } => Kind::InvalidInput,
            Error::NoEquilibrium { .. } => Kind::Convergence,
            Error::Parse { .. } | Error::Import { .. } => Kind::Parse,
            Error::Singular { .. }
            | Error::IllConditioned { .. }
            | Error::ZeroLengthCable { .. }
            | Error::CableTooShort { .. }
            | Error::RankDeficient { .. } => Kind::Singular,
            Error::NoConvergence { .. }
            | Error::PoseNoConvergence { .. }
            | Error::SolverFailed { .. } => Kind::Convergence,
            Error::Infeasible { .. } | Error::WrenchInfeasible { .. } => Kind::Infeasible,
            Error::Io { .. } => Kind::File,
            _ => Kind::Cspr,
        }
    }

    /// The Python class, created on first use.
    pub fn class(self, py: Python<'_>) -> PyResult<&Bound<'_, PyType>> {
        static CLASSES: [PyOnceLock<Py<PyType>>; Kind::ALL.len()] =
            [const { PyOnceLock::new() }; Kind::ALL.len()];
        CLASSES[self as usize]
            .get_or_try_init(py, || self.create(py))
            .map(|c| c.bind(py))
    }

    fn create(self, py: Python<'_>) -> PyResult<Py<PyType>> {
        let builtins = py.import("builtins")?;
        let mut bases = Vec::new();
        for base in self.bases() {
            bases.push(match base {
                Base::Own(k) => k.class(py)?.clone().into_any(),
                Base::Builtin(name) => builtins.getattr(*name)?,
            });
        }
        let ns = PyDict::new(py);
        ns.set_item("__module__", "cspr")?;
        ns.set_item("__doc__", self.doc())?;
        let class = builtins
            .getattr("type")?
            .call1((self.name(), PyTuple::new(py, bases)?, ns))?;
        Ok(class.cast_into::<PyType>()?.unbind())
    }
}

/// Adds every exception class to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    for kind in Kind::ALL {
        m.add(kind.name(), kind.class(m.py())?)?;
    }
    Ok(())
}

/// The field or argument an error names, if any.
fn field_of(e: &Error) -> Option<&str> {
    match e {
        Error::NonFinite { field, .. }
        | Error::NonPositive { field, .. }
        | Error::Negative { field, .. }
        | Error::InvalidArgument { field, .. }
        | Error::OutsideFrame { field, .. }
        | Error::TooLarge { field, .. }
        | Error::WrongSize { field, .. }
        | Error::NonUnitQuaternion { field, .. } => Some(field),
        Error::CoincidentAnchors { first, .. } => Some(first),
        _ => None,
    }
}

/// Builds an exception of class `kind` with `message` and the attributes
/// `field` and `row` (None when not known).
pub fn new_error(kind: Kind, message: String, field: Option<&str>, row: Option<usize>) -> PyErr {
    Python::attach(|py| {
        let build = || -> PyResult<PyErr> {
            let exc = kind.class(py)?.call1((message,))?;
            exc.setattr("field", field)?;
            exc.setattr("row", row)?;
            Ok(PyErr::from_value(exc))
        };
        build().unwrap_or_else(|e| e)
    })
}

/// The Python exception for a core error.
pub fn to_py(e: Error) -> PyErr {
    at_row(e, None)
}

/// The Python exception for a core error in row `row` of a batch (the
/// message then starts with `row k: `).
pub fn at_row(e: Error, row: Option<usize>) -> PyErr {
    if let Error::Interrupted { .. } = e {
        return pyo3::exceptions::PyKeyboardInterrupt::new_err(e.to_string());
    }
    let message = match row {
        Some(k) => format!("row {k}: {e}"),
        None => e.to_string(),
    };
    let err = new_error(Kind::of(&e), message, field_of(&e), row);
    let (method, margin, pose) = match e {
        Error::Infeasible { method, margin } => (Some(method), margin, None),
        Error::WrenchInfeasible { margin, pose, .. } => (None, margin, Some(pose)),
        _ => return err,
    };
    Python::attach(|py| {
        let exc = err.value(py);
        match exc
            .setattr("margin", margin)
            .and_then(|()| exc.setattr("method", method))
            .and_then(|()| exc.setattr("pose", pose))
        {
            Ok(()) => err.clone_ref(py),
            Err(e) => e,
        }
    })
}

/// A bad argument found by the bindings themselves (a wrong shape or type).
pub fn invalid_input(field: &str, message: String) -> PyErr {
    new_error(Kind::InvalidInput, message, Some(field), None)
}

/// The Python exception for a failed file operation on `path`: a
/// `MissingFileError`, an `ExistingFileError` or a `FileError`, with the
/// message of [`Error::Io`] and the `errno` of an `OSError`. (`filename` is
/// left unset: an `OSError` with a filename would replace the message.)
pub fn file_error(path: &std::path::Path, e: &std::io::Error) -> PyErr {
    let kind = match e.kind() {
        std::io::ErrorKind::NotFound => Kind::MissingFile,
        std::io::ErrorKind::AlreadyExists => Kind::ExistingFile,
        _ => Kind::File,
    };
    let message = Error::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
    .to_string();
    let err = new_error(kind, message, None, None);
    Python::attach(|py| {
        let exc = err.value(py);
        match exc.setattr("errno", e.raw_os_error()) {
            Ok(()) => err.clone_ref(py),
            Err(e) => e,
        }
    })
}
