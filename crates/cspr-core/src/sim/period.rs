//! One control period: measure, control, advance the plant.

use crate::control::{ControlLoop, ControlOutput};
use crate::error::{Error, Result};
use crate::integrate::State;
use crate::model::robot::Robot;
use crate::model::sizes::PairVector;
use crate::plant::{Plant, RigidPlant};
use crate::reference::Reference;

/// One control period, as [`tick`] returns it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tick {
    /// The controller's output at the control instant (with its reference sample).
    pub control: ControlOutput,
    /// Drum angles measured at the control instant, rad.
    pub alpha: PairVector,
    /// Plant state at the end of the period.
    pub next: State,
    /// Per pair, the lowest tension observed over the substep starts, N.
    pub min_tension: PairVector,
}

/// One control period: measure the drums of state `x` at time `t`, run the
/// controller, then integrate the rigid plant `plant` over `dt` (s) with
/// `substeps` RK4 steps, the torque and the reference's payload held
/// ([`tick_plant`] on a [`RigidPlant`]).
///
/// `observe(t_s, tension, segment)` is called at every substep start with
/// the pair tensions there (N). Does not allocate. Options are not checked
/// here (see [`SimOptions::validate`](crate::sim::SimOptions::validate)).
///
/// Errors: a singular matrix in the controller or the plant, a non-finite
/// state.
#[inline]
pub fn tick<R, F>(
    plant: &Robot,
    control: &mut ControlLoop<'_, R>,
    t: f64,
    x: &State,
    dt: f64,
    substeps: usize,
    observe: F,
) -> Result<Tick>
where
    R: Reference + ?Sized,
    F: FnMut(f64, &PairVector, usize),
{
    crate::math::simd::dispatch! {{
    tick_plant(
        &mut RigidPlant::new(plant, *x),
        control,
        t,
        dt,
        substeps,
        observe,
    )
    }}
}

/// One control period on any [`Plant`]: measure its drums at time `t`, run
/// the controller, then advance the plant over `dt` (s) in `substeps`
/// steps with the torque and the reference's payload held.
///
/// `observe(t_s, tension, segment)` is called once per substep with the
/// plant's pair tensions (N) and `t_s = t + j dt / substeps`. Allocates
/// nothing itself. Errors: those of the controller and the plant, a
/// non-finite plant state at the end of the period.
#[inline(always)]
pub fn tick_plant<P, R, F>(
    plant: &mut P,
    control: &mut ControlLoop<'_, R>,
    t: f64,
    dt: f64,
    substeps: usize,
    mut observe: F,
) -> Result<Tick>
where
    P: Plant,
    R: Reference + ?Sized,
    F: FnMut(f64, &PairVector, usize),
{
    let (alpha, alpha_d) = plant.drums()?;
    let out = *control.update(t, &alpha, &alpha_d)?;
    let h = dt / substeps as f64;
    let segment = out.reference.segment;
    let mut min_tension = PairVector::repeat(f64::INFINITY);
    plant.advance(
        &out.tau,
        out.reference.payload,
        dt,
        substeps,
        |j, tension| {
            observe(t + j as f64 * h, tension, segment);
            min_tension = min_tension.inf(tension);
        },
    )?;
    let next = plant.state()?;
    check_plant_state(&next, t + dt)?;
    Ok(Tick {
        control: out,
        alpha,
        next,
        min_tension,
    })
}

/// [`Error::NonFinite`] when the plant state `x` at time `t` (s) has a
/// non-finite entry.
#[inline]
pub(crate) fn check_plant_state(x: &State, t: f64) -> Result<()> {
    match x.q.iter().chain(x.qd.iter()).find(|v| !v.is_finite()) {
        Some(v) => Err(Error::NonFinite {
            field: format!("plant state at t = {t} s"),
            value: *v,
        }),
        None => Ok(()),
    }
}
