//! `cspr.CableRobot`: any cable robot (spatial, point or planar platform,
//! m cables, k winches), its files, importers and kinematics
//! (docs/robots.md).

use std::path::PathBuf;

use cspr_core::error::{check_finite, check_non_negative};
use cspr_core::model::{CableRobot, Pose};
use cspr_core::{Error, FkOptions};
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::IntoPyArray;
use pyo3::prelude::*;

use crate::convert::{common_rows, map_rows, parse, real_or, scalar_or, Integer, Rows};
use crate::errors::to_py;
use crate::guard::detached;
use crate::robot::read_file;

type Obj<'py> = Bound<'py, PyAny>;

/// Most numbers of one array a method returns (2^28, 2 GiB of float64):
/// a larger batch is refused before anything is allocated.
const MAX_OUTPUT_ENTRIES: usize = 1 << 28;

/// A cable robot: one platform ("spatial": a rigid body with 6 DOF,
/// "point": a point mass with 3 DOF, "planar": a point mass in the x-z
/// plane with 2 DOF), m cables from exit points (world frame) to
/// attachment points (platform frame), each with force limits and wound
/// on one of k winches. Immutable.
///
/// A pose is (7,) = x, y, z, qw, qx, qy, qz (unit quaternion; one within
/// 1e-6 of unit length is normalised, another refused) for spatial, (3,)
/// for point, (2,) = x, z for planar; methods take one pose or a batch
/// (N, size). Lengths in m, forces in N, wrenches about the platform's
/// reference point.
#[pyclass(frozen, eq, module = "cspr", name = "CableRobot")]
#[derive(Debug, Clone, PartialEq)]
pub struct PyCableRobot {
    inner: CableRobot,
}

impl PyCableRobot {
    /// The core model.
    pub fn robot(&self) -> &CableRobot {
        &self.inner
    }
}

impl From<CableRobot> for PyCableRobot {
    fn from(inner: CableRobot) -> Self {
        PyCableRobot { inner }
    }
}

/// `flat` as a float64 array of shape `rows` then `item`.
pub(crate) fn array<'py>(
    py: Python<'py>,
    rows: Rows,
    item: &[usize],
    flat: Vec<f64>,
) -> PyResult<Obj<'py>> {
    let shape: Vec<usize> = rows.into_iter().chain(item.iter().copied()).collect();
    let a = ArrayD::from_shape_vec(IxDyn(&shape), flat)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py).into_any())
}

/// Refuses an output of `rows` x `item` numbers above
/// [`MAX_OUTPUT_ENTRIES`], naming `field`.
fn check_output(field: &str, rows: Rows, item: usize) -> PyResult<()> {
    let n = rows.unwrap_or(1).saturating_mul(item);
    if n > MAX_OUTPUT_ENTRIES {
        return Err(to_py(Error::TooLarge {
            field: field.to_string(),
            value: format!("{} rows", rows.unwrap_or(1)),
            size: n as f64,
            limit: MAX_OUTPUT_ENTRIES as f64,
            unit: "numbers of output",
        }));
    }
    Ok(())
}

fn loaded(r: cspr_core::Result<CableRobot>) -> PyResult<PyCableRobot> {
    r.map(PyCableRobot::from).map_err(to_py)
}

impl PyCableRobot {
    /// The poses of argument `name`, one or a batch, validated.
    pub(crate) fn poses(&self, name: &'static str, ob: &Obj<'_>) -> PyResult<(Vec<Pose>, Rows)> {
        let size = self.inner.kind().pose_size();
        let (flat, rows) = parse(name, ob, size, check_finite)?;
        let poses = flat
            .chunks_exact(size)
            .enumerate()
            .map(|(k, v)| {
                self.inner
                    .pose(name, v)
                    .map_err(|e| crate::errors::at_row(e, rows.map(|_| k)))
            })
            .collect::<PyResult<Vec<_>>>()?;
        Ok((poses, rows))
    }

    /// `f` of every pose of `pose`, each giving `item` numbers, as an
    /// array of shape (N,) + `shape` (or `shape` for one pose).
    fn per_pose<'py, F>(
        &self,
        py: Python<'py>,
        pose: &Obj<'py>,
        shape: &[usize],
        f: F,
    ) -> PyResult<Obj<'py>>
    where
        F: Fn(&Pose, &mut [f64]) -> cspr_core::Result<()> + Sync,
    {
        let (poses, rows) = self.poses("pose", pose)?;
        let item: usize = shape.iter().product();
        check_output("pose", rows, item)?;
        let out = map_rows(py, rows, |k| {
            let mut v = vec![0.0; item];
            f(&poses[k], &mut v)?;
            Ok(v)
        })?;
        array(py, rows, shape, out.concat())
    }
}

