//! The rigid-platform dynamics of any cable robot (docs/robots.md,
//! "Dynamics"): `CableRobot`'s `mass_matrix`, `forward_dynamics`,
//! `inverse_dynamics`, `step` and `energy`, thin wrappers of
//! `cspr_core::dynamics::{platform, winch, inverse}`.
//!
//! One pose at a time: a pose of the robot's kind, a twist and an
//! acceleration of n entries (`(v ; ω)` of the reference point, world
//! axes, for a spatial platform), forces of m entries; a batch is refused
//! with an `InvalidInputError` (a `ValueError`) naming the argument.

use cspr_core::dynamics::inverse::Motion;
use cspr_core::dynamics::platform::ExternalLoad;
use cspr_core::model::Pose;
use cspr_core::statics::distribution::{Method, TensionSolver};
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::cable_robot::{array, PyCableRobot};
use crate::control::Obj;
use crate::convert::{single_dyn as vector, Real};
use crate::errors::{invalid_input, to_py};

/// `f_min` or `f_max`: None (the cables' own), or what
/// [`crate::statics::bound`] reads.
fn bound(name: &'static str, ob: Option<&Obj<'_>>, cables: usize) -> PyResult<Option<Vec<f64>>> {
    ob.filter(|o| !o.is_none())
        .map(|b| crate::statics::bound(name, b, cables))
        .transpose()
}

impl PyCableRobot {
    /// The one pose of argument `name` (a batch is refused).
    pub(crate) fn one_pose(&self, name: &'static str, ob: &Obj<'_>) -> PyResult<Pose> {
        let (poses, rows) = self.poses(name, ob)?;
        if rows.is_some() {
            let size = self.robot().kind().pose_size();
            return Err(invalid_input(
                name,
                format!("{name} must have shape ({size},): one pose"),
            ));
        }
        Ok(poses[0])
    }

    /// The external wrench: None or (n,).
    fn external_wrench(&self, wrench: Option<&Obj<'_>>) -> PyResult<Option<Vec<f64>>> {
        wrench
            .filter(|w| !w.is_none())
            .map(|w| vector("wrench", w, self.robot().dof()))
            .transpose()
    }
}

