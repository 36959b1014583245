//! `cspr.ElasticPlant`: the elastic, tension-only plant of the paper's
//! robot (`cspr_core::elastic::ElasticPlant`, from a `cspr.Robot`) or of
//! any cable robot (`cspr_core::elastic::GeneralElasticPlant`, from a
//! `cspr.CableRobot`), stepped from Python.

use cspr_core::elastic::{ElasticPlant, ElasticState, GeneralElasticPlant, STATE_LEN};
use cspr_core::error::{check_non_negative, check_positive};
use cspr_core::model::PAIRS;
use cspr_core::{Error, Payload};
use std::sync::{Mutex, MutexGuard, TryLockError};

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::cable_robot::PyCableRobot;
use crate::control::{single, Obj};
use crate::convert::single_dyn as vector;
use crate::elastic::{array1, pairs};
use crate::errors::{new_error, to_py, Kind};
use crate::robot::PyRobot;

/// The plant of either kind of robot.
enum Inner {
    /// The paper's robot (the 4-pair plant protocol).
    Paper(ElasticPlant),
    /// Any cable robot, with the holding torques of its start (k).
    General(GeneralElasticPlant, Vec<f64>),
}

/// The elastic, tension-only plant, integrated by RK4 (docs/elastic.md,
/// docs/model.md "Elastic plant of any robot").
///
/// From a cspr.Robot (the paper's robot): the 6-DOF end-effector on eight
/// cables wound on four drums, with the plant protocol of
/// `cspr.mujoco.MujocoPlant` (`step`, `pose` = (q (4,), roll_pitch (2,)),
/// `pose_rate` (4,), `drums`, `tensions` (4,) per pair, `pair_tensions`,
/// `cable_tensions` (4, 2), `set_payload`, `timestep`), so it can be passed
/// as `plant=` to `simulate` and `track`.
///
/// From a cspr.CableRobot (any robot; its cables need EA, e.g. from
/// `with_cables`): the platform on m cables wound on k winches; `pose`
/// (P,) (7 spatial: x, y, z, qw, qx, qy, qz; 3 point; 2 planar),
/// `pose_rate` the twist (n,) (v, omega in world axes), `tensions` and
/// `cable_tensions` (m,), `winches` = (angles (k,), rates (k,)), `state`
/// (P + n + 2k,).
///
/// - robot: a cspr.Robot or a cspr.CableRobot.
/// - q0: the start pose: (4,) [x, y, z, yaw] for a Robot, the robot's
///   pose (P,) for a CableRobot; m and rad.
/// - payload: kg at the EE centre / the centre of mass (default 0).
/// - timestep: RK4 step of `step`, s (default 1e-4); refused when above the
///   stability limit of the highest natural frequency, with the step that
///   would be stable.
/// - settle: start at rest at the elastic equilibrium (default). For a
///   Robot the drums are at IK(q0); for a CableRobot the winches are at
///   the angles whose rest lengths equal the cable lengths at q0, and the
///   platform sags from q0 under its weight. False: at q0 itself with
///   unstretched cables.
/// - hold_winches: start with the winches (drums) held still (default
///   False); a CableRobot whose winches have no inertia needs True (or
///   `with_winches`).
///
/// One plant is used by one thread at a time: a call while another
/// thread's `step` runs raises `cspr.BusyError`.
#[pyclass(frozen, module = "cspr", name = "ElasticPlant")]
pub struct PyElasticPlant {
    plant: Mutex<Inner>,
    timestep: f64,
}

