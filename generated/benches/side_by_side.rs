//! Our side of `cargo xtask bench`, timed exactly like xtask/bench/pinocchio_bench.cpp: batches
//! of calls cycling through 16 states, the median over repetitions of the time per call.
//! Prints "model/function nanoseconds" lines.

use std::hint::black_box;
use std::time::Instant;

use generated::models::{
    tiago_dual_platform, trio_platform, trio_platform_baked, two_puma, two_puma_baked, two_puma6,
};
use generated::{Dynamics, Kinematics, Linearization};

const STATES: usize = 16;

fn median_ns(mut f: impl FnMut(usize)) -> f64 {
    let (batch, repetitions) = (2000, 41);
    for i in 0..batch {
        f(i);
    }
    let mut times: Vec<f64> = (0..repetitions)
        .map(|_| {
            let start = Instant::now();
            for i in 0..batch {
                f(i);
            }
            start.elapsed().as_nanos() as f64 / batch as f64
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

/// The same states as the C++ side: q_i = 0.3 sin(k + i) (+0.55 on z), qd_i = cos(0.7 k + i).
fn states() -> Vec<([f64; 12], [f64; 12])> {
    states_of()
}

/// [`states`] for a model of `N` coordinates.
fn states_of<const N: usize>() -> Vec<([f64; N], [f64; N])> {
    (0..STATES)
        .map(|k| {
            let x = k as f64;
            let q = std::array::from_fn(|i| {
                0.3 * (x + i as f64).sin() + if i == 2 { 0.55 } else { 0.0 }
            });
            let qd = std::array::from_fn(|i| (0.7 * x + i as f64).cos());
            (q, qd)
        })
        .collect()
}

fn time_model<M: Linearization<12, 4> + Kinematics<12, 4, 2>>(label: &str) {
    // The dynamics rows, as for any model; then what only two_puma's table has.
    time_dynamics::<M, 12, 4>(label);
    let p = M::Params::default();
    // Called through function pointers, as a library's functions are: no call is inlined into
    // its timing loop, so the times do not depend on how the compiler lays out each loop.
    type Matrix = [[f64; 12]; 12];
    type Vector = [f64; 12];
    type Road = [f64; 4];
    #[allow(clippy::type_complexity)]
    let inverse_dynamics_derivatives: fn(
        &M::Params,
        &Vector,
        &Vector,
        &Vector,
        &Road,
        &Road,
        &mut Vector,
        &mut Matrix,
        &mut Matrix,
        &mut Matrix,
    ) = black_box(M::inverse_dynamics_derivatives);
    #[allow(clippy::type_complexity)]
    let forward_dynamics_derivatives: fn(
        &M::Params,
        &Vector,
        &Vector,
        &Vector,
        &Road,
        &Road,
        &mut Vector,
        &mut Matrix,
        &mut Matrix,
        &mut Matrix,
    ) = black_box(M::forward_dynamics_derivatives);
    type Positions = [[f64; 3]; 2];
    type Rotations = [[[f64; 3]; 3]; 2];
    type Jacobians = [[[f64; 12]; 6]; 2];
    type Biases = [[f64; 6]; 2];
    let frame_poses: fn(&M::Params, &Vector, &mut Positions, &mut Rotations) =
        black_box(M::frame_poses);
    let frame_jacobians: fn(&M::Params, &Vector, &mut Jacobians) = black_box(M::frame_jacobians);
    #[allow(clippy::type_complexity)]
    let frame_kinematics: fn(
        &M::Params,
        &Vector,
        &Vector,
        &mut Positions,
        &mut Rotations,
        &mut Jacobians,
        &mut Biases,
    ) = black_box(M::frame_kinematics);
    #[allow(clippy::type_complexity)]
    let center_of_mass: fn(
        &M::Params,
        &Vector,
        &Vector,
        &mut [f64; 3],
        &mut [[f64; 12]; 3],
        &mut [f64; 3],
    ) = black_box(M::center_of_mass);
    let s = states();
    let (road, rate) = ([0.01, -0.02, 0.015, 0.0], [0.1, 0.2, -0.1, 0.0]);
    let mut out = [0.0; 12];
    let (tau, qdd) = ([10.0; 12], [0.5; 12]);
    let (mut d1, mut d2, mut d3) = ([[0.0; 12]; 12], [[0.0; 12]; 12], [[0.0; 12]; 12]);
    let report = |name: &str, ns: f64| println!("{label}/{name} {ns:.1}");
    report(
        "inverse_dynamics_derivatives",
        median_ns(|i| {
            let (q, qd) = &s[i % STATES];
            inverse_dynamics_derivatives(
                black_box(&p),
                black_box(q),
                black_box(qd),
                black_box(&qdd),
                black_box(&road),
                black_box(&rate),
                &mut out,
                &mut d1,
                &mut d2,
                &mut d3,
            );
            black_box((&out, &d1, &d2, &d3));
        }),
    );
    report(
        "forward_dynamics_derivatives",
        median_ns(|i| {
            let (q, qd) = &s[i % STATES];
            forward_dynamics_derivatives(
                black_box(&p),
                black_box(q),
                black_box(qd),
                black_box(&tau),
                black_box(&road),
                black_box(&rate),
                &mut out,
                &mut d1,
                &mut d2,
                &mut d3,
            );
            black_box((&out, &d1, &d2, &d3));
        }),
    );
    let (mut position, mut rotation) = ([[0.0; 3]; 2], [[[0.0; 3]; 3]; 2]);
    let (mut jacobian, mut bias) = ([[[0.0; 12]; 6]; 2], [[0.0; 6]; 2]);
    report(
        "frame_poses",
        median_ns(|i| {
            frame_poses(
                black_box(&p),
                black_box(&s[i % STATES].0),
                &mut position,
                &mut rotation,
            );
            black_box((&position, &rotation));
        }),
    );
    report(
        "frame_jacobians",
        median_ns(|i| {
            frame_jacobians(black_box(&p), black_box(&s[i % STATES].0), &mut jacobian);
            black_box(&jacobian);
        }),
    );
    report(
        "frame_kinematics",
        median_ns(|i| {
            let (q, qd) = &s[i % STATES];
            frame_kinematics(
                black_box(&p),
                black_box(q),
                black_box(qd),
                &mut position,
                &mut rotation,
                &mut jacobian,
                &mut bias,
            );
            black_box((&position, &rotation, &jacobian, &bias));
        }),
    );
    let (mut com, mut com_jacobian, mut com_bias) = ([0.0; 3], [[0.0; 12]; 3], [0.0; 3]);
    report(
        "center_of_mass",
        median_ns(|i| {
            let (q, qd) = &s[i % STATES];
            center_of_mass(
                black_box(&p),
                black_box(q),
                black_box(qd),
                &mut com,
                &mut com_jacobian,
                &mut com_bias,
            );
            black_box((&com, &com_jacobian, &com_bias));
        }),
    );
}

/// The constrained forward dynamics of two_puma6 with a weld between its two tools, on states
/// made like the C++ side's (q_i = 0.3 sin(k + i), +0.55 on z; qd_i = cos(0.7 k + i); tau = 10),
/// in a workspace kept between calls as an integrator keeps it (Pinocchio's `Data`).
fn time_constrained() {
    use generated::Dynamics;
    use generated::runtime::{
        ConstrainedWorkspace, Constraint, Stabilization, constrained_forward_dynamics_in,
    };
    use two_puma6::{CORNERS, DOF, FRAMES, Params, TwoPuma6};
    let p = Params::default();
    let s: Vec<([f64; DOF], [f64; DOF])> = (0..STATES)
        .map(|k| {
            let x = k as f64;
            let q = std::array::from_fn(|i| {
                0.3 * (x + i as f64).sin() + if i == 2 { 0.55 } else { 0.0 }
            });
            (q, std::array::from_fn(|i| (0.7 * x + i as f64).cos()))
        })
        .collect();
    let (mut position, mut rotation) = ([[0.0; 3]; FRAMES], [[[0.0; 3]; 3]; FRAMES]);
    TwoPuma6::frame_poses(&p, &s[0].0, &mut position, &mut rotation);
    let weld = [Constraint::weld_as_placed(0, 1, &position, &rotation)];
    let (tau, road) = ([10.0; DOF], [0.0; CORNERS]);
    let mut workspace = ConstrainedWorkspace::new();
    let constrained = median_ns(|i| {
        let (q, qd) = &s[i % STATES];
        let out = constrained_forward_dynamics_in::<TwoPuma6, DOF, CORNERS, FRAMES>(
            &mut workspace,
            black_box(&p),
            black_box(q),
            black_box(qd),
            black_box(&tau),
            &road,
            &road,
            black_box(&weld),
            Stabilization::NONE,
        );
        black_box(&out);
    });
    println!("two_puma6/constrained_dynamics {constrained:.1}");
    let mut qdd = [0.0; DOF];
    let free = median_ns(|i| {
        let (q, qd) = &s[i % STATES];
        TwoPuma6::forward_dynamics(
            black_box(&p),
            black_box(q),
            black_box(qd),
            black_box(&tau),
            &road,
            &road,
            &mut qdd,
        );
        black_box(&qdd);
    });
    println!("two_puma6/forward_dynamics {free:.1}");
}

/// The stability measures of two_puma6 over its four wheels (the centre of mass, the angular
/// momentum's rate, the corners' points and the polygon's edges), next to its forward dynamics.
fn time_stability() {
    use generated::runtime::stability;
    use two_puma6::{CORNERS, DOF, FRAMES, Params, TwoPuma6};
    let p = Params::default();
    let s = states_of::<DOF>();
    let qdd: [f64; DOF] = std::array::from_fn(|i| 0.5 * (i as f64).cos());
    let road = [0.0; CORNERS];
    let ns = median_ns(|i| {
        let (q, qd) = &s[i % STATES];
        let out = stability::<TwoPuma6, DOF, CORNERS, FRAMES>(
            black_box(&p),
            black_box(q),
            black_box(qd),
            black_box(&qdd),
            &road,
            &[true; CORNERS],
        );
        black_box(&out);
    });
    println!("two_puma6/stability {ns:.1}");
}

/// The paper's 5 s run of two_puma (adaptive, tolerance 1e-10), with linear corners and with
/// unilateral ones whose lift-offs and landings are located: the median wall time of 5 runs.
fn time_unilateral_run() {
    use generated::Contact;
    use generated::runtime::{
        Applied, Integrator, Road, Simulator, State, Trajectory, static_equilibrium,
    };
    use two_puma::{CORNERS, DOF, TwoPuma};
    let road =
        [(0.09, 1.0), (0.08, 1.0), (0.12, -1.0), (0.16, -1.0)].map(|(a, s)| Road::Sinusoid {
            amplitude: a,
            wavelength: 0.6,
            speed: 2.0,
            offset: s,
        });
    let arm = |i: usize| match i % 3 {
        0 => Trajectory::Constant(0.0),
        1 => Trajectory::Sinusoid {
            amplitude: 0.15,
            frequency: 8.0,
            offset: 0.0,
            phase: 0.0,
        },
        _ => Trajectory::Sinusoid {
            amplitude: 0.2,
            frequency: 4.0,
            offset: 0.0,
            phase: 0.0,
        },
    };
    let prescribed: [Option<Trajectory>; DOF] =
        std::array::from_fn(|i| (i >= 6).then(|| arm(i - 6)));
    let p = two_puma::Params::default();
    let mut guess = State {
        q: [0.0; DOF],
        qd: [0.0; DOF],
    };
    guess.q[2] = 0.3;
    let free: [bool; DOF] = std::array::from_fn(|i| i < 6);
    let mut start = static_equilibrium::<TwoPuma, DOF, CORNERS>(
        &p,
        &guess,
        &free,
        &[0.0; CORNERS],
        &Applied::NONE,
    )
    .expect("the paper's equilibrium");
    start.qd[0] = 2.0;
    for (label, contact) in [
        ("linear", Contact::Linear),
        ("unilateral", Contact::Unilateral),
    ] {
        let mut times: Vec<f64> = (0..5)
            .map(|_| {
                let mut sim = Simulator::<TwoPuma, _, DOF, CORNERS>::new(
                    p,
                    prescribed.clone(),
                    road.clone(),
                    |_, _: &State<DOF>| Applied::NONE,
                );
                sim.contact = [contact; CORNERS];
                let integrator = Integrator::Adaptive {
                    tolerance: 1e-10,
                    max_step: 0.005,
                };
                let begin = Instant::now();
                let run = sim.run(integrator, 0.0, start, 5.0, 0.01, |_| {});
                black_box(&run.expect("the paper's run"));
                begin.elapsed().as_nanos() as f64
            })
            .collect();
        times.sort_by(f64::total_cmp);
        println!("two_puma/paper_run_{label} {:.1}", times[2]);
    }
}

/// The dynamics rows of a model of any size (two_puma's, the trio's): H, C + G, H + C + G fused and in
/// three calls, the forward and the inverse dynamics, printed as `label/function ns`.
fn time_dynamics<M: Dynamics<N, R>, const N: usize, const R: usize>(label: &str) {
    let p = M::Params::default();
    type Vector<const N: usize> = [f64; N];
    let mass_matrix: fn(&M::Params, &Vector<N>, &mut [[f64; N]; N]) = black_box(M::mass_matrix);
    let velocity_terms: fn(&M::Params, &Vector<N>, &Vector<N>, &[f64; R], &mut Vector<N>) =
        black_box(M::velocity_terms);
    let gravity_terms: fn(&M::Params, &Vector<N>, &[f64; R], &mut Vector<N>) =
        black_box(M::gravity_terms);
    #[allow(clippy::type_complexity)]
    let dynamics_terms: fn(
        &M::Params,
        &Vector<N>,
        &Vector<N>,
        &[f64; R],
        &[f64; R],
        &mut [[f64; N]; N],
        &mut Vector<N>,
        &mut Vector<N>,
    ) = black_box(M::dynamics_terms);
    #[allow(clippy::type_complexity)]
    let forward_dynamics: fn(
        &M::Params,
        &Vector<N>,
        &Vector<N>,
        &Vector<N>,
        &[f64; R],
        &[f64; R],
        &mut Vector<N>,
    ) = black_box(M::forward_dynamics);
    #[allow(clippy::type_complexity)]
    let inverse_dynamics: fn(
        &M::Params,
        &Vector<N>,
        &Vector<N>,
        &Vector<N>,
        &[f64; R],
        &[f64; R],
        &mut Vector<N>,
    ) = black_box(M::inverse_dynamics);
    let s = states_of::<N>();
    let (road, rate) = ([0.01; R], [0.1; R]);
    let (mut h, mut c, mut g, mut out) = ([[0.0; N]; N], [0.0; N], [0.0; N], [0.0; N]);
    let (tau, qdd) = ([10.0; N], [0.5; N]);
    let report = |name: &str, ns: f64| println!("{label}/{name} {ns:.1}");
    report(
        "mass_matrix",
        median_ns(|i| {
            mass_matrix(black_box(&p), black_box(&s[i % STATES].0), &mut h);
            black_box(&h);
        }),
    );
    report(
        "c_plus_g",
        median_ns(|i| {
            let (q, qd) = &s[i % STATES];
            velocity_terms(
                black_box(&p),
                black_box(q),
                black_box(qd),
                black_box(&rate),
                &mut c,
            );
            gravity_terms(black_box(&p), black_box(q), black_box(&road), &mut g);
            black_box((&c, &g));
        }),
    );
    report(
        "h_c_g_separately",
        median_ns(|i| {
            let (q, qd) = &s[i % STATES];
            mass_matrix(black_box(&p), black_box(q), &mut h);
            velocity_terms(
                black_box(&p),
                black_box(q),
                black_box(qd),
                black_box(&rate),
                &mut c,
            );
            gravity_terms(black_box(&p), black_box(q), black_box(&road), &mut g);
            black_box((&h, &c, &g));
        }),
    );
    report(
        "h_c_g_fused",
        median_ns(|i| {
            let (q, qd) = &s[i % STATES];
            dynamics_terms(
                black_box(&p),
                black_box(q),
                black_box(qd),
                black_box(&road),
                black_box(&rate),
                &mut h,
                &mut c,
                &mut g,
            );
            black_box((&h, &c, &g));
        }),
    );
    report(
        "forward_dynamics",
        median_ns(|i| {
            let (q, qd) = &s[i % STATES];
            forward_dynamics(
                black_box(&p),
                black_box(q),
                black_box(qd),
                black_box(&tau),
                black_box(&road),
                black_box(&rate),
                &mut out,
            );
            black_box(&out);
        }),
    );
    report(
        "inverse_dynamics",
        median_ns(|i| {
            let (q, qd) = &s[i % STATES];
            inverse_dynamics(
                black_box(&p),
                black_box(q),
                black_box(qd),
                black_box(&qdd),
                black_box(&road),
                black_box(&rate),
                &mut out,
            );
            black_box(&out);
        }),
    );
}

/// two_puma's inverse dynamics regressor (runtime parameters; the baked model has none), on
/// the states of `time_model` with `qdd = 0.5`.
fn time_regressor() {
    let p = two_puma::Params::default();
    let s = states();
    let (qdd, road) = ([0.5; 12], [0.0; 4]);
    let mut y = [[0.0; two_puma::PARAMETERS]; 12];
    let ns = median_ns(|i| {
        let (q, qd) = &s[i % STATES];
        two_puma::inverse_dynamics_regressor(
            black_box(&p),
            black_box(q),
            black_box(qd),
            black_box(&qdd),
            &road,
            &road,
            &mut y,
        );
        black_box(&y);
    });
    println!("runtime/regressor {ns:.1}");
}

fn main() {
    // `cargo bench` passes `--bench`; nothing else is accepted.
    time_model::<two_puma::TwoPuma>("runtime");
    time_model::<two_puma_baked::TwoPumaBaked>("baked");
    time_regressor();
    time_constrained();
    time_stability();
    time_unilateral_run();
    time_dynamics::<trio_platform::TrioPlatform, { trio_platform::DOF }, { trio_platform::CORNERS }>(
        "trio_runtime",
    );
    time_dynamics::<
        trio_platform_baked::TrioPlatformBaked,
        { trio_platform_baked::DOF },
        { trio_platform_baked::CORNERS },
    >("trio_baked");
    time_dynamics::<
        tiago_dual_platform::TiagoDualPlatform,
        { tiago_dual_platform::DOF },
        { tiago_dual_platform::CORNERS },
    >("tiago_runtime");
}
