//! Run-time choice of the instruction set of the hot paths.
//!
//! The rigid dynamics ([`crate::Robot::accel`]), the RK4 step
//! ([`crate::Robot::rk4_step`]), the controller step
//! ([`crate::control::CascadePd::compute`]), the tick ([`crate::sim::tick()`])
//! and the whole run ([`crate::sim::simulate_plant`]) are each compiled
//! twice: for baseline x86-64 (SSE2, what any x86-64 CPU runs) and for
//! x86-64-v3 (AVX2, FMA, BMI1/2, F16C, LZCNT, MOVBE). At each of these entry
//! points `dispatch!` runs the x86-64-v3 copy when the CPU has those
//! features, else the baseline one. What the compiler inlines below an
//! entry point is compiled with the entry point's instruction set; the
//! functions it calls that are entry points themselves dispatch again (a
//! load and a well-predicted branch).
//!
//! [`simd_level`] reports the level in use. The environment variable
//! `CSPR_SIMD`, read once, chooses it: unset, empty or `auto` for the best
//! the CPU has, `baseline` for the portable path (to reproduce results of
//! another machine), `x86-64-v3` to insist on AVX2 + FMA. An unknown value,
//! or `x86-64-v3` on a CPU without it, gives the baseline level, and
//! [`check_env`] reports it as an error. Other architectures have the
//! baseline level only.
//!
//! The compiler does not contract `a * b + c` into a fused multiply-add
//! unless the code asks for one, so both levels do the same floating-point
//! operations: their results agree to 1e-12 relative (tested), and are in
//! practice bit-identical; at one level results are bit-identical whatever
//! the thread count.
//!
//! ```
//! let level = cspr_core::simd_level();
//! assert!(matches!(level.name(), "baseline" | "x86-64-v3"));
//! ```

use std::sync::atomic::{AtomicU8, Ordering};

use crate::error::{Error, Result};

/// An instruction-set level of the hot paths.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum SimdLevel {
    /// Portable code: baseline x86-64 (SSE2), or the target's default
    /// elsewhere.
    Baseline,
    /// x86-64-v3: AVX2, FMA, BMI1/2, F16C, LZCNT, MOVBE.
    X86_64V3,
}

impl SimdLevel {
    /// Every level, lowest first.
    pub const ALL: [SimdLevel; 2] = [SimdLevel::Baseline, SimdLevel::X86_64V3];

    /// `"baseline"` or `"x86-64-v3"`, as `CSPR_SIMD` spells it.
    pub fn name(self) -> &'static str {
        match self {
            SimdLevel::Baseline => "baseline",
            SimdLevel::X86_64V3 => "x86-64-v3",
        }
    }

    /// The level named `name` (as [`SimdLevel::name`]).
    pub fn from_name(name: &str) -> Option<SimdLevel> {
        SimdLevel::ALL.into_iter().find(|l| l.name() == name)
    }

    /// Whether this CPU can run the level.
    pub fn is_supported(self) -> bool {
        match self {
            SimdLevel::Baseline => true,
            SimdLevel::X86_64V3 => has_v3(),
        }
    }

    const fn code(self) -> u8 {
        match self {
            SimdLevel::Baseline => BASELINE,
            SimdLevel::X86_64V3 => V3,
        }
    }
}

impl std::fmt::Display for SimdLevel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

const UNKNOWN: u8 = 0;
const BASELINE: u8 = 1;
const V3: u8 = 2;

/// The level in use: `UNKNOWN` until first asked.
static LEVEL: AtomicU8 = AtomicU8::new(UNKNOWN);

#[cfg(target_arch = "x86_64")]
fn has_v3() -> bool {
    std::arch::is_x86_feature_detected!("avx2")
        && std::arch::is_x86_feature_detected!("fma")
        && std::arch::is_x86_feature_detected!("bmi1")
        && std::arch::is_x86_feature_detected!("bmi2")
        && std::arch::is_x86_feature_detected!("f16c")
        && std::arch::is_x86_feature_detected!("lzcnt")
        && std::arch::is_x86_feature_detected!("movbe")
}

#[cfg(not(target_arch = "x86_64"))]
fn has_v3() -> bool {
    false
}

/// The level `CSPR_SIMD` asks for: `Ok(None)` for the best available.
fn requested() -> Result<Option<SimdLevel>> {
    let value = match std::env::var("CSPR_SIMD") {
        Ok(v) => v,
        Err(std::env::VarError::NotPresent) => return Ok(None),
        Err(std::env::VarError::NotUnicode(v)) => {
            return Err(Error::invalid(
                "CSPR_SIMD",
                format!("{v:?}"),
                "must be auto, baseline or x86-64-v3",
            ))
        }
    };
    match value.trim() {
        "" | "auto" => Ok(None),
        name => match SimdLevel::from_name(name) {
            Some(level) if level.is_supported() => Ok(Some(level)),
            Some(level) => Err(Error::invalid(
                "CSPR_SIMD",
                level,
                "this CPU does not support that level",
            )),
            None => Err(Error::invalid(
                "CSPR_SIMD",
                name,
                "must be auto, baseline or x86-64-v3",
            )),
        },
    }
}