#[pymethods]
impl PyCableRobot {
    /// The mass matrix M (n, n) at `pose` carrying `payload` (kg, at the
    /// centre of mass): kg, kg m and kg m^2, about the reference point in
    /// world axes; symmetric, positive definite when the inertia is.
    #[pyo3(signature = (pose, payload = Real::of(0.0)),
           text_signature = "($self, pose, payload=0.0)")]
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        pose: &Obj<'py>,
        payload: Real,
    ) -> PyResult<Obj<'py>> {
        let payload = payload.named("payload")?;
        let pose = self.one_pose("pose", pose)?;
        let r = self.robot();
        let n = r.dof();
        let m = crate::guard::detached(py, || r.mass_matrix(&pose, payload))?.map_err(to_py)?;
        let flat: Vec<f64> = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| m[(i, j)])
            .collect();
        array(py, None, &[n, n], flat)
    }

    /// Forward dynamics: the acceleration (n,), m/s^2 and rad/s^2, of the
    /// platform at `pose` moving with `twist` (n,) (m/s, rad/s) when the
    /// cables pull with `forces` (m,) (N), an external `wrench` (None or
    /// (n,), N and N m about the reference point) acts and `payload` (kg)
    /// rides at the centre of mass: M a + C + G = W f + wrench.
    #[pyo3(signature = (pose, twist, forces, wrench = None, payload = Real::of(0.0)),
           text_signature = "($self, pose, twist, forces, wrench=None, payload=0.0)")]
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        pose: &Obj<'py>,
        twist: &Obj<'py>,
        forces: &Obj<'py>,
        wrench: Option<&Obj<'py>>,
        payload: Real,
    ) -> PyResult<Obj<'py>> {
        let payload = payload.named("payload")?;
        let r = self.robot();
        let pose = self.one_pose("pose", pose)?;
        let twist = vector("twist", twist, r.dof())?;
        let forces = vector("forces", forces, r.cable_count())?;
        let wrench = self.external_wrench(wrench)?;
        let a = crate::guard::detached(py, || {
            let load = ExternalLoad {
                wrench: wrench.as_deref(),
                payload,
            };
            r.forward_dynamics(&pose, &twist, &forces, &load)
        })?
        .map_err(to_py)?;
        Ok(a.into_pyarray(py).into_any())
    }

    /// Inverse dynamics of the platform at `pose` moving with `twist` and
    /// accelerating at `accel` (n,) each: a dict with "wrench" (n,), the
    /// wrench the cables must supply (M a + C + G - wrench, N and N m),
    /// "forces" (m,) (N) of `method` (one of TENSION_METHODS) within
    /// `f_min`, `f_max` (None: the cables' own, a float or (m,)),
    /// "margin" (N, the solver's), and per winch (k,) "winch_rates"
    /// (rad/s), "winch_accelerations" (rad/s^2) and "winch_torques" (N m,
    /// > 0 reels in: tau = r sum f - J alpha'' - nu alpha'). Raises
    /// InfeasibleError where no forces are found.
    #[pyo3(signature = (pose, twist, accel, method = "min_norm", f_min = None, f_max = None, wrench = None, payload = Real::of(0.0)),
           text_signature = "($self, pose, twist, accel, method='min_norm', f_min=None, f_max=None, wrench=None, payload=0.0)")]
    #[allow(clippy::too_many_arguments)]
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        pose: &Obj<'py>,
        twist: &Obj<'py>,
        accel: &Obj<'py>,
        method: &str,
        f_min: Option<&Obj<'py>>,
        f_max: Option<&Obj<'py>>,
        wrench: Option<&Obj<'py>>,
        payload: Real,
    ) -> PyResult<Bound<'py, PyDict>> {
        let method: Method = method.parse().map_err(to_py)?;
        let payload = payload.named("payload")?;
        let r = self.robot();
        let m = r.cable_count();
        let pose = self.one_pose("pose", pose)?;
        let twist = vector("twist", twist, r.dof())?;
        let accel = vector("accel", accel, r.dof())?;
        let f_min = bound("f_min", f_min, m)?;
        let f_max = bound("f_max", f_max, m)?;
        let wrench = self.external_wrench(wrench)?;
        let out = crate::guard::detached(py, || {
            let load = ExternalLoad {
                wrench: wrench.as_deref(),
                payload,
            };
            let motion = Motion {
                pose,
                twist: &twist,
                accel: &accel,
            };
            let mut solver = TensionSolver::new(method);
            r.inverse_dynamics(
                &mut solver,
                &motion,
                &load,
                f_min.as_deref(),
                f_max.as_deref(),
            )
        })?
        .map_err(to_py)?;
        let d = PyDict::new(py);
        d.set_item("wrench", out.wrench.into_pyarray(py))?;
        d.set_item("forces", out.forces.into_pyarray(py))?;
        d.set_item("margin", out.margin)?;
        d.set_item("winch_rates", out.winch_rates.into_pyarray(py))?;
        d.set_item("winch_accelerations", out.winch_accels.into_pyarray(py))?;
        d.set_item("winch_torques", out.winch_torques.into_pyarray(py))?;
        Ok(d)
    }

    /// One classical RK4 step of `h` s (> 0) of the platform at `pose`
    /// moving with `twist` (n,), the cable `forces` (m,) (N), `wrench` and
    /// `payload` as in `forward_dynamics` held over the step: the pose
    /// (its quaternion normalised) and the twist (n,) at t + h.
    #[pyo3(signature = (pose, twist, forces, h, wrench = None, payload = Real::of(0.0)),
           text_signature = "($self, pose, twist, forces, h, wrench=None, payload=0.0)")]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &self,
        py: Python<'py>,
        pose: &Obj<'py>,
        twist: &Obj<'py>,
        forces: &Obj<'py>,
        h: Real,
        wrench: Option<&Obj<'py>>,
        payload: Real,
    ) -> PyResult<(Obj<'py>, Obj<'py>)> {
        let h = h.named("h")?;
        let payload = payload.named("payload")?;
        let r = self.robot();
        let n = r.dof();
        let pose = self.one_pose("pose", pose)?;
        let twist = vector("twist", twist, n)?;
        let forces = vector("forces", forces, r.cable_count())?;
        let wrench = self.external_wrench(wrench)?;
        let (next, twist_out) = crate::guard::detached(py, || {
            let load = ExternalLoad {
                wrench: wrench.as_deref(),
                payload,
            };
            let mut twist_out = vec![0.0; n];
            r.platform_step(&pose, &twist, &forces, &load, h, &mut twist_out)
                .map(|p| (p, twist_out))
        })?
        .map_err(to_py)?;
        Ok((
            next.to_vec().into_pyarray(py).into_any(),
            twist_out.into_pyarray(py).into_any(),
        ))
    }

    /// The energy at `pose` moving with `twist` (n,) carrying `payload`
    /// (kg): (kinetic 1/2 twist^T M twist, potential m g z_c of gravity,
    /// zero at z_c = 0), J.
    #[pyo3(signature = (pose, twist, payload = Real::of(0.0)),
           text_signature = "($self, pose, twist, payload=0.0)")]
    fn energy(
        &self,
        py: Python<'_>,
        pose: &Obj<'_>,
        twist: &Obj<'_>,
        payload: Real,
    ) -> PyResult<(f64, f64)> {
        let payload = payload.named("payload")?;
        let r = self.robot();
        let pose = self.one_pose("pose", pose)?;
        let twist = vector("twist", twist, r.dof())?;
        let (kinetic, potential) = crate::guard::detached(py, || {
            Ok::<_, cspr_core::Error>((
                r.kinetic_energy(&pose, &twist, payload)?,
                r.potential_energy(&pose, payload)?,
            ))
        })?
        .map_err(to_py)?;
        // An energy beyond f64 names the argument that made it so: the
        // payload when the platform alone gives a finite one.
        let overflow = |what: &str, alone: cspr_core::Result<f64>, other: &str| {
            let field = if alone.is_ok_and(f64::is_finite) {
                "payload"
            } else {
                other
            };
            invalid_input(field, format!("{field}: the {what} energy overflows f64"))
        };
        if !kinetic.is_finite() {
            return Err(overflow(
                "kinetic",
                r.kinetic_energy(&pose, &twist, 0.0),
                "twist",
            ));
        }
        if !potential.is_finite() {
            return Err(overflow(
                "potential",
                r.potential_energy(&pose, 0.0),
                "pose",
            ));
        }
        Ok((kinetic, potential))
    }
}