impl PyElasticPlant {
    /// The plant, or BusyError when another thread holds it.
    fn lock(&self) -> PyResult<MutexGuard<'_, Inner>> {
        match self.plant.try_lock() {
            Ok(g) => Ok(g),
            // A panic inside the guard left no half-written state: every
            // method writes the plant only after its checks pass.
            Err(TryLockError::Poisoned(p)) => Ok(p.into_inner()),
            Err(TryLockError::WouldBlock) => Err(new_error(
                Kind::Busy,
                "ElasticPlant is busy: another thread is using it (e.g. in step()); \
                 use one plant per thread, or wait for the call to return"
                    .into(),
                None,
                None,
            )),
        }
    }

    /// The paper robot's plant, or a TypeError naming `what`.
    fn paper(&self, what: &str) -> PyResult<ElasticPlant> {
        match &*self.lock()? {
            Inner::Paper(p) => Ok(*p),
            Inner::General(..) => Err(PyTypeError::new_err(format!(
                "ElasticPlant.{what} is for the paper's robot (a plant made from a cspr.Robot): \
                 a CableRobot has no cable pairs; use tensions() or cable_tensions() (m,)"
            ))),
        }
    }

    /// The tensions (m,) of a general plant, or the eight by pair of the
    /// paper's; `tau`, if given, must be a finite vector of the winch
    /// count.
    fn checked_tau(inner: &Inner, tau: Option<&Obj<'_>>) -> PyResult<()> {
        if let Some(t) = tau.filter(|t| !t.is_none()) {
            match inner {
                Inner::Paper(_) => {
                    single::<PAIRS>("tau", t)?;
                }
                Inner::General(p, _) => {
                    vector("tau", t, p.model().layout().winches)?;
                }
            }
        }
        Ok(())
    }
}

/// Builds the plant of a CableRobot.
fn general(
    robot: &cspr_core::model::CableRobot,
    pose: &cspr_core::model::Pose,
    payload: f64,
    timestep: f64,
    settle: bool,
    hold: bool,
) -> cspr_core::Result<Inner> {
    let mut plant = if settle {
        GeneralElasticPlant::settled(robot, pose, payload)?
    } else {
        let model = cspr_core::elastic::GeneralElasticModel::new(robot)?;
        let angles = model.unstretched_angles(pose)?;
        GeneralElasticPlant::new(robot, pose, angles.as_slice(), payload)?
    };
    plant.set_hold_winches(hold);
    plant.check_timestep("timestep", timestep)?;
    let tau = plant
        .model()
        .holding_torques(plant.tensions()?.as_slice())
        .as_slice()
        .to_vec();
    Ok(Inner::General(plant, tau))
}

