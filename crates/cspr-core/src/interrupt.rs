//! Cooperative interruption of long computations.
//!
//! A caller that can be interrupted (the Python bindings polling Ctrl-C, a
//! batch whose cancel flag is set) installs a hook for the duration of a
//! call with [`with_hook`]; the long loops of the core (the simulation
//! loop, forward kinematics, a batch's runs, and the planner through
//! [`check`]) ask it every [`EVERY`] steps with [`poll`], or every
//! [`EVERY`] units of work with a [`Poller`], and stop with
//! [`Error::Interrupted`] when it returns `true`.
//!
//! The hook is per thread: a loop sees the hook of the thread it runs on.
//! Without a hook, [`poll`] and [`check`] cost a counter test and a
//! thread-local read.
//!
//! ```
//! use cspr_core::{interrupt, Error};
//! let stop = || true;
//! let r = interrupt::with_hook(&stop, || interrupt::check("demo"));
//! assert_eq!(r, Err(Error::Interrupted { what: "demo" }));
//! assert_eq!(interrupt::check("demo"), Ok(()));
//! ```

use std::cell::Cell;

use crate::error::{Error, Result};

/// The interrupt hook: returns `true` when the computation must stop. It
/// may be called from the loop's thread only, every [`EVERY`] steps.
pub type Hook<'a> = &'a (dyn Fn() -> bool + 'a);

/// Steps between two calls of the hook in [`poll`]. A control step of the
/// simulation costs about a microsecond, so the hook is asked every few
/// milliseconds.
pub const EVERY: usize = 1024;

thread_local! {
    static HOOK: Cell<Option<&'static (dyn Fn() -> bool + 'static)>> = const { Cell::new(None) };
}

/// Restores the previous hook when dropped (also on unwinding).
struct Restore(Option<&'static (dyn Fn() -> bool + 'static)>);

impl Drop for Restore {
    fn drop(&mut self) {
        HOOK.with(|h| h.set(self.0));
    }
}

/// Runs `f` with `hook` as this thread's interrupt hook (nested calls see
/// the innermost hook), and restores the previous hook afterwards.
pub fn with_hook<T>(hook: Hook<'_>, f: impl FnOnce() -> T) -> T {
    // SAFETY: the reference is erased to 'static only while it is stored in
    // the thread-local slot, and `Restore` takes it out again before
    // `with_hook` returns or unwinds, so it is never used after `hook`'s
    // lifetime ends.
    let erased: &'static (dyn Fn() -> bool + 'static) = unsafe { std::mem::transmute(hook) };
    let _restore = Restore(HOOK.with(|h| h.replace(Some(erased))));
    f()
}

/// Whether this thread's hook asks to stop (`false` without a hook).
pub fn interrupted() -> bool {
    HOOK.with(|h| h.get()).is_some_and(|hook| hook())
}

/// [`Error::Interrupted`] naming `what` if this thread's hook asks to stop.
pub fn check(what: &'static str) -> Result<()> {
    if interrupted() {
        Err(Error::Interrupted { what })
    } else {
        Ok(())
    }
}

/// [`check`] at step `k` when `k` is a multiple of [`EVERY`].
#[inline]
pub fn poll(k: usize, what: &'static str) -> Result<()> {
    if k % EVERY == 0 {
        check(what)
    } else {
        Ok(())
    }
}

/// Asks the hook after every [`EVERY`] units of work, for loops whose
/// steps differ in cost (a control step of `substeps` RK4 steps counts
/// `substeps`).
#[derive(Debug, Clone, Copy)]
pub struct Poller {
    left: usize,
}

impl Default for Poller {
    /// Asks at the first [`Poller::tick`].
    fn default() -> Self {
        Poller { left: 0 }
    }
}

