//! Statics: what the cables can hold at rest.
//!
//! - [`level`]: the eight cable tensions of the paper's robot held level
//!   (the drum-given split, its margin, the best split);
//! - [`workspace`]: the pair-tension statics of the paper's robot over
//!   poses, yaw ranges and maps.

pub mod level;
pub mod workspace;
