//! cspr-core: the physics of cable-suspended parallel robots.
//!
//! The first robot is the 4-DOF, 8-cable, 4-motor pick-and-place robot of
//! Castillo-Garcia et al. (2018). Its equations, conventions and the
//! paper's errata are in `docs/model.md`. Modules, one concept each:
//!
//! - [`robot`]: the immutable model (frame, end-effector, cable pairs, drums);
//! - [`kinematics`]: cable geometry, motor angles, structure matrix, forward kinematics;
//! - [`dynamics`]: rigid-cable forward and inverse dynamics, statics, tensions;
//! - [`integrate`]: RK4 and the [`State`];
//! - [`reference`](mod@reference): the reference a controller tracks;
//! - [`trajectory`]: pick-and-place paths, time laws, durations, plans;
//! - [`scenario`]: pick-and-place scenarios and their files;
//! - [`control`]: feedforward + cascade PD, its tuning and its loop;
//! - [`sim`]: closed-loop simulation over a plant, its log and summary;
//! - [`elastic`]: the 6-DOF plant on elastic, tension-only cables;
//! - [`workspace`] and [`repair`]: static workspace maps and waypoint repair;
//! - [`batch`]: many runs in parallel; [`lanes`]: four runs per SIMD register;
//! - [`simd`]: the instruction set of the hot paths, chosen at run time;
//! - [`limits`], [`interrupt`]: bounds checked before work, Ctrl-C;
//! - [`paper`], [`fixture`]: the paper's constants, the benches' state;
//! - [`report`]: the text tables of results; [`error`]: the error type.
//!
//! Units are SI throughout; poses are `q = [x, y, z, delta]` in m and rad.
#![warn(missing_docs)]

pub mod batch;
pub mod control;
pub mod dynamics;
pub mod elastic;
pub mod error;
pub mod fixture;
pub mod integrate;
pub mod interrupt;
pub mod kinematics;
pub mod lanes;
pub mod limits;
pub mod paper;
pub mod reference;
pub mod repair;
pub mod report;
pub mod robot;
pub mod scenario;
pub mod sim;
pub mod simd;
pub mod trajectory;
pub mod workspace;

pub use batch::{
    simulate_batch, BatchControl, ControllerSpec, ModelError, Outcome, PlantKind, Run, Source,
};
pub use control::{
    tune_cascade_pd, CascadePd, ControlLoop, ControlOutput, ControllerConfig, Damping, Feedforward,
    Gains, MassModel,
};
pub use dynamics::{min_tension, slack_mask, Accel, Payload};
pub use elastic::{CableElasticity, ElasticEquilibrium, ElasticPlant};
pub use error::{Error, Result};
pub use integrate::{rk4_step, State};
pub use kinematics::{Cables, FkOptions};
pub use nalgebra;
pub use reference::{RefSample, Reference, SampledReference};
pub use robot::{CablePair, Drum, EndEffector, Frame, Robot, RobotParams};
pub use scenario::{Move, Object, Scenario, Waypoint};
pub use sim::{simulate, Log, OnSlack, SimOptions, SimResult, SlackInterval, SlackStop, Summary};
pub use simd::{simd_level, SimdLevel};
pub use trajectory::{
    plan_pick_place, DurationRule, Feasibility, Plan, PlannerOptions, Segment, TimeLaw,
};
