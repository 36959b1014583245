//! Fixed-step integration: a generic, allocation-free classical RK4, and the
//! robot's 8-dimensional state `x = (Q, Q')`.

use nalgebra::SVector;

use crate::dynamics::{Accel, Payload};
use crate::error::{check_result, Result};
use crate::math::Lane;
use crate::model::robot::Robot;
use crate::model::sizes::{PairVector, PoseVector, StateVector, DOF, STATE};

/// The robot's mechanical state. `Copy`, 64 bytes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct State {
    /// Pose Q = [x, y, z, delta], m and rad.
    pub q: PoseVector,
    /// Pose rate Q', m/s and rad/s.
    pub qd: PoseVector,
}

impl State {
    /// At rest at pose `q`.
    pub fn at_rest(q: PoseVector) -> Self {
        State {
            q,
            qd: PoseVector::zeros(),
        }
    }

    /// As a vector `(Q, Q')`.
    #[inline]
    pub fn to_vector(&self) -> StateVector {
        StateVector::from_fn(|i, _| if i < DOF { self.q[i] } else { self.qd[i - DOF] })
    }

    /// From a vector `(Q, Q')`.
    #[inline]
    pub fn from_vector(x: &StateVector) -> Self {
        State {
            q: x.fixed_rows::<DOF>(0).into_owned(),
            qd: x.fixed_rows::<DOF>(DOF).into_owned(),
        }
    }
}

/// One classical Runge-Kutta step of size `h` for `x' = f(t, x)`.
///
/// Generic over the number type ([`Lane`]: one run, or four in lanes), the
/// state size and the error type of `f`, so the same code
/// integrates the robot, a robot plus extra states (an energy integral, a
/// controller state), or any other plant. Does not allocate.
///
/// ```
/// use nalgebra::SVector;
/// // x' = -x from x = 1: one step of 0.1 against exp(-0.1).
/// let x = SVector::<f64, 1>::new(1.0);
/// let next = cspr_core::rk4_step(|_t, x: &SVector<f64, 1>| Ok::<_, ()>(-x), 0.0, &x, 0.1).unwrap();
/// assert!((next[0] - (-0.1f64).exp()).abs() < 1e-6);
/// ```
#[inline]
pub fn rk4_step<T: Lane, const N: usize, E, F>(
    f: F,
    t: T,
    x: &SVector<T, N>,
    h: T,
) -> Result<SVector<T, N>, E>
where
    F: FnMut(T, &SVector<T, N>) -> Result<SVector<T, N>, E>,
{
    rk4(&mut Closure(f), t, x, h)
}

/// The right-hand side `f(t, x)` of an ODE, for [`rk4`].
pub(crate) trait Rhs<T: Lane, const N: usize> {
    /// The error of an evaluation.
    type Error;
    /// `x' = f(t, x)`.
    fn eval(&mut self, t: T, x: &SVector<T, N>) -> Result<SVector<T, N>, Self::Error>;
}

/// A closure as an [`Rhs`].
struct Closure<F>(F);

impl<T: Lane, const N: usize, E, F> Rhs<T, N> for Closure<F>
where
    F: FnMut(T, &SVector<T, N>) -> Result<SVector<T, N>, E>,
{
    type Error = E;
    #[inline(always)]
    fn eval(&mut self, t: T, x: &SVector<T, N>) -> Result<SVector<T, N>, E> {
        (self.0)(t, x)
    }
}

/// The classical RK4 step of [`rk4_step`], over an [`Rhs`]: a hot path
/// whose right-hand side is an always-inlined method rather than a
/// closure, so that the whole step is compiled as one function.
#[inline(always)]
pub(crate) fn rk4<T: Lane, const N: usize, F: Rhs<T, N>>(
    f: &mut F,
    t: T,
    x: &SVector<T, N>,
    h: T,
) -> Result<SVector<T, N>, F::Error> {
    // Entry by entry, written out: nalgebra's element-wise operators are
    // iterators, which a hot path at `F64x4` does not afford.
    let along = |k: &SVector<T, N>, s: T| SVector::<T, N>::from_fn(|i, _| x[i] + k[i] * s);
    let half = T::splat(0.5) * h;
    let k1 = f.eval(t, x)?;
    let k2 = f.eval(t + half, &along(&k1, half))?;
    let k3 = f.eval(t + half, &along(&k2, half))?;
    let k4 = f.eval(t + h, &along(&k3, h))?;
    let (two, sixth) = (T::splat(2.0), h / T::splat(6.0));
    Ok(SVector::<T, N>::from_fn(|i, _| {
        x[i] + (k1[i] + (k2[i] + k3[i]) * two + k4[i]) * sixth
    }))
}

