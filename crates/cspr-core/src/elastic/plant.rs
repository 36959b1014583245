//! The 6-DOF elastic-cable plant: state, derivative, RK4 step, and the
//! [`Plant`] the closed loop drives.
//!
//! State (21 numbers, in this order): p (3, m), quaternion q = (w, x, y, z)
//! of R (4), v (3, m/s), omega (3, rad/s, world axes), alpha (4, rad),
//! alpha' (4, rad/s).

use nalgebra::{Matrix3, SVector, Vector3};

use super::body::{body_inertia, quaternion_rate, roll_pitch_yaw, rotation, yaw_rate};
use super::cables::{side, CableSet};
use crate::dynamics::Payload;
use crate::error::{check_all_finite, Error, Result};
use crate::integrate::{rk4_step, State};
use crate::model::robot::Robot;
use crate::model::sizes::{PairVector, PoseVector, CABLES, DOF, PAIRS, QUATERNION};
use crate::plant::Plant;

/// Length of the elastic state.
pub const STATE_LEN: usize = 21;

/// The elastic plant's state vector (see the module doc for the order).
pub type ElasticState = SVector<f64, STATE_LEN>;

/// Allowed |norm - 1| of a quaternion given to [`ElasticPlant::set_state`].
pub const QUATERNION_TOLERANCE: f64 = 1e-9;

/// Per-cable tensions: pair `i`, `[upper, lower]`, N.
pub type CableTensions = [[f64; 2]; PAIRS];

/// Eight cable values as four pairs of `[upper, lower]`.
#[inline]
pub fn by_pair(t: &[f64; CABLES]) -> CableTensions {
    std::array::from_fn(|i| [t[2 * i], t[2 * i + 1]])
}

/// The fixed data of the elastic model of a robot. `Copy`; no allocation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElasticModel {
    /// The eight cables.
    pub cables: CableSet,
    /// End-effector mass without payload, kg.
    pub mass: f64,
    /// Body inertia diagonal without payload, kg m^2.
    pub inertia: Vector3<f64>,
    /// g, m/s^2.
    pub gravity: f64,
    /// Drum inertias J, kg m^2.
    pub drum_inertia: PairVector,
    /// Drum friction nu, N m s/rad.
    pub drum_friction: PairVector,
    /// Frame box W, L, H, m.
    pub frame: [f64; 3],
}

/// The rigid-body part of a state.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Body {
    pub p: Vector3<f64>,
    pub r: Matrix3<f64>,
    pub v: Vector3<f64>,
    pub omega: Vector3<f64>,
    pub alpha: PairVector,
    pub alpha_d: PairVector,
}

impl Body {
    #[inline(always)]
    pub fn of(x: &ElasticState) -> Self {
        Body {
            p: x.fixed_rows::<3>(0).into_owned(),
            r: rotation(&x.fixed_rows::<QUATERNION>(3).into_owned()),
            v: x.fixed_rows::<3>(7).into_owned(),
            omega: x.fixed_rows::<3>(10).into_owned(),
            alpha: x.fixed_rows::<PAIRS>(13).into_owned(),
            alpha_d: x.fixed_rows::<PAIRS>(17).into_owned(),
        }
    }
}

impl ElasticModel {
    /// The elastic model of `robot`.
    pub fn new(robot: &Robot) -> Self {
        let f = &robot.params().frame;
        ElasticModel {
            cables: CableSet::new(robot),
            mass: robot.mass(),
            inertia: body_inertia(robot, Payload::NONE),
            gravity: robot.gravity(),
            drum_inertia: robot.drum_inertia(),
            drum_friction: robot.drum_friction(),
            frame: [f.width, f.length, f.height],
        }
    }

    /// Net cable force and moment about the EE centre (world axes) and the
    /// eight tensions, at a body state.
    #[inline(always)]
    pub(crate) fn cable_wrench(
        &self,
        b: &Body,
    ) -> Result<(Vector3<f64>, Vector3<f64>, [f64; CABLES])> {
        self.cables
            .wrench(&b.p, &b.r, &b.v, &b.omega, &b.alpha, &b.alpha_d)
    }

