//! Evaluating the dynamics and stepping the integrators allocate nothing.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use generated::models::two_puma::{self, TwoPuma};
use generated::runtime::{Applied, Integrator, Road, Simulator, State, Stepper, Trajectory};

/// Counts every allocation, per thread: the tests run side by side and the harness allocates
/// on threads of its own.
struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // `try_with`: a thread being torn down has no counter left, and is not under test.
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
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
        let before = allocations();
        for k in 1..=20 {
            sim.advance(&mut stepper, &mut t, &mut state, 0.01 * k as f64)
                .unwrap();
        }
        let after = allocations();
        assert!(stepper.steps() >= 20);
        assert_eq!(
            after - before,
            0,
            "{integrator:?}: {} allocations in 20 steps",
            after - before
        );
    }
}

#[test]
fn a_linearization_allocates_nothing() {
    let p = two_puma::Params::default();
    let mut q = [0.1; two_puma::DOF];
    q[2] = 0.55;
    let (qd, tau, road, rate) = ([0.3; 12], [5.0; 12], [0.01; 4], [0.1; 4]);
    let mut next = [0.0; two_puma::STATES];
    let mut a = [[0.0; two_puma::STATES]; two_puma::STATES];
    let mut b = [[0.0; two_puma::DOF]; two_puma::STATES];
    let mut out = [0.0; 12];
    let (mut d1, mut d2, mut d3) = ([[0.0; 12]; 12], [[0.0; 12]; 12], [[0.0; 12]; 12]);
    let before = allocations();
    two_puma::discrete_linearization(
        &p, &q, &qd, &tau, &road, &rate, 0.01, &mut next, &mut a, &mut b,
    );
    two_puma::inverse_dynamics_derivatives(
        &p, &q, &qd, &tau, &road, &rate, &mut out, &mut d1, &mut d2, &mut d3,
    );
    let after = allocations();
    assert_eq!(after - before, 0, "{} allocations", after - before);
    assert!(a[0][0] == 1.0 && b[12][6] != 0.0);
}