/// The level chosen from `CSPR_SIMD` and the CPU.
fn chosen() -> SimdLevel {
    match requested() {
        Ok(Some(level)) => level,
        Ok(None) if has_v3() => SimdLevel::X86_64V3,
        Ok(None) | Err(_) => SimdLevel::Baseline,
    }
}

/// The instruction-set level the hot paths run at (see the [module
/// docs](self)).
pub fn simd_level() -> SimdLevel {
    match level_code() {
        V3 => SimdLevel::X86_64V3,
        _ => SimdLevel::Baseline,
    }
}

/// Checks `CSPR_SIMD`: an error naming it when its value is not `auto`,
/// `baseline` or `x86-64-v3`, or asks for a level this CPU lacks (the hot
/// paths then run at the baseline level).
///
/// ```
/// // In this test the variable is unset or valid.
/// assert!(cspr_core::math::simd::check_env().is_ok() || std::env::var("CSPR_SIMD").is_ok());
/// ```
pub fn check_env() -> Result<()> {
    requested().map(|_| ())
}

/// Makes the hot paths run at `level` from now on, in every thread, and
/// returns the level used before. For comparisons of the levels in one
/// process; runs under way may see the change at their next entry point.
///
/// Errors: a level this CPU does not support.
pub fn set_simd_level(level: SimdLevel) -> Result<SimdLevel> {
    if !level.is_supported() {
        return Err(Error::invalid(
            "level",
            level,
            "this CPU does not support that level",
        ));
    }
    let before = simd_level();
    LEVEL.store(level.code(), Ordering::Relaxed);
    Ok(before)
}

#[inline(always)]
fn level_code() -> u8 {
    match LEVEL.load(Ordering::Relaxed) {
        UNKNOWN => init(),
        code => code,
    }
}

#[cold]
#[inline(never)]
fn init() -> u8 {
    let code = chosen().code();
    // Another thread may have chosen (or set) a level meanwhile: keep it.
    match LEVEL.compare_exchange(UNKNOWN, code, Ordering::Relaxed, Ordering::Relaxed) {
        Ok(_) => code,
        Err(existing) => existing,
    }
}

/// Whether the entry points run their x86-64-v3 copy. Used by `dispatch!`.
#[doc(hidden)]
#[inline(always)]
pub fn use_v3() -> bool {
    cfg!(target_arch = "x86_64") && level_code() == V3
}

/// Runs `f` compiled for x86-64-v3: `f` has this one call site, so the
/// compiler inlines it here, with these features. Used by `dispatch!`.
///
/// # Safety
///
/// The CPU must support x86-64-v3 ([`SimdLevel::is_supported`]).
#[doc(hidden)]
#[cfg(target_arch = "x86_64")]
#[target_feature(
    enable = "avx,avx2,fma,bmi1,bmi2,f16c,lzcnt,movbe,popcnt,sse3,ssse3,sse4.1,sse4.2"
)]
#[inline(never)]
pub unsafe fn v3<R, F: FnOnce() -> R>(f: F) -> R {
    f()
}

/// On other architectures there is no x86-64-v3 copy (`use_v3` is false).
///
/// # Safety
///
/// None needed; `unsafe` only to match the x86-64 signature.
#[doc(hidden)]
#[cfg(not(target_arch = "x86_64"))]
#[inline(always)]
pub unsafe fn v3<R, F: FnOnce() -> R>(f: F) -> R {
    f()
}

/// The body of an entry point, compiled twice and chosen at run time: the
/// x86-64-v3 copy when [`simd_level`] is `X86_64V3`, else the baseline
/// copy. `return` and `?` in the body work as in the function. The
/// baseline copy stays in the function, as before; the x86-64-v3 copy is a
/// function of its own.
///
/// ```ignore
/// pub fn accel(&self, ...) -> Result<Accel> {
///     crate::math::simd::dispatch! {{
///     ... the body, unchanged ...
///     }}
/// }
/// ```
macro_rules! dispatch {
    ($body:block) => {
        if $crate::math::simd::use_v3() {
            // SAFETY: `use_v3` is true only when the CPU supports x86-64-v3
            // (checked by `set_simd_level` and at the first use).
            #[allow(unused_unsafe, clippy::redundant_closure_call)]
            unsafe {
                $crate::math::simd::v3(|| $body)
            }
        } else {
            $body
        }
    };
}
pub(crate) use dispatch;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for level in SimdLevel::ALL {
            assert_eq!(SimdLevel::from_name(level.name()), Some(level));
            assert_eq!(level.to_string(), level.name());
        }
        assert_eq!(SimdLevel::from_name("avx512"), None);
        assert!(SimdLevel::Baseline.is_supported());
    }

    #[test]
    fn level_in_use_is_supported() {
        assert!(simd_level().is_supported());
    }
}
