//! Evaluating the dynamics and stepping the integrators allocate nothing.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use generated::models::two_puma::{self, TwoPuma};
use generated::runtime::{Applied, Integrator, Road, Simulator, State, Stepper, Trajectory};

/// Counts every allocation of this test binary.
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
fn a_step_allocates_nothing() {
    let road = [
        Road::Sinusoid {
            amplitude: 0.09,
            wavelength: 0.6,
            speed: 2.0,
            offset: 1.0,
        },
        Road::Bump {
            start: 0.1,
            duration: 0.2,
            height: 0.05,
        },
        Road::Step {
            time: 0.05,
            height: 0.02,
        },
        Road::Table {
            times: vec![0.0, 0.5, 1.0],
            heights: vec![0.0, 0.03, 0.0],
        },
    ];
    let mut prescribed: [Option<Trajectory>; 12] = std::array::from_fn(|_| None);
    prescribed[7] = Some(Trajectory::Sinusoid {
        offset: 0.0,
        amplitude: 0.15,
        frequency: 8.0,
        phase: 0.0,
    });
    prescribed[8] = Some(Trajectory::Quintic {
        start: 0.0,
        end: 0.3,
        from: 0.0,
        to: 0.4,
    });
    let mut sim = Simulator::<TwoPuma, _, 12, 4>::new(
        two_puma::Params::default(),
        prescribed,
        road,
        |_, _: &State<12>| {
            let mut a = Applied::NONE;
            a.wrench[2] = 100.0;
            a
        },
    );
    let mut q = [0.0; 12];
    q[2] = 0.55;
    let mut qd = [0.0; 12];
    qd[0] = 2.0;
    for integrator in [
        Integrator::Rk4 { step: 1e-3 },
        Integrator::Adaptive {
            tolerance: 1e-9,
            max_step: 0.01,
        },
    ] {
        let mut state = State { q, qd };
        let mut t = 0.0;
        let mut stepper = Stepper::new(integrator);
        let before = ALLOCATIONS.load(Ordering::SeqCst);
        for k in 1..=20 {
            sim.advance(&mut stepper, &mut t, &mut state, 0.01 * k as f64)
                .unwrap();
        }
        let after = ALLOCATIONS.load(Ordering::SeqCst);
        assert!(stepper.steps() >= 20);
        assert_eq!(
            after - before,
            0,
            "{integrator:?}: {} allocations in 20 steps",
            after - before
        );
    }
}