    /// The eight cable tensions at state `x`, N.
    pub fn tensions(&self, x: &ElasticState) -> Result<[f64; CABLES]> {
        Ok(self.cable_wrench(&Body::of(x))?.2)
    }

    /// x' at state `x` with drum torques `tau` (N m, > 0 reels in) and
    /// `payload` held, and the eight tensions there. With `hold_drums` the
    /// drums do not move (alpha'' = 0; alpha' is left as it is).
    #[inline]
    pub fn derivative(
        &self,
        x: &ElasticState,
        tau: &PairVector,
        payload: Payload,
        hold_drums: bool,
    ) -> Result<(ElasticState, [f64; CABLES])> {
        crate::math::simd::dispatch! {{
        let b = Body::of(x);
        let (force, moment, t) = self.cable_wrench(&b)?;
        let m = self.mass + payload.mass;
        let acc = force / m - Vector3::new(0.0, 0.0, self.gravity);
        let ib = self.inertia + Vector3::new(0.0, 0.0, payload.inertia_z);
        // I_w = R I_b R^T: work in body axes, where I_b is diagonal.
        let w_body = b.r.tr_mul(&b.omega);
        let gyro = w_body.cross(&ib.component_mul(&w_body));
        let dw_body = (b.r.tr_mul(&moment) - gyro).component_div(&ib);
        let domega = b.r * dw_body;
        let q = x.fixed_rows::<QUATERNION>(3).into_owned();
        let dq = quaternion_rate(&q, &b.omega);
        let alpha_dd = if hold_drums {
            PairVector::zeros()
        } else {
            let pair = PairVector::from_fn(|i, _| t[2 * i] + t[2 * i + 1]);
            (self.cables.radius.component_mul(&pair)
                - tau
                - self.drum_friction.component_mul(&b.alpha_d))
            .component_div(&self.drum_inertia)
        };
        let mut d = ElasticState::zeros();
        d.fixed_rows_mut::<3>(0).copy_from(&b.v);
        d.fixed_rows_mut::<QUATERNION>(3).copy_from(&dq);
        d.fixed_rows_mut::<3>(7).copy_from(&acc);
        d.fixed_rows_mut::<3>(10).copy_from(&domega);
        d.fixed_rows_mut::<PAIRS>(13).copy_from(&b.alpha_d);
        d.fixed_rows_mut::<PAIRS>(17).copy_from(&alpha_dd);
        Ok((d, t))
        }}
    }

    /// Total energy at `x`, J: kinetic (EE and drums) + m g z + the elastic
    /// energy sum k_j e_j^2 / 2 of the taut cables (k_j at the current rest
    /// length, exact while the drums are held).
    pub fn energy(&self, x: &ElasticState, payload: Payload) -> Result<f64> {
        let b = Body::of(x);
        let m = self.mass + payload.mass;
        let ib = self.inertia + Vector3::new(0.0, 0.0, payload.inertia_z);
        let wb = b.r.tr_mul(&b.omega);
        let mut e = 0.5 * m * b.v.norm_squared()
            + 0.5 * wb.dot(&ib.component_mul(&wb))
            + 0.5 * b.alpha_d.dot(&self.drum_inertia.component_mul(&b.alpha_d))
            + m * self.gravity * b.p.z;
        for j in 0..CABLES {
            let c = self
                .cables
                .cable(j, &b.p, &b.r, &b.v, &b.omega, b.alpha[j / 2], 0.0)?;
            if c.stretch > 0.0 {
                e += 0.5 * c.stiffness * c.stretch * c.stretch;
            }
        }
        Ok(e)
    }

