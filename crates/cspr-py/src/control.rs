//! `cspr.tune_cascade_pd` and `cspr.CascadePD`: gains by eq (26) and the
//! feedforward + cascade PD controller's options; the `controller` argument
//! of the closed-loop functions. Also small argument helpers shared by the
//! other binding modules (`choice`, `keywords`, `float_option`,
//! `str_option`, `name_of` serve the planner's bindings until their options
//! parse through [`crate::schema`]).

use cspr_core::control::{CascadePd, Gains};
use cspr_core::error::{check_non_negative, check_positive};
use cspr_core::model::PairVector;
use cspr_core::nalgebra::SVector;
use cspr_core::{ControllerConfig, Damping, Error, Feedforward, MassModel, Robot};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{repr, to_numpy, vector, Check};
use crate::errors::{invalid_input, to_py};
use crate::results::Named;
use crate::robot::PyRobot;
use crate::schema;

/// Any Python object (an argument or a result).
pub type Obj<'py> = Bound<'py, PyAny>;

/// `value` as one of `choices` (name, value), or an InvalidInputError
/// naming `field` and listing the choices.
pub fn choice<T: Copy>(field: &str, value: &str, choices: &[(&str, T)]) -> PyResult<T> {
    choices
        .iter()
        .find(|(name, _)| *name == value)
        .map(|(_, v)| *v)
        .ok_or_else(|| {
            let list: Vec<String> = choices.iter().map(|(n, _)| format!("'{n}'")).collect();
            to_py(Error::InvalidArgument {
                field: field.into(),
                value: format!("'{value}'"),
                reason: format!("must be one of {}", list.join(", ")),
            })
        })
}

/// The name of `value` among `choices`.
pub fn name_of<T: PartialEq>(value: T, choices: &[(&'static str, T)]) -> &'static str {
    choices
        .iter()
        .find(|(_, v)| *v == value)
        .map_or("?", |(n, _)| n)
}

/// The keyword arguments in `kwargs` as (name, value), each name checked
/// against `allowed`: an unknown one raises TypeError naming it (as Python
/// does for a function's unknown keyword).
pub fn keywords<'py>(
    function: &str,
    kwargs: Option<&Bound<'py, PyDict>>,
    allowed: &[&str],
) -> PyResult<Vec<(String, Obj<'py>)>> {
    let mut out = Vec::new();
    if let Some(kw) = kwargs {
        for (k, v) in kw.iter() {
            let key: String = k.extract()?;
            if !allowed.contains(&key.as_str()) {
                return Err(PyTypeError::new_err(format!(
                    "{function}() got an unexpected keyword argument '{key}' (allowed: {})",
                    allowed.join(", ")
                )));
            }
            out.push((key, v));
        }
    }
    Ok(out)
}

/// A float option; a non-number raises InvalidInputError naming it.
pub fn float_option(field: &str, value: &Obj<'_>) -> PyResult<f64> {
    value.extract::<f64>().map_err(|_| {
        invalid_input(
            field,
            format!("`{field}` must be a number, got {}", repr(value)),
        )
    })
}

/// A string option; a non-string raises InvalidInputError naming it.
pub fn str_option(field: &str, value: &Obj<'_>) -> PyResult<String> {
    value.extract::<String>().map_err(|_| {
        invalid_input(
            field,
            format!("`{field}` must be a string, got {}", repr(value)),
        )
    })
}

/// A single (L,) argument with finite entries (a pose, a rate, a gain
/// vector, torques: `L` is their size).
pub fn single<const L: usize>(name: &'static str, ob: &Obj<'_>) -> PyResult<SVector<f64, L>> {
    let arg = vector::<L>(name, ob)?;
    if arg.shape().1.is_some() {
        return Err(invalid_input(
            name,
            format!("{name} must have shape ({L},), not a batch"),
        ));
    }
    Ok(arg.at(0))
}

/// A gain argument: a float for every motor (checked by `check`), or a
/// (4,) array.
fn gain(name: &'static str, ob: &Obj<'_>, check: Check) -> PyResult<PairVector> {
    use pyo3::types::{PyFloat, PyInt};
    let scalar = ob.is_instance_of::<PyInt>()
        || ob.is_instance_of::<PyFloat>()
        || ob
            .getattr("ndim")
            .is_ok_and(|d| d.extract::<usize>().is_ok_and(|n| n == 0));
    if scalar {
        let v = crate::convert::Real::parse(name, ob)?;
        Ok(PairVector::repeat(check(name, v).map_err(to_py)?))
    } else {
        single(name, ob)
    }
}

/// The tuning arguments `crossover` (rad/s, default 260) and
/// `phase_margin_deg` (degrees, default 72) as real numbers.
fn tuning(crossover: Option<&Obj<'_>>, phase_margin_deg: Option<&Obj<'_>>) -> PyResult<(f64, f64)> {
    Ok((
        crate::convert::real_or("crossover", crossover, 260.0)?,
        crate::convert::real_or("phase_margin_deg", phase_margin_deg, 72.0)?,
    ))
}

/// Gains of eq (26) for each motor of `robot`: `Gains(kp, kd)` (a named
/// tuple), each a (4,) array (N m/rad, N m s/rad).
#[pyfunction]
#[pyo3(signature = (robot, crossover = None, phase_margin_deg = None),
       text_signature = "(robot, crossover=260.0, phase_margin_deg=72.0)")]
