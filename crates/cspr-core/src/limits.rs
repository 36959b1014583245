//! The documented bounds of cspr: the work and memory a call may ask for,
//! and the conditioning below which a solution is refused. Every bound is
//! checked before the work starts, with a typed error
//! ([`Error::TooLarge`], [`Error::IllConditioned`]); `docs/robustness.md`
//! lists them.

use std::cell::Cell;

use crate::error::{Error, Result};

/// Most control steps of one run (2^32, about 50 days at 1 kHz).
pub const MAX_STEPS: usize = 1 << 32;

/// Most bytes of one run's log (2 GiB). A batch with logs shares it: each
/// of its `n` logged runs may use `MAX_LOG_BYTES / n`. A run on the elastic
/// plant counts its elastic log too (roll, pitch and eight cable tensions a
/// row, [`crate::sim::elastic::ElasticLog::ROW_BYTES`]).
pub const MAX_LOG_BYTES: usize = 1 << 31;

/// Most RK4 substeps per control period.
pub const MAX_SUBSTEPS: usize = 10_000;

/// Most worker threads of a batch.
pub const MAX_THREADS: usize = 1024;

/// Most forward-kinematics iterations.
pub const MAX_FK_ITERATIONS: usize = 10_000;

/// Largest robot or scenario file read from disk, bytes (16 MiB).
pub const MAX_FILE_BYTES: u64 = 16 << 20;

/// Most cables (and winches) of a general robot
/// ([`crate::model::CableRobot`]), checked before anything is allocated.
pub const MAX_CABLES: usize = 1024;

/// Reciprocal condition number (1-norm) of the structure matrix below
/// which a pose is singular: the cable tensions that hold it would be
/// about `1 / rcond` times the weight, and lose that many digits.
pub const MIN_RCOND: f64 = 1e-8;

/// Shortest cable, m: below it the cable's direction, and with it the
/// structure matrix and its rate, is not defined.
pub const MIN_CABLE_LENGTH: f64 = 1e-6;

/// Stiffest cable accepted, EA in N (`cables.ea` of a robot file): a 10 mm
/// steel wire rope is about 1.6e7 N. Beyond about 1e13 N the cable forces
/// of the paper robot round to more than a thousandth of its weight, so its
/// elastic equilibrium could not be resolved
/// ([`crate::elastic::equilibrium::MAX_FORCE_ROUNDING`]).
pub const MAX_CABLE_EA: f64 = 1e10;

thread_local! {
    static LOG_LIMIT: Cell<usize> = const { Cell::new(MAX_LOG_BYTES) };
}

/// Runs `f` with the log limit of this thread lowered to `bytes` (at most
/// [`MAX_LOG_BYTES`]), for a caller that keeps several logs at once; the
/// previous limit is restored afterwards.
pub fn with_log_limit<T>(bytes: usize, f: impl FnOnce() -> T) -> T {
    struct Restore(usize);
    impl Drop for Restore {
        fn drop(&mut self) {
            LOG_LIMIT.with(|l| l.set(self.0));
        }
    }
    let _restore = Restore(LOG_LIMIT.with(|l| l.replace(bytes.min(MAX_LOG_BYTES))));
    f()
}

/// Checks that a log of `rows` rows of `row_bytes` bytes fits this
/// thread's log limit; `field` and `value` name the argument that sets the
/// row count (e.g. `dt`).
pub fn check_log(field: &str, value: f64, rows: usize, row_bytes: usize) -> Result<()> {
    let limit = LOG_LIMIT.with(Cell::get);
    let bytes = rows as f64 * row_bytes as f64;
    if bytes <= limit as f64 {
        Ok(())
    } else {
        Err(Error::TooLarge {
            field: field.to_string(),
            value: format!("{value:?}"),
            size: bytes,
            limit: limit as f64,
            unit: "bytes of log",
        })
    }
}

/// Number of samples `duration / dt + 1` of the instants `k dt` in
/// `[0, duration]`, refused above [`MAX_STEPS`] (never wrapped or
/// saturated). The tolerance (a millionth of a step) absorbs the rounding
/// of `duration / dt`. `duration` must be finite and >= 0, `dt` finite and
/// > 0 (checked by the callers).
pub fn sample_count(duration: f64, dt: f64) -> Result<usize> {
    let last = (duration / dt + 1e-6).floor();
    // NaN is refused too.
    if last.is_nan() || last >= MAX_STEPS as f64 {
        return Err(Error::TooLarge {
            field: "dt".into(),
            value: format!("{dt:?}"),
            size: last + 1.0,
            limit: MAX_STEPS as f64,
            unit: "control steps",
        });
    }
    Ok(last as usize + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiny_dt_is_refused_not_wrapped() {
        for dt in [1e-9, 1e-12, 1e-17, 1e-18, 1e-300, 5e-324] {
            match sample_count(10.0, dt) {
                Err(Error::TooLarge { field, size, .. }) => {
                    assert_eq!(field, "dt");
                    assert!(size > MAX_STEPS as f64);
                }
                other => panic!("dt = {dt}: {other:?}"),
            }
        }
        assert_eq!(sample_count(1.0, 1e-3).unwrap(), 1001);
        assert_eq!(sample_count(0.0, 1e-300).unwrap(), 1);
    }

    #[test]
    fn log_limit_is_checked_and_can_be_shared() {
        assert!(check_log("dt", 1e-3, 1000, 312).is_ok());
        let e = check_log("dt", 1e-9, MAX_LOG_BYTES / 312 + 1, 312).unwrap_err();
        assert!(
            matches!(
                e,
                Error::TooLarge {
                    unit: "bytes of log",
                    ..
                }
            ),
            "{e}"
        );
        with_log_limit(1000, || {
            assert!(check_log("dt", 1e-3, 4, 312).is_err());
            with_log_limit(usize::MAX, || {
                assert!(check_log("dt", 1e-3, MAX_LOG_BYTES, 2).is_err());
            });
        });
        assert!(check_log("dt", 1e-3, 4, 312).is_ok());
    }
}
