//! Criterion benchmarks of the generated code for models/two_puma.toml, with parameters as
//! run-time fields (`two_puma`) and baked in (`two_puma_baked`):
//!
//!     cargo bench -p generated --features runtime --bench dynamics
//!
//! `cargo xtask bench` prints the side-by-side table against Pinocchio.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use generated::Linearization;
use generated::models::{two_puma, two_puma_baked};
use generated::runtime::{Applied, Integrator, Road, Simulator, State, Stepper, Trajectory};

/// Coordinates, speeds, road heights and road rates.
type Inputs = ([f64; 12], [f64; 12], [f64; 4], [f64; 4]);

/// A few states away from singularities, cycled through so no call sees the same input twice
/// in a row.
fn states() -> Vec<Inputs> {
    (0..16)
        .map(|k| {
            let x = k as f64;
            let q = std::array::from_fn(|i| {
                0.3 * (x + i as f64).sin() + if i == 2 { 0.55 } else { 0.0 }
            });
            let qd = std::array::from_fn(|i| (0.7 * x + i as f64).cos());
            let road = std::array::from_fn(|i| 0.05 * (x + i as f64).sin());
            let rate = std::array::from_fn(|i| 0.5 * (x - i as f64).cos());
            (q, qd, road, rate)
        })
        .collect()
}

