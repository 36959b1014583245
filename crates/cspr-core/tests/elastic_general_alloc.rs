//! The RK4 step of the general elastic plant does not allocate.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use cspr_core::elastic::general::GeneralElasticPlant;
use cspr_core::model::CableRobot;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn a_step_does_not_allocate() {
    for name in ["paper", "point4", "ipanema1", "example_point_xz"] {
        let mut spec = CableRobot::builtin(name)
            .unwrap()
            .with_cable_elasticity(1e4, 1.0)
            .unwrap()
            .spec()
            .clone();
        spec.winches.iter_mut().for_each(|w| w.inertia = 1e-3);
        let robot = CableRobot::new(spec).unwrap();
        let angles = vec![-1e-3; robot.winch_count()];
        let mut plant = GeneralElasticPlant::new(&robot, &robot.home(), &angles, 0.1).unwrap();
        let tau = vec![0.01; robot.winch_count()];
        plant.step(&tau, 1e-4).unwrap();
        let before = ALLOCATIONS.load(Ordering::SeqCst);
        for _ in 0..100 {
            plant.step(&tau, 1e-4).unwrap();
        }
        let after = ALLOCATIONS.load(Ordering::SeqCst);
        assert_eq!(after, before, "{name}: {} allocations", after - before);
    }
}