    /// Checks that every cable attachment lies in the frame box; the error
    /// names the time `t` and the first cable outside.
    #[inline]
    pub fn check_in_frame(&self, x: &ElasticState, t: f64) -> Result<()> {
        let p: Vector3<f64> = x.fixed_rows::<3>(0).into_owned();
        let r = rotation(&x.fixed_rows::<QUATERNION>(3).into_owned());
        let [w, l, h] = self.frame;
        let a: [Vector3<f64>; CABLES] = std::array::from_fn(|j| p + r * self.cables.attach[j]);
        let inside = |a: &Vector3<f64>| {
            (0.0..=w).contains(&a.x) && (0.0..=l).contains(&a.y) && (0.0..=h).contains(&a.z)
        };
        // All eight at once (no early exit: selects, not branches).
        if a.iter().fold(true, |ok, a| ok & inside(a)) {
            return Ok(());
        }
        let j = a.iter().position(|a| !inside(a)).expect("one is outside");
        Err(self.left_frame(t, j, &a[j]))
    }

    /// The error of cable `j` whose attachment `a` left the frame at `t`.
    #[cold]
    fn left_frame(&self, t: f64, j: usize, a: &Vector3<f64>) -> Error {
        let [width, length, height] = self.frame;
        Error::CableLeftFrame {
            time: t,
            cable: j,
            pair: j / 2,
            side: side(j),
            point: (*a).into(),
            width,
            length,
            height,
        }
    }
}

/// The energy at `x` with `payload`, refused when it overflows (the error
/// names `field`, the input that makes it so).
fn check_energy(
    field: &str,
    model: &ElasticModel,
    x: &ElasticState,
    payload: Payload,
) -> Result<f64> {
    let e = model.energy(x, payload)?;
    if e.is_finite() {
        Ok(e)
    } else {
        Err(Error::invalid(
            field,
            "the given value",
            format!("the plant's energy there is {e} J (it overflows f64)"),
        ))
    }
}

/// The elastic state at position `p` and rotation `r` with drums `alpha`,
/// everything at rest. Errors: a rotation that is not finite
/// ([`Error::NonFiniteResult`] at the rigid pose `q`).
pub fn state_at(
    q: &[f64; DOF],
    p: &Vector3<f64>,
    r: &Matrix3<f64>,
    alpha: &PairVector,
) -> Result<ElasticState> {
    let quat = super::body::quaternion("rotation", q, r)?;
    let mut x = ElasticState::zeros();
    x.fixed_rows_mut::<3>(0).copy_from(p);
    x.fixed_rows_mut::<QUATERNION>(3).copy_from(&quat);
    x.fixed_rows_mut::<PAIRS>(13).copy_from(alpha);
    Ok(x)
}

/// The 6-DOF end-effector of `docs/model.md` on eight elastic, tension-only cables
/// wound on the four drums, integrated by RK4 (docs/elastic.md).
///
/// Owns its data (no borrow of the [`Robot`]); does not allocate.
///
/// ```
/// use cspr_core::{ElasticPlant, Payload, Robot};
/// let robot = Robot::paper();
/// let mut plant = ElasticPlant::new(&robot, &robot.home(), Payload::NONE, true).unwrap();
/// let hold = plant.holding_torques();
/// plant.step(&hold, 1e-4).unwrap();
/// // Settled: the EE hangs 0.35 mm below home and stays there.
/// let sag = robot.home().z - plant.state_vector()[2];
/// assert!((sag - 3.5e-4).abs() < 0.1e-4, "{sag}");
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElasticPlant {
    model: ElasticModel,
    x: ElasticState,
    t: f64,
    payload: Payload,
    hold_drums: bool,
    hold_torques: PairVector,
}