fn bench_model<M: Linearization<12, 4>>(c: &mut Criterion, label: &str) {
    let p = M::Params::default();
    let states = states();
    let mut k = 0;
    let mut next = || {
        k = (k + 1) % states.len();
        &states[k]
    };
    let mut group = c.benchmark_group(label);
    group.bench_function("mass_matrix", |b| {
        let mut h = [[0.0; 12]; 12];
        b.iter(|| {
            let (q, ..) = next();
            M::mass_matrix(black_box(&p), black_box(q), &mut h);
            black_box(&h);
        })
    });
    group.bench_function("velocity_terms", |b| {
        let mut out = [0.0; 12];
        b.iter(|| {
            let (q, qd, _, rate) = next();
            M::velocity_terms(
                black_box(&p),
                black_box(q),
                black_box(qd),
                black_box(rate),
                &mut out,
            );
            black_box(&out);
        })
    });
    group.bench_function("gravity_terms", |b| {
        let mut out = [0.0; 12];
        b.iter(|| {
            let (q, _, road, _) = next();
            M::gravity_terms(black_box(&p), black_box(q), black_box(road), &mut out);
            black_box(&out);
        })
    });
    group.bench_function("h_c_g_separately", |b| {
        let (mut h, mut cv, mut g) = ([[0.0; 12]; 12], [0.0; 12], [0.0; 12]);
        b.iter(|| {
            let (q, qd, road, rate) = next();
            M::mass_matrix(black_box(&p), black_box(q), &mut h);
            M::velocity_terms(
                black_box(&p),
                black_box(q),
                black_box(qd),
                black_box(rate),
                &mut cv,
            );
            M::gravity_terms(black_box(&p), black_box(q), black_box(road), &mut g);
            black_box((&h, &cv, &g));
        })
    });
    group.bench_function("dynamics_terms", |b| {
        let (mut h, mut cv, mut g) = ([[0.0; 12]; 12], [0.0; 12], [0.0; 12]);
        b.iter(|| {
            let (q, qd, road, rate) = next();
            M::dynamics_terms(
                black_box(&p),
                black_box(q),
                black_box(qd),
                black_box(road),
                black_box(rate),
                &mut h,
                &mut cv,
                &mut g,
            );
            black_box((&h, &cv, &g));
        })
    });
    group.bench_function("forward_dynamics", |b| {
        let tau = [10.0; 12];
        let mut qdd = [0.0; 12];
        b.iter(|| {
            let (q, qd, road, rate) = next();
            M::forward_dynamics(
                black_box(&p),
                black_box(q),
                black_box(qd),
                black_box(&tau),
                black_box(road),
                black_box(rate),
                &mut qdd,
            );
            black_box(&qdd);
        })
    });
    group.bench_function("inverse_dynamics", |b| {
        let qdd = [0.5; 12];
        let mut tau = [0.0; 12];
        b.iter(|| {
            let (q, qd, road, rate) = next();
            M::inverse_dynamics(
                black_box(&p),
                black_box(q),
                black_box(qd),
                black_box(&qdd),
                black_box(road),
                black_box(rate),
                &mut tau,
            );
            black_box(&tau);
        })
    });
    group.bench_function("inverse_dynamics_derivatives", |b| {
        let qdd = [0.5; 12];
        let mut tau = [0.0; 12];
        let (mut dq, mut dqd, mut dqdd) = ([[0.0; 12]; 12], [[0.0; 12]; 12], [[0.0; 12]; 12]);
        b.iter(|| {
            let (q, qd, road, rate) = next();
            M::inverse_dynamics_derivatives(
                black_box(&p),
                black_box(q),
                black_box(qd),
                black_box(&qdd),
                black_box(road),
                black_box(rate),
                &mut tau,
                &mut dq,
                &mut dqd,
                &mut dqdd,
            );
            black_box((&tau, &dq, &dqd, &dqdd));
        })
    });
    group.bench_function("forward_dynamics_derivatives", |b| {
        let tau = [10.0; 12];
        let mut qdd = [0.0; 12];
        let (mut dq, mut dqd, mut dtau) = ([[0.0; 12]; 12], [[0.0; 12]; 12], [[0.0; 12]; 12]);
        b.iter(|| {
            let (q, qd, road, rate) = next();
            M::forward_dynamics_derivatives(
                black_box(&p),
                black_box(q),
                black_box(qd),
                black_box(&tau),
                black_box(road),
                black_box(rate),
                &mut qdd,
                &mut dq,
                &mut dqd,
                &mut dtau,
            );
            black_box((&qdd, &dq, &dqd, &dtau));
        })
    });
    group.bench_function("rk4_step_paper_scenario", |b| {
        let road = [0.09, 0.08, 0.12, 0.16].map(|a| Road::Sinusoid {
            amplitude: a,
            wavelength: 0.6,
            speed: 2.0,
            offset: 1.0,
        });
        let mut prescribed: [Option<Trajectory>; 12] = std::array::from_fn(|_| None);
        for arm in [6, 9] {
            prescribed[arm] = Some(Trajectory::Constant(0.0));
            prescribed[arm + 1] = Some(Trajectory::Sinusoid {
                offset: 0.0,
                amplitude: 0.15,
                frequency: 8.0,
                phase: 0.0,
            });
            prescribed[arm + 2] = Some(Trajectory::Sinusoid {
                offset: 0.0,
                amplitude: 0.2,
                frequency: 4.0,
                phase: 0.0,
            });
        }
        let mut sim = Simulator::<M, _, 12, 4>::new(
            M::Params::default(),
            prescribed,
            road,
            |_, _: &State<12>| Applied::NONE,
        );
        let mut q = [0.0; 12];
        q[2] = 0.554;
        let start = State { q, qd: [0.0; 12] };
        let mut stepper = Stepper::new(Integrator::Rk4 { step: 1e-3 });
        let (mut t, mut state) = (0.0, start);
        b.iter(|| {
            let target = t + 1e-3;
            sim.advance(&mut stepper, &mut t, &mut state, target)
                .unwrap();
            if t > 1.0 {
                (t, state) = (0.0, start);
            }
            black_box(&state);
        })
    });
    group.finish();
}

fn benches(c: &mut Criterion) {
    bench_model::<two_puma::TwoPuma>(c, "two_puma");
    bench_model::<two_puma_baked::TwoPumaBaked>(c, "two_puma_baked");
}

criterion_group!(dynamics, benches);
criterion_main!(dynamics);
