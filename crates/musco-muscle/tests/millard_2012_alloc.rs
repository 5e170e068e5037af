//! `calc_dynamics`, `equilibrium` and curve evaluation do not allocate.

use musco_muscle::millard_2012::{Millard2012, Millard2012Params};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn evaluation_does_not_allocate() {
    let models: Vec<Millard2012> = [(0.1, false), (0.0, false), (0.1, true)]
        .iter()
        .map(|&(fiber_damping, ignore_tendon_compliance)| {
            Millard2012::new(Millard2012Params {
                fiber_damping,
                ignore_tendon_compliance,
                pennation_angle_at_optimal: 0.3,
                ..Default::default()
            })
            .unwrap()
        })
        .collect();
    let before = ALLOCS.load(Ordering::SeqCst);
    let mut acc = 0.0;
    for m in &models {
        for i in 0..200 {
            let s = i as f64 / 200.0;
            let out = m.calc_dynamics(s, 0.5, 0.05 + 0.1 * s, 0.25 + 0.1 * s, s - 0.5);
            acc += out.tendon_force + out.fiber_length_dot;
            acc += m
                .equilibrium_fiber_length(s, 0.25 + 0.1 * s, 0.0)
                .unwrap_or(0.0);
            acc += m
                .force_velocity_curve()
                .eval(2.0 * s - 1.0)
                .second_derivative;
        }
    }
    let after = ALLOCS.load(Ordering::SeqCst);
    assert!(acc.is_finite());
    assert_eq!(after - before, 0, "allocations during evaluation");
}
