#![doc = include_str!("../README.md")]
//! The `cspr` crate is the public facade: it re-exports [`cspr_core`], the physics.

pub use cspr_core::*;