/// One RK4 step of the rigid plant, as [`Robot::rk4_in`] returns it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Rk4<T: Lane> {
    /// The state `(Q, Q')` at the end of the step.
    pub next: StateVector<T>,
    /// Pair tensions at the start of the step (its first stage), N.
    pub tension: PairVector<T>,
    /// Lanes where a stage failed ([`Robot::accel_in`]); their `next` and
    /// `tension` are meaningless.
    pub failed: T::Mask,
    /// In a failed lane, the pose of its first failed stage.
    pub failed_at: PoseVector<T>,
}

impl Robot {
    /// x' = (Q', Q'') for constant torques `tau`, with the full [`Accel`].
    #[inline]
    pub fn state_derivative(
        &self,
        x: &State,
        tau: &PairVector,
        payload: Payload,
    ) -> Result<(State, Accel)> {
        let a = self.accel(&x.q, &x.qd, tau, payload)?;
        Ok((State { q: x.qd, qd: a.qdd }, a))
    }

    /// One RK4 step of size `h` (s) with `tau` held constant (zero-order hold).
    ///
    /// ```
    /// use cspr_core::model::PoseVector;
    /// use cspr_core::{Payload, Robot, State};
    /// let robot = Robot::paper();
    /// let q = PoseVector::new(0.6, 0.6, 0.2, 0.0);
    /// let hold = robot.holding_torques(&q, Payload::NONE).unwrap();
    /// let next = robot.rk4_step(&State::at_rest(q), &hold, 1e-3, Payload::NONE).unwrap();
    /// assert!((next.q - q).amax() < 1e-12);
    /// ```
    #[inline]
    pub fn rk4_step(&self, x: &State, tau: &PairVector, h: f64, payload: Payload) -> Result<State> {
        crate::math::simd::dispatch! {{
        let step = self.rk4_in(&x.to_vector(), tau, payload.mass, payload.inertia_z, h);
        if step.failed {
            return Err(self.accel_error(&step.failed_at));
        }
        let next = check_result("rk4 step", &x.q.into(), step.next)?;
        Ok(State::from_vector(&next))
        }}
    }

    /// One RK4 step of size `h` (s) from `x = (Q, Q')` with `tau` held and
    /// a payload of `mass` (kg) and `inertia_z` (kg m^2): of one run, or of
    /// four runs in lanes, each with its own values. A lane whose stage
    /// fails is latched in [`Rk4::failed`] with the pose of that stage; the
    /// other lanes are not disturbed.
    #[inline(always)]
    pub(crate) fn rk4_in<T: Lane>(
        &self,
        x: &StateVector<T>,
        tau: &PairVector<T>,
        mass: T,
        inertia_z: T,
        h: T,
    ) -> Rk4<T> {
        let mut stage = Stage {
            robot: self,
            tau,
            mass,
            inertia_z,
            tension: None,
            failed: T::none(),
            failed_at: PoseVector::from([T::zero(); DOF]),
        };
        let next = match rk4(&mut stage, T::zero(), x, h) {
            Ok(next) => next,
            Err(never) => match never {},
        };
        Rk4 {
            next,
            tension: stage.tension.unwrap_or_else(PairVector::zeros),
            failed: stage.failed,
            failed_at: stage.failed_at,
        }
    }
}

/// The stages of [`Robot::rk4_in`]: the derivative `(Q', Q'')` and what
/// the step reports.
struct Stage<'a, T: Lane> {
    robot: &'a Robot,
    tau: &'a PairVector<T>,
    mass: T,
    inertia_z: T,
    tension: Option<PairVector<T>>,
    failed: T::Mask,
    failed_at: PoseVector<T>,
}