impl ElasticPlant {
    /// The plant of `robot` carrying `payload`. With `settle`, at the
    /// elastic equilibrium of pose `q0` (drums at IK(q0), at rest); without,
    /// at `q0` itself with the drums at IK(q0), every cable unstretched.
    ///
    /// Errors: a pose outside the frame, no equilibrium or one out of
    /// bounds (see [`Robot::elastic_equilibrium`], the pose named `q0`), a
    /// bad payload, a start with a cable attachment outside the frame
    /// ([`Error::InvalidArgument`] naming `q0`).
    pub fn new(robot: &Robot, q0: &PoseVector, payload: Payload, settle: bool) -> Result<Self> {
        robot.check_pose("q0", q0)?;
        payload.validate()?;
        let model = ElasticModel::new(robot);
        let pose: [f64; DOF] = (*q0).into();
        let (x, hold) = if settle {
            let eq = robot.elastic_equilibrium_named("q0", q0, payload)?;
            let x = state_at(&pose, &eq.position, &eq.rotation, &eq.alpha)?;
            (x, eq.torques)
        } else {
            let alpha = robot.motor_angles(q0);
            let x = state_at(&pose, &q0.xyz(), &super::body::rotation_z(q0.w), &alpha)?;
            (x, PairVector::zeros())
        };
        let mut plant = ElasticPlant {
            model,
            x,
            t: 0.0,
            payload,
            hold_drums: false,
            hold_torques: hold,
        };
        plant.set_state(&x).map_err(|e| match e {
            Error::CableLeftFrame { cable, point, .. } => Error::invalid(
                "q0",
                crate::error::Nums(&pose),
                format!(
                    "the start puts the attachment of cable {cable} at {} m, outside the frame",
                    crate::error::Nums(&point)
                ),
            ),
            e => e,
        })?;
        Ok(plant)
    }

    /// The fixed data of the model.
    pub fn model(&self) -> &ElasticModel {
        &self.model
    }

    /// The state vector (p, q, v, omega, alpha, alpha').
    pub fn state_vector(&self) -> ElasticState {
        self.x
    }

    /// Sets the state: every entry finite (error names `state[i]`), the
    /// quaternion of unit norm within [`QUATERNION_TOLERANCE`] (then
    /// normalised), every attachment inside the frame, a finite energy.
    pub fn set_state(&mut self, x: &ElasticState) -> Result<()> {
        check_all_finite("state", x.as_slice())?;
        let mut x = *x;
        let n = x.fixed_rows::<QUATERNION>(3).norm();
        if (n - 1.0).abs() > QUATERNION_TOLERANCE {
            return Err(Error::NonUnitQuaternion {
                field: "state[3..7]".into(),
                norm: n,
                tolerance: QUATERNION_TOLERANCE,
            });
        }
        x.fixed_rows_mut::<QUATERNION>(3).unscale_mut(n);
        self.model.check_in_frame(&x, self.t)?;
        // The rest lengths must be positive.
        self.model.tensions(&x)?;
        check_energy("state", &self.model, &x, self.payload)?;
        self.x = x;
        Ok(())
    }

    /// Simulated time since construction, s.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The payload carried.
    pub fn payload(&self) -> Payload {
        self.payload
    }

    /// Sets the payload (a point mass at the EE centre unless it has an
    /// inertia). Errors: a negative or non-finite mass or inertia.
    pub fn set_payload(&mut self, payload: Payload) -> Result<()> {
        payload.validate()?;
        check_energy("payload", &self.model, &self.x, payload)?;
        self.payload = payload;
        Ok(())
    }

    /// With `hold`, the drums are held still (alpha'' = 0); the default is free drums.
    pub fn set_hold_drums(&mut self, hold: bool) {
        self.hold_drums = hold;
    }

    /// The holding torques of the settled start, N m (zero without `settle`).
    pub fn holding_torques(&self) -> PairVector {
        self.hold_torques
    }

    /// `(Q, roll_pitch)`: Q = (x, y, z, yaw) of the EE centre, m and rad, and
    /// (roll, pitch), rad, with R = R_z(yaw) R_y(pitch) R_x(roll).
    pub fn pose(&self) -> (PoseVector, [f64; 2]) {
        let b = Body::of(&self.x);
        let rpy = roll_pitch_yaw(&b.r);
        (PoseVector::new(b.p.x, b.p.y, b.p.z, rpy.z), [rpy.x, rpy.y])
    }

