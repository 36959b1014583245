//! cspr-core: the physics of cable-suspended parallel robots.
//!
//! The first robot is the 4-DOF, 8-cable, 4-motor pick-and-place robot of
//! Castillo-Garcia et al. (2018). Its equations, conventions and the
//! paper's errata are in `docs/model.md`. The modules stand in floors,
//! each importing only from the floors below it:
//!
//! 1. [`math`] (the [`math::Lane`] number type, `sin_cos`, the instruction
//!    set of the hot paths), [`error`], [`limits`], [`interrupt`];
//! 2. [`model`]: the immutable robot (frame, end-effector, cable pairs,
//!    drums), the paper's constants, and any cable robot
//!    ([`CableRobot`]: platform, cables, winches) with its files and
//!    importers;
//! 3. [`kinematics`]: cable geometry, motor angles, structure matrix,
//!    forward kinematics (of any cable robot in [`kinematics::general`]); [`statics`]: what the cables hold at rest
//!    (workspace maps);
//! 4. [`dynamics`]: rigid-cable forward and inverse dynamics, tensions;
//!    [`integrate`]: RK4 and the [`State`]; [`plant`]: the plant interface
//!    and the rigid plant; [`elastic`]: the 6-DOF plant on elastic,
//!    tension-only cables;
//! 5. [`reference`](mod@reference) and [`control`]: the reference a
//!    controller tracks, feedforward + cascade PD;
//! 6. [`sim`]: closed-loop simulation over a plant, its log and summary;
//! 7. [`trajectory`], [`scenario`], [`repair`]: pick-and-place paths, time
//!    laws, plans, scenarios and waypoint repair;
//! 8. [`batch`]: many runs in parallel, four per SIMD register;
//!    [`report`]: the text tables of results; [`fixture`]: the benches'
//!    state.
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
pub mod limits;
pub mod math;
pub mod model;
pub mod plant;
pub mod reference;
pub mod repair;
pub mod report;
pub mod scenario;
pub mod sim;
pub mod statics;
pub mod trajectory;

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
pub use math::simd::{simd_level, SimdLevel};
pub use model::{
    paper, Cable, CablePair, CableRobot, CableRobotSpec, Drum, EndEffector, Frame, Platform,
    PlatformKind, Pose, Robot, RobotParams, Winch,
};
pub use nalgebra;
pub use reference::{RefSample, Reference, SampledReference};
pub use scenario::{Move, Object, Scenario, Waypoint};
pub use sim::{simulate, Log, OnSlack, SimOptions, SimResult, SlackInterval, SlackStop, Summary};
pub use trajectory::{
    plan_pick_place, DurationRule, Feasibility, Plan, PlannerOptions, Segment, TimeLaw,
};