impl<T: Lane> Rhs<T, STATE> for Stage<'_, T> {
    type Error = std::convert::Infallible;
    #[inline(always)]
    fn eval(&mut self, _t: T, v: &StateVector<T>) -> Result<StateVector<T>, Self::Error> {
        let q = PoseVector::new(v[0], v[1], v[2], v[3]);
        let qd = PoseVector::new(v[4], v[5], v[6], v[7]);
        let (a, bad) = self
            .robot
            .accel_in(&q, &qd, self.tau, self.mass, self.inertia_z);
        if T::any(bad) {
            let new = bad & !self.failed;
            self.failed_at = self.failed_at.zip_map(&q, |at, q| T::select(new, q, at));
            self.failed = self.failed | bad;
        }
        // The first stage of an RK4 step is evaluated at the step's start.
        self.tension.get_or_insert(a.tension);
        let d = &a.qdd;
        Ok(StateVector::<T>::from([
            qd[0], qd[1], qd[2], qd[3], d[0], d[1], d[2], d[3],
        ]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector4;

    fn fig6_torques() -> Vector4<f64> {
        Vector4::from_fn(|i, _| 0.4956 + 0.1 * i as f64)
    }

    fn run(robot: &Robot, x0: State, tau: &Vector4<f64>, t_end: f64, h: f64, p: Payload) -> State {
        let n = (t_end / h).round() as usize;
        (0..n).fold(x0, |x, _| robot.rk4_step(&x, tau, h, p).unwrap())
    }

    #[test]
    fn rk4_is_fourth_order() {
        let robot = Robot::paper();
        let x0 = State::at_rest(Vector4::new(0.6, 0.6, 0.6, 0.0));
        let tau = robot.holding_torques(&x0.q, Payload::NONE).unwrap()
            + Vector4::new(0.02, -0.01, 0.015, 0.0);
        let t_end = 0.2;
        let reference = run(&robot, x0, &tau, t_end, 1e-4, Payload::NONE);
        let errs: Vec<f64> = [4e-3, 2e-3, 1e-3]
            .iter()
            .map(|&h| {
                (run(&robot, x0, &tau, t_end, h, Payload::NONE).to_vector() - reference.to_vector())
                    .amax()
            })
            .collect();
        for w in errs.windows(2) {
            let ratio = w[0] / w[1];
            assert!(
                (13.0..19.0).contains(&ratio),
                "errors {errs:?}, ratio {ratio}"
            );
        }
    }

    #[test]
    fn power_balance_along_rk4() {
        // Integrate the power as a ninth state: E(t) - E(0) = int P dt to O(h^4).
        let robot = Robot::paper();
        let p = Payload::point(0.1);
        let x0 = State::at_rest(Vector4::new(0.6, 0.6, 0.2, 0.0));
        let tau = fig6_torques() * 0.5;
        let f = |_t: f64, v: &SVector<f64, 9>| {
            let s = State {
                q: v.fixed_rows::<4>(0).into_owned(),
                qd: v.fixed_rows::<4>(4).into_owned(),
            };
            let (d, _) = robot.state_derivative(&s, &tau, p)?;
            let pw = robot.power(&s.q, &s.qd, &tau);
            Ok::<_, crate::Error>(SVector::<f64, 9>::from_fn(|i, _| match i {
                0..=3 => d.q[i],
                4..=7 => d.qd[i - 4],
                _ => pw,
            }))
        };
        let mut x = SVector::<f64, 9>::zeros();
        x.fixed_rows_mut::<8>(0).copy_from(&x0.to_vector());
        let e0 = robot.energy(&x0.q, &x0.qd, p);
        let h = 1e-4;
        let mut max_gap: f64 = 0.0;
        let mut scale: f64 = 0.0;
        for k in 0..3000 {
            x = rk4_step(f, k as f64 * h, &x, h).unwrap();
            let s = State::from_vector(&x.fixed_rows::<8>(0).into_owned());
            let de = robot.energy(&s.q, &s.qd, p) - e0;
            max_gap = max_gap.max((de - x[8]).abs());
            scale = scale.max(de.abs());
        }
        assert!(scale > 0.1, "the run must move: energy change {scale}");
        assert!(
            max_gap < 1e-9 * scale.max(1.0),
            "energy gap {max_gap}, scale {scale}"
        );
    }

    #[test]
    fn fig6_step_rises() {
        // From (0.6, 0.6, 0.2, 0) at rest, Fig. 6 torques exceed the holding
        // torque 0.2386 N m: the EE must move up fast.
        let robot = Robot::paper();
        let x0 = State::at_rest(Vector4::new(0.6, 0.6, 0.2, 0.0));
        let x = run(&robot, x0, &fig6_torques(), 0.05, 1e-4, Payload::NONE);
        assert!(x.q.z > 0.2 + 0.01, "{:?}", x.q);
    }
}