    /// Per-cable tensions at the current state: pair `i`, `[upper, lower]`, N.
    pub fn tensions(&self) -> Result<CableTensions> {
        Ok(by_pair(&self.model.tensions(&self.x)?))
    }

    /// Total energy, J ([`ElasticModel::energy`]); finite for every state
    /// the plant accepts (an error otherwise).
    pub fn energy(&self) -> Result<f64> {
        check_energy("state", &self.model, &self.x, self.payload)
    }

    /// One RK4 step of `h` (s) with `tau` (N m) held; the quaternion is
    /// normalised after the step. Returns the eight tensions at the step's
    /// start. Errors: a non-finite state, an attachment outside the frame
    /// (with the time and the cable), a cable wound past its exit.
    #[inline]
    pub fn step(&mut self, tau: &PairVector, h: f64) -> Result<[f64; CABLES]> {
        crate::math::simd::dispatch! {{
        let mut start = [0.0; CABLES];
        let (model, payload, hold) = (&self.model, self.payload, self.hold_drums);
        let mut first = true;
        let f = |_t: f64, x: &ElasticState| {
            let (d, t) = model.derivative(x, tau, payload, hold)?;
            if first {
                start = t;
                first = false;
            }
            Ok::<_, Error>(d)
        };
        let mut next = rk4_step(f, self.t, &self.x, h)?;
        let t_next = self.t + h;
        if let Some(i) = next.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFinite {
                field: format!("elastic plant state[{i}] at t = {t_next} s"),
                value: next[i],
            });
        }
        let n = next.fixed_rows::<QUATERNION>(3).norm();
        next.fixed_rows_mut::<QUATERNION>(3).unscale_mut(n);
        self.model.check_in_frame(&next, t_next)?;
        self.x = next;
        self.t = t_next;
        Ok(start)
        }}
    }

    /// [`Plant::advance`] with the eight cable tensions at each substep's
    /// start: `observe(j, tensions)`.
    #[inline]
    pub fn advance_cables<F: FnMut(usize, &[f64; CABLES])>(
        &mut self,
        tau: &PairVector,
        payload: Payload,
        dt: f64,
        substeps: usize,
        mut observe: F,
    ) -> Result<()> {
        self.payload = payload;
        let h = dt / substeps as f64;
        for j in 0..substeps {
            let t = self.step(tau, h)?;
            observe(j, &t);
        }
        Ok(())
    }
}

impl Plant for ElasticPlant {
    /// Q = (x, y, z, yaw) and Q' = (v, yaw'), m, rad, m/s, rad/s.
    #[inline]
    fn state(&self) -> Result<State> {
        let b = Body::of(&self.x);
        let (q, _) = self.pose();
        Ok(State {
            q,
            qd: PoseVector::new(b.v.x, b.v.y, b.v.z, yaw_rate(&b.r, &b.omega)),
        })
    }

    #[inline]
    fn drums(&self) -> Result<(PairVector, PairVector)> {
        Ok((
            self.x.fixed_rows::<PAIRS>(13).into_owned(),
            self.x.fixed_rows::<PAIRS>(17).into_owned(),
        ))
    }

    /// Pair tensions T_iu + T_il at each substep's start.
    #[inline]
    fn advance<F: FnMut(usize, &PairVector)>(
        &mut self,
        tau: &PairVector,
        payload: Payload,
        dt: f64,
        substeps: usize,
        mut observe: F,
    ) -> Result<()> {
        self.advance_cables(tau, payload, dt, substeps, |j, t| {
            observe(j, &PairVector::from_fn(|i, _| t[2 * i] + t[2 * i + 1]))
        })
    }

    fn cable_tensions(&self) -> Result<Option<CableTensions>> {
        self.tensions().map(Some)
    }

    fn roll_pitch(&self) -> Result<Option<[f64; 2]>> {
        Ok(Some(self.pose().1))
    }
}
