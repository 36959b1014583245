//! Statics: what the cables can hold at rest.
//!
//! - [`workspace`]: the pair-tension statics of the paper's robot over
//!   poses, yaw ranges and maps.

pub mod workspace;