#[pymethods]
impl PyCableRobot {
    /// A robot from CASPR's model files (paths of `*_bodies.xml` and
    /// `*_cables.xml`), with the cable set `cable_set` (None: the file's
    /// default). Pulleys, several links, cables other than cable_ideal and
    /// unknown joint types are refused (ParseError naming the element).
    #[staticmethod]
    #[pyo3(signature = (bodies_xml, cables_xml, cable_set = None))]
    fn from_caspr(
        py: Python<'_>,
        bodies_xml: PathBuf,
        cables_xml: PathBuf,
        cable_set: Option<String>,
    ) -> PyResult<Self> {
        let (b, c) = (read_file(py, &bodies_xml)?, read_file(py, &cables_xml)?);
        let r = detached(py, || {
            cspr_core::model::io::caspr::caspr_spec(
                &bodies_xml.display().to_string(),
                &b,
                &cables_xml.display().to_string(),
                &c,
                cable_set.as_deref(),
            )
            .and_then(CableRobot::new)
        })?;
        loaded(r)
    }

    /// A robot from a WireX `.wcrfx` file.
    #[staticmethod]
    fn from_wirex(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let text = read_file(py, &path)?;
        let name = path.display().to_string();
        let r = detached(py, || {
            cspr_core::model::io::wirex::wirex_spec(&name, &text).and_then(CableRobot::new)
        })?;
        loaded(r)
    }