#[pymethods]
impl PyElasticPlant {
    #[new]
    #[pyo3(
        signature = (robot, q0, payload = None, timestep = None, settle = true, hold_winches = false),
        text_signature = "(robot, q0, payload=0.0, timestep=0.0001, settle=True, hold_winches=False)"
    )]
    fn new(
        py: Python<'_>,
        robot: &Bound<'_, PyAny>,
        q0: &Obj<'_>,
        payload: Option<&Obj<'_>>,
        timestep: Option<&Obj<'_>>,
        settle: bool,
        hold_winches: bool,
    ) -> PyResult<Self> {
        let payload = crate::convert::real_or("payload", payload, 0.0)?;
        let timestep = crate::convert::real_or("timestep", timestep, 1e-4)?;
        check_non_negative("payload", payload).map_err(to_py)?;
        check_positive("timestep", timestep).map_err(to_py)?;
        let inner = if let Ok(r) = robot.cast::<PyCableRobot>() {
            let r = r.get();
            let pose = r.one_pose("q0", q0)?;
            let robot = r.robot().clone();
            crate::guard::detached(py, move || {
                general(&robot, &pose, payload, timestep, settle, hold_winches)
            })?
            .map_err(to_py)?
        } else if let Ok(r) = robot.extract::<PyRef<'_, PyRobot>>() {
            let q0 = single("q0", q0)?;
            let robot = r.robot().clone();
            crate::guard::detached(py, move || {
                let mut plant = ElasticPlant::new(&robot, &q0, Payload::point(payload), settle)?;
                plant.set_hold_drums(hold_winches);
                plant.check_timestep("timestep", timestep, hold_winches)?;
                Ok::<_, Error>(Inner::Paper(plant))
            })?
            .map_err(to_py)?
        } else {
            return Err(PyTypeError::new_err(format!(
                "robot must be a cspr.Robot or a cspr.CableRobot, got {}",
                robot.get_type().name()?
            )));
        };
        Ok(PyElasticPlant {
            plant: Mutex::new(inner),
            timestep,
        })
    }

    /// The state: for a Robot (21,) = p (3), quaternion (w, x, y, z) (4),
    /// v (3), omega (3, world axes), alpha (4), alpha' (4); for a
    /// CableRobot (P + n + 2k,) = pose, twist, winch angles, winch rates.
    /// SI units.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(match &*self.lock()? {
            Inner::Paper(p) => array1(py, p.state_vector().as_slice()),
            Inner::General(p, _) => array1(py, p.state().as_slice()),
        })
    }

    /// Sets the state (a list or an array of any real dtype, the size of
    /// `state()`): finite, quaternion of unit norm within 1e-9 (then
    /// normalised), cables not too short (every attachment inside the
    /// frame for a Robot), a finite energy.
    fn set_state(&self, x: &Obj<'_>) -> PyResult<()> {
        match &mut *self.lock()? {
            Inner::Paper(p) => {
                let v = vector("x", x, STATE_LEN)?;
                p.set_state(&ElasticState::from_column_slice(&v))
                    .map_err(to_py)
            }
            Inner::General(p, _) => {
                let v = vector("x", x, p.model().layout().len())?;
                p.set_state(&v).map_err(to_py)
            }
        }
    }

    /// `n` RK4 steps of `timestep` with winch (drum) torques `tau` (k,)
    /// (N m, > 0 reels in; (4,) for a Robot) held, without the GIL and
    /// interruptible by Ctrl-C. Errors: a non-finite state, a cable too
    /// short or an attachment leaving the frame (with the time and the
    /// cable).
    #[pyo3(signature = (tau, n = None), text_signature = "(self, /, tau, n=1)")]
    fn step(&self, py: Python<'_>, tau: &Obj<'_>, n: Option<&Obj<'_>>) -> PyResult<()> {
        let n = match n.filter(|n| !n.is_none()) {
            Some(n) => crate::convert::Integer::parse("n", n)?,
            None => 1,
        };
        if n < 1 {
            return Err(to_py(Error::InvalidArgument {
                field: "n".into(),
                value: n.to_string(),
                reason: "must be an integer >= 1".into(),
            }));
        }
        let h = self.timestep;
        let mut inner = self.lock()?;
        match &mut *inner {
            Inner::Paper(plant) => {
                let tau = single("tau", tau)?;
                crate::guard::detached(py, || {
                    for k in 0..n {
                        cspr_core::interrupt::poll(k as usize, "ElasticPlant.step")?;
                        plant.step(&tau, h)?;
                    }
                    Ok::<_, Error>(())
                })?
            }
            Inner::General(plant, _) => {
                let tau = vector("tau", tau, plant.model().layout().winches)?;
                crate::guard::detached(py, || {
                    for k in 0..n {
                        cspr_core::interrupt::poll(k as usize, "ElasticPlant.step")?;
                        plant.step(&tau, h)?;
                    }
                    Ok::<_, Error>(())
                })?
            }
        }
        .map_err(to_py)
    }

    /// For a Robot `(q, roll_pitch)`: q (4,) = x, y, z, yaw (m, rad) of
    /// the EE centre, roll_pitch (2,) rad, with R = R_z(yaw) R_y(pitch)
    /// R_x(roll). For a CableRobot the pose (P,).
    fn pose<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match &*self.lock()? {
            Inner::Paper(p) => {
                let (q, rp) = p.pose();
                Ok(PyTuple::new(py, [array1(py, q.as_slice()), array1(py, &rp)])?.into_any())
            }
            Inner::General(p, _) => Ok(array1(py, &p.pose().map_err(to_py)?.to_vec())),
        }
    }

    /// For a Robot Q' (4,): the EE centre's velocity (m/s) and the yaw
    /// rate (rad/s). For a CableRobot the twist (n,): v (m/s) and, for a
    /// spatial platform, omega (rad/s), world axes.
    fn pose_rate<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        use cspr_core::sim::Plant;
        match &*self.lock()? {
            Inner::Paper(p) => Ok(array1(py, p.state().map_err(to_py)?.qd.as_slice())),
            Inner::General(p, _) => {
                let l = p.model().layout();
                Ok(array1(py, &p.state().as_slice()[l.twist()..l.angles()]))
            }
        }
    }

    /// `(alpha (k,), alpha_dot (k,))`: the drum (winch) angles and rates,
    /// rad and rad/s ((4,) each for a Robot).
    fn drums<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let (x, a, r, e) = match &*self.lock()? {
            Inner::Paper(p) => (p.state_vector().as_slice().to_vec(), 13, 17, STATE_LEN),
            Inner::General(p, _) => {
                let l = p.model().layout();
                (
                    p.state().as_slice().to_vec(),
                    l.angles(),
                    l.rates(),
                    l.len(),
                )
            }
        };
        PyTuple::new(py, [array1(py, &x[a..r]), array1(py, &x[r..e])])
    }

    /// The same as `drums`: `(angles (k,), rates (k,))`, rad and rad/s.
    fn winches<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        self.drums(py)
    }

    /// For a Robot the pair tensions T_i = upper + lower (4,), N, as
    /// `MujocoPlant.tensions` (a value <= 0: the pair is slack); for a
    /// CableRobot the tension of each cable (m,), N (0: slack). At the
    /// current state; `tau`, accepted for the plant protocol, is checked
    /// and not used.
    #[pyo3(signature = (tau = None))]
    fn tensions<'py>(&self, py: Python<'py>, tau: Option<&Obj<'_>>) -> PyResult<Bound<'py, PyAny>> {
        let inner = self.lock()?;
        Self::checked_tau(&inner, tau)?;
        match &*inner {
            Inner::Paper(p) => {
                let t = p.tensions().map_err(to_py)?;
                let pair: Vec<f64> = t.iter().map(|c| c[0] + c[1]).collect();
                Ok(array1(py, &pair))
            }
            Inner::General(p, _) => Ok(array1(py, p.tensions().map_err(to_py)?.as_slice())),
        }
    }

    /// Pair tensions (4,), N: the same as `tensions`, under the name of
    /// `cspr.Robot.pair_tensions` (a Robot's plant only).
    #[pyo3(signature = (tau = None))]
    fn pair_tensions<'py>(
        &self,
        py: Python<'py>,
        tau: Option<&Obj<'_>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.paper("pair_tensions")?;
        self.tensions(py, tau)
    }

    /// Tension of each cable, N: (4, 2) by pair [upper, lower] for a
    /// Robot, (m,) for a CableRobot; at the current state (`tau` as in
    /// `tensions`).
    #[pyo3(signature = (tau = None))]
    fn cable_tensions<'py>(
        &self,
        py: Python<'py>,
        tau: Option<&Obj<'_>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let inner = self.lock()?;
        Self::checked_tau(&inner, tau)?;
        match &*inner {
            Inner::Paper(p) => Ok(pairs(py, &p.tensions().map_err(to_py)?)),
            Inner::General(p, _) => Ok(array1(py, p.tensions().map_err(to_py)?.as_slice())),
        }
    }

    /// Sets the payload, kg (a point mass at the EE centre / the centre of
    /// mass).
    fn set_payload(&self, kg: &Obj<'_>) -> PyResult<()> {
        let kg = crate::convert::Real::parse("kg", kg)?;
        match &mut *self.lock()? {
            Inner::Paper(p) => p.set_payload(Payload::point(kg)),
            Inner::General(p, _) => p.set_payload(kg),
        }
        .map_err(to_py)
    }

    /// With `hold` (default True) the drums (winches) are held still
    /// (alpha'' = 0), as in the energy and MuJoCo checks; False frees them
    /// again.
    #[pyo3(signature = (hold = true))]
    fn hold_drums(&self, hold: bool) -> PyResult<()> {
        match &mut *self.lock()? {
            Inner::Paper(p) => p.set_hold_drums(hold),
            Inner::General(p, _) => p.set_hold_winches(hold),
        }
        Ok(())
    }

    /// The same as `hold_drums`.
    #[pyo3(signature = (hold = true))]
    fn hold_winches(&self, hold: bool) -> PyResult<()> {
        self.hold_drums(hold)
    }

    /// RK4 step, s.
    #[getter]
    fn timestep(&self) -> f64 {
        self.timestep
    }

    /// Simulated time, s.
    #[getter]
    fn time(&self) -> PyResult<f64> {
        Ok(match &*self.lock()? {
            Inner::Paper(p) => p.time(),
            Inner::General(p, _) => p.time(),
        })
    }

    /// Holding torques of the start (k,), N m: for a Robot those of the
    /// settled start (zeros without settle); for a CableRobot
    /// `r_w * sum of the tensions of winch w` at the start.
    fn holding_torques<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(match &*self.lock()? {
            Inner::Paper(p) => array1(py, p.holding_torques().as_slice()),
            Inner::General(_, tau) => array1(py, tau),
        })
    }

    /// Total energy, J: kinetic (platform and winches) + gravity +
    /// elastic.
    fn energy(&self) -> PyResult<f64> {
        match &*self.lock()? {
            Inner::Paper(p) => p.energy(),
            Inner::General(p, _) => p.energy(),
        }
        .map_err(to_py)
    }

    /// Highest natural frequency at the current state, Hz (platform and
    /// winch-cable modes).
    fn highest_frequency(&self, py: Python<'_>) -> PyResult<f64> {
        let inner = self.lock()?;
        match &*inner {
            Inner::Paper(p) => {
                let p = *p;
                crate::guard::detached(py, move || p.highest_frequency(false))?
            }
            Inner::General(p, _) => crate::guard::detached(py, || {
                let f = p.natural_frequencies(p.hold_winches())?;
                Ok(f.iter().fold(0.0_f64, |a, v| a.max(v.abs())))
            })?,
        }
        .map_err(to_py)
    }

    /// The natural frequencies (Hz, ascending) of a CableRobot's plant
    /// linearised at its current configuration at rest: n with the
    /// winches held, n + k with them free (as the plant has them). An
    /// unstable mode is negative, `-sqrt(-omega^2) / 2 pi`. For a Robot's
    /// plant: `Robot.natural_frequencies`.
    fn natural_frequencies<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let inner = self.lock()?;
        match &*inner {
            Inner::Paper(_) => Err(PyTypeError::new_err(
                "ElasticPlant.natural_frequencies is for a CableRobot's plant: \
                 for the paper's robot use Robot.natural_frequencies(q, payload)",
            )),
            Inner::General(p, _) => {
                let f = crate::guard::detached(py, || p.natural_frequencies(p.hold_winches()))?
                    .map_err(to_py)?;
                Ok(array1(py, f.as_slice()))
            }
        }
    }

    fn __repr__(&self) -> PyResult<String> {
        Ok(match &*self.lock()? {
            Inner::Paper(plant) => {
                let (q, rp) = plant.pose();
                format!(
                    "ElasticPlant(t={} s, q=[{:.6}, {:.6}, {:.6}, {:.6}], roll_pitch=[{:.3e}, {:.3e}], timestep={} s)",
                    plant.time(),
                    q[0],
                    q[1],
                    q[2],
                    q[3],
                    rp[0],
                    rp[1],
                    self.timestep
                )
            }
            Inner::General(plant, _) => {
                let pose: Vec<String> = plant
                    .pose()
                    .map_err(to_py)?
                    .to_vec()
                    .iter()
                    .map(|v| format!("{v:.6}"))
                    .collect();
                format!(
                    "ElasticPlant(robot={:?}, t={} s, pose=[{}], timestep={} s)",
                    plant.model().robot().name(),
                    plant.time(),
                    pose.join(", "),
                    self.timestep
                )
            }
        })
    }
}