pub fn tune_cascade_pd<'py>(
    py: Python<'py>,
    robot: PyRef<'_, PyRobot>,
    crossover: Option<&Obj<'py>>,
    phase_margin_deg: Option<&Obj<'py>>,
) -> PyResult<Obj<'py>> {
    let (crossover, phase_margin_deg) = tuning(crossover, phase_margin_deg)?;
    let g = Gains::tuned(robot.robot(), crossover, phase_margin_deg).map_err(to_py)?;
    Named::Gains.make(
        py,
        vec![to_numpy(py, None, &[g.kp])?, to_numpy(py, None, &[g.kd])?],
    )
}

/// Feedforward + cascade PD controller (section 3 of the paper, signs as in
/// docs/model.md), one per motor:
///
/// tau = tau_ff - Kp (alpha* - alpha) + Kd alpha'          (damping "measured")
/// tau = tau_ff - Kp (alpha* - alpha) - Kd (alpha*' - alpha') (damping "error")
///
/// feedforward "paper" (eq 19: EE inertia and gravity) or "full" (adds drum
/// inertia and friction: exact inverse dynamics of the model); mass "known"
/// (uses the reference's payload) or "nominal" (EE mass only). `model` is
/// the controller's robot model; None uses the plant's robot.
#[pyclass(frozen, module = "cspr", name = "CascadePD")]
#[derive(Debug, Clone)]
pub struct PyCascadePd {
    gains: Gains,
    feedforward: Feedforward,
    damping: Damping,
    mass: MassModel,
    model: Option<Robot>,
}

impl PyCascadePd {
    /// The core controller, with the model or else `plant`.
    pub fn build(&self, plant: &Robot) -> PyResult<CascadePd> {
        CascadePd::with_gains(
            self.model.as_ref().unwrap_or(plant),
            self.gains,
            self.feedforward,
            self.damping,
            self.mass,
        )
        .map_err(to_py)
    }
}

