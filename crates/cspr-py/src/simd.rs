//! `cspr.simd()`: the instruction-set level of the hot paths.

use cspr_core::math::simd::{check_env, simd_level};
use pyo3::prelude::*;

use crate::errors::to_py;

/// The instruction-set level the hot paths run at: "baseline" (portable
/// x86-64, or any other architecture) or "x86-64-v3" (AVX2 + FMA), chosen
/// at import from the CPU and the environment variable CSPR_SIMD (auto,
/// baseline, x86-64-v3). Raises InvalidInputError naming CSPR_SIMD when its
/// value is unknown or asks for a level this CPU lacks (the baseline level
/// is then in use).
#[pyfunction]
pub fn simd() -> PyResult<&'static str> {
    check_env().map_err(to_py)?;
    Ok(simd_level().name())
}
