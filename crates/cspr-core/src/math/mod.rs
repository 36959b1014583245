//! The ground floor: the number types and the numerics every layer above
//! uses.
//!
//! - [`lane`]: the [`Lane`] number type of the hot paths (`f64`, or
//!   [`F64x4`] for four runs in the SIMD lanes);
//! - [`linalg`]: the fixed-size products and solves of the hot paths;
//! - [`dense`]: in-place solves of any size (the tension distribution);
//! - [`trig`]: the polynomial `sin_cos` of both paths;
//! - [`simd`]: the instruction set of the hot paths, chosen at run time.

pub mod dense;
pub mod lane;
pub mod linalg;
pub mod simd;
pub mod trig;

pub use lane::{F64x4, Lane, Mask4};
