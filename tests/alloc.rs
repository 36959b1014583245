//! The hot paths do not allocate: a counting global allocator proves it.
//!
//! Each check runs its closure once to warm up, then counts the heap
//! allocations of further calls on the current thread (the counter is
//! thread-local, so tests running in parallel do not disturb each other).
//! To cover a new hot path, add a test that calls [`assert_no_alloc`].

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::hint::black_box;

use cspr::nalgebra::Vector4;
use cspr::{Payload, Robot, State};

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
    static BYTES: Cell<usize> = const { Cell::new(0) };
}

fn count_one(bytes: usize) {
    // `try_with`: the thread-local may be gone while a thread shuts down.
    let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
    let _ = BYTES.try_with(|n| n.set(n.get() + bytes));
}

// SAFETY: every call is forwarded unchanged to the system allocator.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one(layout.size());
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count_one(layout.size());
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_one(new_size);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

/// Runs `f` once to warm up, then `calls` more times, and fails if those
/// calls allocated.
fn assert_no_alloc<R>(what: &str, calls: usize, mut f: impl FnMut() -> R) {
    black_box(f());
    let before = allocations();
    for _ in 0..calls {
        black_box(f());
    }
    let n = allocations() - before;
    assert_eq!(n, 0, "{what}: {n} allocations in {calls} calls");
}

/// The fixture of the benches ([`cspr::fixture::Fixture`]), in the order
/// of `benches/common`'s `setup`.
fn setup() -> (Robot, State, Payload, Vector4<f64>) {
    let f = cspr::fixture::Fixture::new();
    (f.robot, f.state, f.payload, f.tau)
}

/// The reference sample at rest on `q` carrying `payload`.
fn at_rest(q: &Vector4<f64>, payload: Payload) -> cspr::RefSample {
    cspr::RefSample {
        q: *q,
        qd: Vector4::zeros(),
        qdd: Vector4::zeros(),
        payload,
        segment: 0,
    }
}

#[test]
fn the_counter_sees_allocations() {
    // The proof is only as good as the counter: it must see a Vec.
    let before = allocations();
    black_box(vec![1.0f64; 16]);
    assert!(allocations() > before);
}

#[test]
fn forward_dynamics_does_not_allocate() {
    let (robot, x, payload, tau) = setup();
    assert_no_alloc("Robot::accel", 1000, || {
        robot.accel(&x.q, &x.qd, &tau, payload).unwrap()
    });
    assert_no_alloc("Robot::forward_dynamics", 1000, || {
        robot.forward_dynamics(&x.q, &x.qd, &tau, payload).unwrap()
    });
}

#[test]
fn kinematics_do_not_allocate() {
    let (robot, x, _, _) = setup();
    assert_no_alloc("Robot::cables", 1000, || robot.cables(&x.q));
    assert_no_alloc("Robot::motor_angles + structure_matrix", 1000, || {
        (robot.motor_angles(&x.q), robot.structure_matrix(&x.q))
    });
}

#[test]
fn rk4_step_does_not_allocate() {
    let (robot, x, payload, tau) = setup();
    let mut s = x;
    assert_no_alloc("Robot::rk4_step", 1000, || {
        s = robot.rk4_step(&s, &tau, 1e-4, payload).unwrap();
        s
    });
    assert!(s.q.iter().all(|v| v.is_finite()));
}

#[test]
fn controller_step_and_tick_do_not_allocate() {
    use cspr::control::{CascadePd, ControlLoop};
    use cspr::{ControllerConfig, RefSample, SampledReference};
    let (robot, x, _, _) = setup();
    let pd = CascadePd::new(&robot, &ControllerConfig::default()).unwrap();
    let r = RefSample {
        q: x.q,
        ..cspr::fixture::Fixture::new().reference
    };
    let alpha = robot.motor_angles(&x.q);
    let alpha_d = robot.motor_rates(&x.q, &x.qd);
    assert_no_alloc("CascadePd::compute", 1000, || {
        pd.compute(&r, &alpha, &alpha_d).unwrap()
    });
    let reference = SampledReference::new(1e-3, vec![r]).unwrap();
    let mut control = ControlLoop::new(&pd, &reference, 1e-3).unwrap();
    let mut t = 0.0;
    for substeps in [1, 10] {
        assert_no_alloc("sim::tick", 200, || {
            let out =
                cspr::sim::tick(&robot, &mut control, t, &x, 1e-3, substeps, |_, _, _| {}).unwrap();
            t += 1e-3;
            out
        });
    }
}

#[test]
fn elastic_step_and_tick_do_not_allocate() {
    use cspr::control::{CascadePd, ControlLoop};
    use cspr::{ControllerConfig, ElasticPlant, SampledReference};
    let (robot, x, payload, tau) = setup();
    let mut plant = ElasticPlant::new(&robot, &x.q, payload, true).unwrap();
    assert_no_alloc("ElasticPlant::step", 1000, || {
        plant.step(&tau, 1e-4).unwrap()
    });
    let pd = CascadePd::new(&robot, &ControllerConfig::default()).unwrap();
    let r = at_rest(&x.q, payload);
    let reference = SampledReference::new(1e-3, vec![r]).unwrap();
    let mut control = ControlLoop::new(&pd, &reference, 1e-3).unwrap();
    let mut plant = ElasticPlant::new(&robot, &x.q, payload, true).unwrap();
    let mut t = 0.0;
    assert_no_alloc("sim::tick_plant on ElasticPlant", 200, || {
        let out =
            cspr::sim::tick_plant(&mut plant, &mut control, t, 1e-3, 10, |_, _, _| {}).unwrap();
        t += 1e-3;
        out
    });
}

#[test]
fn an_elastic_run_over_the_log_limit_is_refused_before_allocating() {
    use cspr::control::CascadePd;
    use cspr::sim::elastic::{simulate_elastic, ElasticLog};
    use cspr::{ControllerConfig, Error, Log, RefSample, Reference, SimOptions};
    /// At rest at the fixture's pose for `duration` s, without storage.
    struct Hold(RefSample, f64);
    impl Reference for Hold {
        fn duration(&self) -> f64 {
            self.1
        }
        fn sample(&self, _t: f64) -> RefSample {
            self.0
        }
    }
    let (robot, x, payload, _) = setup();
    let r = at_rest(&x.q, payload);
    // One row more than both logs fit in the limit of one run; the run's
    // own log alone would fit (about 1.7 GB of it).
    let dt = 1e-3;
    let rows = cspr::limits::MAX_LOG_BYTES / (Log::ROW_BYTES + ElasticLog::ROW_BYTES) + 1;
    assert!(rows * Log::ROW_BYTES < cspr::limits::MAX_LOG_BYTES);
    let hold = Hold(r, (rows - 1) as f64 * dt);
    let pd = CascadePd::new(&robot, &ControllerConfig::default()).unwrap();
    let opts = SimOptions {
        dt,
        substeps: 10,
        ..Default::default()
    };
    let before = BYTES.with(Cell::get);
    let out = simulate_elastic(&robot, &hold, &pd, &opts, None);
    let bytes = BYTES.with(Cell::get) - before;
    match out {
        Err(Error::TooLarge { unit, size, .. }) => {
            assert_eq!(unit, "bytes of log");
            assert!(size > cspr::limits::MAX_LOG_BYTES as f64);
        }
        other => panic!("{other:?}"),
    }
    assert!(
        bytes < 1 << 16,
        "{bytes} bytes allocated before the refusal"
    );
}