/// The modes `feedforward`, `damping` and `mass` (None: the default),
/// parsed through the controller's schema ([`ControllerConfig`]);
/// `function` names the caller in errors.
fn modes(function: &str, values: [(&str, Option<&Obj<'_>>); 3]) -> PyResult<ControllerConfig> {
    let items = values
        .into_iter()
        .filter_map(|(k, v)| v.map(|v| (k.to_string(), v.clone())));
    schema::apply(function, &ControllerConfig::default(), items)
}

impl PyCascadePd {
    /// The controller with `gains` (checked), the modes of `config` and `model`.
    fn with(
        gains: Gains,
        config: ControllerConfig,
        model: Option<PyRef<'_, PyRobot>>,
    ) -> PyResult<Self> {
        gains.validate().map_err(to_py)?;
        Ok(PyCascadePd {
            gains,
            feedforward: config.feedforward,
            damping: config.damping,
            mass: config.mass,
            model: model.map(|m| m.robot().clone()),
        })
    }
}

#[pymethods]
impl PyCascadePd {
    /// A controller with given gains: `kp` (N m/rad) and `kd` (N m s/rad),
    /// each a float for every motor or a (4,) array.
    #[new]
    #[pyo3(
        signature = (kp, kd, feedforward = None, damping = None, mass = None, model = None),
        text_signature = "(kp, kd, feedforward='paper', damping='measured', mass='known', model=None)"
    )]
    fn new(
        kp: &Obj<'_>,
        kd: &Obj<'_>,
        feedforward: Option<&Obj<'_>>,
        damping: Option<&Obj<'_>>,
        mass: Option<&Obj<'_>>,
        model: Option<PyRef<'_, PyRobot>>,
    ) -> PyResult<Self> {
        let gains = Gains {
            kp: gain("kp", kp, check_positive)?,
            kd: gain("kd", kd, check_non_negative)?,
        };
        let m = [
            ("feedforward", feedforward),
            ("damping", damping),
            ("mass", mass),
        ];
        Self::with(gains, modes("CascadePD", m)?, model)
    }

    /// A controller with the gains of eq (26) on each motor of `robot`, and
    /// the modes and model as the constructor's.
    #[staticmethod]
    #[pyo3(signature = (
        robot, crossover = None, phase_margin_deg = None, *, feedforward = None,
        damping = None, mass = None, model = None
    ), text_signature = "(robot, crossover=260.0, phase_margin_deg=72.0, *, feedforward='paper', damping='measured', mass='known', model=None)")]
    #[allow(clippy::too_many_arguments)]
    fn tuned(
        robot: PyRef<'_, PyRobot>,
        crossover: Option<&Obj<'_>>,
        phase_margin_deg: Option<&Obj<'_>>,
        feedforward: Option<&Obj<'_>>,
        damping: Option<&Obj<'_>>,
        mass: Option<&Obj<'_>>,
        model: Option<PyRef<'_, PyRobot>>,
    ) -> PyResult<Self> {
        let (crossover, phase_margin_deg) = tuning(crossover, phase_margin_deg)?;
        let gains = Gains::tuned(robot.robot(), crossover, phase_margin_deg).map_err(to_py)?;
        let m = [
            ("feedforward", feedforward),
            ("damping", damping),
            ("mass", mass),
        ];
        Self::with(gains, modes("CascadePD.tuned", m)?, model)
    }

    /// Proportional gains Kp, N m/rad, (4,).
    #[getter]
    fn kp<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        to_numpy(py, None, &[self.gains.kp])
    }

    /// Derivative gains Kd, N m s/rad, (4,).
    #[getter]
    fn kd<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        to_numpy(py, None, &[self.gains.kd])
    }

    /// "paper" or "full".
    #[getter]
    fn feedforward(&self) -> String {
        schema::serde_name(&self.feedforward)
    }

    /// "measured" or "error".
    #[getter]
    fn damping(&self) -> String {
        schema::serde_name(&self.damping)
    }

    /// "known" or "nominal".
    #[getter]
    fn mass(&self) -> String {
        schema::serde_name(&self.mass)
    }

    /// The controller's robot model, or None (the plant's robot).
    #[getter]
    fn model(&self) -> Option<PyRobot> {
        self.model.clone().map(PyRobot::from)
    }

    fn __repr__(&self) -> String {
        format!(
            "CascadePD(kp={:?}, kd={:?}, feedforward='{}', damping='{}', mass='{}', model={})",
            self.gains.kp.as_slice(),
            self.gains.kd.as_slice(),
            self.feedforward(),
            self.damping(),
            self.mass(),
            if self.model.is_some() {
                "Robot(...)"
            } else {
                "None"
            }
        )
    }
}

/// The `controller` argument of `simulate`, `track` and `simulate_batch`.
pub enum ControllerArg {
    /// A `cspr.CascadePD` object.
    Object(Py<PyCascadePd>),
    /// Controller options: the base (the scenario's, or the defaults)
    /// overlaid with a dict of options (`kp`, `kd`, `crossover`, ...).
    Config(ControllerConfig),
}

impl ControllerArg {
    /// `ob` (a CascadePD, a dict of controller options or None) over the
    /// base options `base`; `function` names the caller in errors.
    pub fn parse(function: &str, ob: Option<&Obj<'_>>, base: &ControllerConfig) -> PyResult<Self> {
        let Some(ob) = ob.filter(|o| !o.is_none()) else {
            return Ok(ControllerArg::Config(*base));
        };
        if let Ok(c) = ob.cast::<PyCascadePd>() {
            return Ok(ControllerArg::Object(c.clone().unbind()));
        }
        if let Ok(d) = ob.cast::<PyDict>() {
            return schema::parse(function, base, Some(d)).map(ControllerArg::Config);
        }
        Err(PyTypeError::new_err(format!(
            "{function}(): controller must be a cspr.CascadePD, a dict of controller options ({}) or None, got {}",
            schema::names::<ControllerConfig>()?.join(", "),
            repr(ob)
        )))
    }

    /// The core controller on `robot` (the object's own model, if it has one).
    pub fn build(&self, py: Python<'_>, robot: &Robot) -> PyResult<CascadePd> {
        match self {
            ControllerArg::Object(c) => c.bind(py).get().build(robot),
            ControllerArg::Config(config) => CascadePd::new(robot, config).map_err(to_py),
        }
    }
}