    /// A robot from a cspr TOML or JSON file (by extension: `.json` is
    /// JSON, anything else TOML).
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let text = read_file(py, &path)?;
        let json = path.extension().and_then(|e| e.to_str()) == Some("json");
        let r = detached(py, || {
            if json {
                CableRobot::from_json_str(&text)
            } else {
                CableRobot::from_toml_str(&text)
            }
        })?;
        loaded(r)
    }

    /// A robot from cspr TOML text.
    #[staticmethod]
    fn from_toml_str(text: &Bound<'_, pyo3::types::PyString>) -> PyResult<Self> {
        loaded(CableRobot::from_toml_str(&crate::robot::text_arg(
            "text", text,
        )?))
    }

    /// A robot from cspr JSON text.
    #[staticmethod]
    fn from_json_str(text: &Bound<'_, pyo3::types::PyString>) -> PyResult<Self> {
        loaded(CableRobot::from_json_str(&crate::robot::text_arg(
            "text", text,
        )?))
    }

    /// The paper's robot: 6 DOF, 8 cables, 4 winches (the drums).
    #[staticmethod]
    fn paper() -> Self {
        CableRobot::paper().into()
    }

    /// A robot of today's 8-cable, 4-drum format (a `cspr.Robot`) as a
    /// general robot: 6 DOF, 8 cables (pair 1 upper, pair 1 lower, ...)
    /// with the EA and CA of its [cables] table, 4 winches (the drums),
    /// f_min = 0 and no upper force limit.
    #[staticmethod]
    fn from_robot(robot: &crate::robot::PyRobot) -> PyResult<Self> {
        loaded(CableRobot::from_robot(robot.robot()))
    }

    /// A built-in robot by name (see `builtins()`).
    #[staticmethod]
    fn builtin(name: &str) -> PyResult<Self> {
        loaded(CableRobot::builtin(name))
    }

    /// The names of the built-in robots.
    #[staticmethod]
    fn builtins() -> Vec<&'static str> {
        CableRobot::BUILTINS.to_vec()
    }

    /// This robot with every cable's axial stiffness `ea` (N, > 0) and
    /// axial damping `ca` (N s, >= 0, default 0): the data that
    /// `cspr.ElasticPlant` needs, for robots whose files carry none
    /// (CASPR's).
    #[pyo3(signature = (ea, ca = crate::convert::Real::of(0.0)),
           text_signature = "($self, ea, ca=0.0)")]
    fn with_cables(&self, ea: crate::convert::Real, ca: crate::convert::Real) -> PyResult<Self> {
        let (ea, ca) = (ea.named("ea")?, ca.named("ca")?);
        loaded(self.inner.with_cable_elasticity(ea, ca))
    }

    /// This robot with every winch's drum radius `radius` (m, > 0),
    /// inertia `inertia` (kg m^2 at the drum axis, >= 0) and viscous
    /// friction `friction` (N m s/rad, >= 0, default 0): the data of free
    /// winches on `cspr.ElasticPlant`, for robots whose files carry none.
    #[pyo3(signature = (radius, inertia, friction = crate::convert::Real::of(0.0)),
           text_signature = "($self, radius, inertia, friction=0.0)")]
    fn with_winches(
        &self,
        radius: crate::convert::Real,
        inertia: crate::convert::Real,
        friction: crate::convert::Real,
    ) -> PyResult<Self> {
        let (r, j, nu) = (
            radius.named("radius")?,
            inertia.named("inertia")?,
            friction.named("friction")?,
        );
        loaded(self.inner.with_winches(r, j, nu))
    }

    /// The description as cspr TOML.
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    /// The description as cspr JSON.
    fn to_json(&self) -> String {
        self.inner.to_json()
    }

    /// The name (may be empty).
    #[getter]
    fn name(&self) -> &str {
        self.inner.name()
    }

    /// Degrees of freedom n: 6, 3 or 2.
    #[getter]
    fn dof(&self) -> usize {
        self.inner.dof()
    }

    /// Number of cables m.
    #[getter]
    fn cable_count(&self) -> usize {
        self.inner.cable_count()
    }

    /// Number of winches k.
    #[getter]
    fn winch_count(&self) -> usize {
        self.inner.winch_count()
    }

    /// Redundancy m - n (negative: fewer cables than DOF).
    #[getter]
    fn redundancy(&self) -> isize {
        self.inner.redundancy()
    }

    /// "spatial", "point" or "planar".
    #[getter]
    fn kind(&self) -> &'static str {
        self.inner.kind().name()
    }

    /// Platform mass, kg.
    #[getter]
    fn mass(&self) -> f64 {
        self.inner.platform().mass
    }

    /// Centre of mass in the platform frame, (3,), m.
    #[getter]
    fn com<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        array(py, None, &[3], self.inner.platform().com.to_vec())
    }

    /// Inertia tensor at the centre of mass, platform axes, (3, 3), kg m^2.
    #[getter]
    fn inertia<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        array(py, None, &[3, 3], self.inner.platform().inertia.concat())
    }

    /// Gravity g, m/s^2, along -Z.
    #[getter]
    fn gravity(&self) -> f64 {
        self.inner.gravity()
    }

    /// Home pose, where every winch angle is zero.
    #[getter]
    fn home<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        let size = self.inner.kind().pose_size();
        array(py, None, &[size], self.inner.home().to_vec())
    }

    /// Cable lengths at home, (m,), m.
    #[getter]
    fn home_lengths<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        let l = self.inner.home_lengths();
        array(py, None, &[l.len()], l.as_slice().to_vec())
    }

    /// Exit points, world frame, (m, 3), m.
    #[getter]
    fn exits<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        let flat = self
            .inner
            .exits()
            .iter()
            .flat_map(|v| v.iter().copied())
            .collect();
        array(py, None, &[self.inner.cable_count(), 3], flat)
    }

    /// Attachment points, platform frame, (m, 3), m.
    #[getter]
    fn attachments<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        let flat = self
            .inner
            .attachments()
            .iter()
            .flat_map(|v| v.iter().copied())
            .collect();
        array(py, None, &[self.inner.cable_count(), 3], flat)
    }

    /// Smallest allowed tension of each cable, (m,), N.
    #[getter]
    fn f_min<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        array(
            py,
            None,
            &[self.inner.cable_count()],
            self.inner.f_min().as_slice().to_vec(),
        )
    }

    /// Largest allowed tension of each cable, (m,), N (inf: no limit).
    #[getter]
    fn f_max<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        array(
            py,
            None,
            &[self.inner.cable_count()],
            self.inner.f_max().as_slice().to_vec(),
        )
    }

    /// The winch of each cable, (m,) int.
    #[getter]
    fn winch<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        let w: Vec<i64> = self.inner.cables().iter().map(|c| c.winch as i64).collect();
        Ok(numpy::PyArray1::from_vec(py, w).into_any())
    }

    /// Drum radius of each winch, (k,), m.
    #[getter]
    fn winch_radius<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        let r = self.inner.winches().iter().map(|w| w.radius).collect();
        array(py, None, &[self.inner.winch_count()], r)
    }

    /// Cable lengths at `pose`: (m,) for one pose, (N, m) for a batch, m.
    fn cable_lengths<'py>(&self, py: Python<'py>, pose: &Obj<'py>) -> PyResult<Obj<'py>> {
        let m = self.inner.cable_count();
        self.per_pose(py, pose, &[m], |p, out| {
            self.inner.cable_lengths_into(p, out)
        })
    }

    /// The wrench matrix W at `pose`: (n, m), or (N, n, m) for a batch.
    /// Column i is (u_i; (R b_i) x u_i) for spatial, u_i for point,
    /// (u_x, u_z) for planar, u_i the unit vector from the attachment to
    /// the exit, so that W f + w = 0 at equilibrium. A cable shorter than
    /// 1e-6 m raises SingularError.
    fn wrench_matrix<'py>(&self, py: Python<'py>, pose: &Obj<'py>) -> PyResult<Obj<'py>> {
        let (n, m) = (self.inner.dof(), self.inner.cable_count());
        self.per_pose(py, pose, &[n, m], |p, out| {
            let mut w = cspr_core::nalgebra::DMatrix::zeros(n, m);
            self.inner.wrench_matrix_into(p, &mut w)?;
            for (k, v) in out.iter_mut().enumerate() {
                *v = w[(k / m, k % m)];
            }
            Ok(())
        })
    }

    /// The gravity wrench at `pose` (n,) or (N, n), N and N m about the
    /// reference point: the weight of the platform and of `payload` (kg,
    /// >= 0; a float or (N,)), both at the platform's centre of mass.
    #[pyo3(signature = (pose, payload = None), text_signature = "($self, pose, payload=0.0)")]
    fn gravity_wrench<'py>(
        &self,
        py: Python<'py>,
        pose: &Obj<'py>,
        payload: Option<&Obj<'py>>,
    ) -> PyResult<Obj<'py>> {
        let payload = scalar_or("payload", payload, 0.0, check_non_negative)?;
        let (poses, pose_rows) = self.poses("pose", pose)?;
        let rows = common_rows(&[("pose", pose_rows), payload.shape()])?;
        let n = self.inner.dof();
        check_output("pose", rows, n)?;
        let out = map_rows(py, rows, |k| {
            let mut v = vec![0.0; n];
            let p = &poses[if pose_rows.is_some() { k } else { 0 }];
            self.inner.gravity_wrench_into(p, payload.at(k), &mut v)?;
            Ok(v)
        })?;
        array(py, rows, &[n], out.concat())
    }

    /// Forward kinematics: the pose whose cable lengths are `lengths`
    /// ((m,) or (N, m), m), seeded by `guess` (one pose, default home).
    /// Levenberg-Marquardt to every |length residual| < `tol` (m); lengths
    /// that no pose has raise ConvergenceError with the residual.
    #[pyo3(signature = (lengths, guess = None, tol = None, max_iter = None),
           text_signature = "(self, lengths, guess=None, tol=1e-12, max_iter=100)")]
    fn forward_kinematics<'py>(
        &self,
        py: Python<'py>,
        lengths: &Obj<'py>,
        guess: Option<&Obj<'py>>,
        tol: Option<&Obj<'py>>,
        max_iter: Option<&Obj<'py>>,
    ) -> PyResult<Obj<'py>> {
        let tol = real_or("tol", tol, 1e-12)?;
        let max_iter = match max_iter.filter(|m| !m.is_none()) {
            Some(m) => Integer::parse("max_iter", m)?,
            None => 100,
        };
        let m = self.inner.cable_count();
        let (flat, rows) = parse("lengths", lengths, m, check_non_negative)?;
        let guess = match guess {
            Some(g) if !g.is_none() => {
                let (poses, grows) = self.poses("guess", g)?;
                if grows.is_some() {
                    common_rows(&[("lengths", rows), ("guess", grows)])?;
                }
                Some((poses, grows))
            }
            _ => None,
        };
        let max_iterations = usize::try_from(max_iter).map_err(|_| {
            to_py(Error::InvalidArgument {
                field: "max_iter".into(),
                value: max_iter.to_string(),
                reason: "must be an integer >= 1".into(),
            })
        })?;
        let opts = FkOptions {
            tolerance: tol,
            max_iterations,
            ..FkOptions::default()
        };
        opts.validate().map_err(to_py)?;
        let size = self.inner.kind().pose_size();
        let out = map_rows(py, rows, |k| {
            let g = guess
                .as_ref()
                .map(|(p, r)| &p[if r.is_some() { k } else { 0 }]);
            let pose = self
                .inner
                .forward_kinematics(&flat[k * m..(k + 1) * m], g, &opts)?;
            Ok(pose.to_vec())
        })?;
        array(py, rows, &[size], out.concat())
    }

    fn __repr__(&self) -> String {
        format!(
            "CableRobot(name={:?}, kind={:?}, dof={}, cables={}, winches={}, mass={} kg)",
            self.inner.name(),
            self.inner.kind().name(),
            self.inner.dof(),
            self.inner.cable_count(),
            self.inner.winch_count(),
            self.inner.platform().mass
        )
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Obj<'py>, (String,))> {
        let rebuild = slf.get_type().getattr("from_json_str")?;
        Ok((rebuild, (slf.get().inner.to_json(),)))
    }
}