impl Poller {
    /// Counts `work` units; [`check`] when [`EVERY`] have passed since the
    /// last time (and at the first call).
    #[inline]
    pub fn tick(&mut self, work: usize, what: &'static str) -> Result<()> {
        if self.left == 0 {
            self.left = EVERY;
            check(what)?;
        }
        self.left = self.left.saturating_sub(work.max(1));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    #[test]
    fn hooks_nest_and_are_restored() {
        let yes = || true;
        let no = || false;
        with_hook(&no, || {
            assert!(!interrupted());
            with_hook(&yes, || assert!(interrupted()));
            assert!(!interrupted());
        });
        assert!(!interrupted());
    }

    #[test]
    fn restored_after_a_panic() {
        let yes = || true;
        let r = std::panic::catch_unwind(|| with_hook(&yes, || panic!("inside")));
        assert!(r.is_err());
        assert!(!interrupted());
    }

    #[test]
    fn poll_asks_every_few_thousand_steps() {
        let calls = AtomicUsize::new(0);
        let count = || {
            calls.fetch_add(1, Ordering::Relaxed);
            false
        };
        with_hook(&count, || {
            for k in 0..10 * EVERY {
                poll(k, "test").unwrap();
            }
        });
        assert_eq!(calls.load(Ordering::Relaxed), 10);
    }

    #[test]
    fn the_poller_counts_work() {
        let calls = AtomicUsize::new(0);
        let count = || {
            calls.fetch_add(1, Ordering::Relaxed);
            false
        };
        with_hook(&count, || {
            let mut p = Poller::default();
            // 100 steps of 512 units: asked at the first and every second step.
            for _ in 0..100 {
                p.tick(512, "test").unwrap();
            }
            // Units of 10 000 (above EVERY): asked at every step.
            let mut p = Poller::default();
            for _ in 0..10 {
                p.tick(10_000, "test").unwrap();
            }
        });
        assert_eq!(calls.load(Ordering::Relaxed), 50 + 10);
    }

    #[test]
    fn the_hook_is_per_thread() {
        let yes = || true;
        with_hook(&yes, || {
            std::thread::scope(|s| {
                s.spawn(|| assert!(!interrupted())).join().unwrap();
            });
            assert!(interrupted());
        });
    }
}

/// The planner, the workspace map and the waypoint repair stop on the hook.
#[cfg(test)]
mod planner_tests {
    use super::with_hook;
    use crate::nalgebra::Vector4;
    use crate::statics::workspace::{workspace, StaticBounds};
    use crate::trajectory::{DurationRule, PlannerOptions, Segment};
    use crate::{Error, Robot, Scenario};

    fn interrupted<T: std::fmt::Debug>(f: impl FnOnce() -> crate::Result<T>) -> bool {
        let yes = || true;
        let r = with_hook(&yes, f);
        assert!(matches!(r, Err(Error::Interrupted { .. })), "{r:?}");
        true
    }

    #[test]
    fn planning_stops_for_every_rule() {
        let robot = Robot::paper();
        let a = Vector4::new(0.5, 0.5, 0.3, 0.0);
        let b = Vector4::new(0.7, 0.6, 0.35, 0.1);
        for rule in [
            DurationRule::Az,
            DurationRule::Tension,
            DurationRule::Optimal,
            DurationRule::Taut,
            DurationRule::Level,
        ] {
            let o = PlannerOptions {
                rule,
                ..Default::default()
            };
            assert!(Segment::plan(&robot, &a, &b, 0.1.into(), &o).is_ok());
            assert!(interrupted(|| Segment::plan(
                &robot,
                &a,
                &b,
                0.1.into(),
                &o
            )));
        }
        assert!(interrupted(|| Scenario::paper().plan(&robot)));
    }

    #[test]
    fn workspace_and_repair_stop() {
        let robot = Robot::paper();
        let b = StaticBounds::default();
        assert!(interrupted(|| workspace(
            &robot,
            &[0.3, 0.6],
            &[0.6],
            &[0.3],
            &b
        )));
        assert!(interrupted(|| Scenario::paper().repaired(&robot, 0.5)));
    }
}
