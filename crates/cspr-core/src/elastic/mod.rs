//! The 6-DOF elastic-cable plant (beyond the paper; docs/elastic.md).
//!
//! The rigid model holds only while every pair is taut. This plant makes
//! the end-effector a free rigid body on eight elastic, tension-only
//! cables wound on the four drums, so that it can go slack, drop,
//! re-tension, sway, roll and pitch (docs/model.md, "Elastic cables").
//!
//! One idea per file: [`cables`] (the tension law), [`body`] (quaternions
//! and angles), [`plant`] (state, derivative, RK4, the
//! [`crate::plant::Plant`]), [`stiffness`] (the linearised wrench),
//! [`equilibrium`] (Newton), [`modes`] (natural frequencies, the stable
//! step). Closed-loop runs on this plant, with the per-cable log and
//! summary, are [`crate::sim::elastic`].

pub mod body;
pub mod cables;
pub mod equilibrium;
pub mod general;
pub mod general_modes;
pub mod modes;
pub mod plant;
pub mod stiffness;

pub use crate::model::elasticity::{CableElasticity, PerCable, DEFAULT_CA, DEFAULT_EA};
pub use equilibrium::ElasticEquilibrium;
pub use general::{GeneralElasticModel, GeneralElasticPlant};
pub use plant::{CableTensions, ElasticModel, ElasticPlant, ElasticState, STATE_LEN};

#[cfg(test)]
mod validation;
