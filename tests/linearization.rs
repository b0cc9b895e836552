//! The generated derivatives against finite differences of the generated dynamics: an identity
//! that needs no reference. (Pinocchio's derivatives are checked in tests/pinocchio.rs.)
//!
//! Differences are fourth-order central ones. Their truncation error (about h⁴/30 of the fifth
//! derivative) falls and their rounding error (about 1e-16/h of the values) grows as the step
//! h shrinks, and which wins depends on the column; so each column is compared with the
//! differences of several steps and must match the best of them. A wrong column matches none.

use generated::Linearization;
use generated::models::{cart_pole, double_pendulum, two_puma, two_puma_baked};
use nalgebra::SMatrix;
use verification::{Rng, relative_deviation};

const STATES: usize = 25;
const STEPS: [f64; 4] = [1e-2, 1e-3, 1e-4, 1e-5];
const TOLERANCE: f64 = 1e-8;

thread_local! {
    static WORST: std::cell::Cell<f64> = const { std::cell::Cell::new(0.0) };
}

/// A random point: `(q, qd, qdd or tau, road, road_rate)`, away from the Euler singularity.
struct Point<const N: usize, const R: usize> {
    q: [f64; N],
    qd: [f64; N],
    input: [f64; N],
    road: [f64; R],
    road_rate: [f64; R],
}

impl<const N: usize, const R: usize> Point<N, R> {
    fn random(rng: &mut Rng, input_scale: f64) -> Self {
        let mut q: [f64; N] = rng.array(-2.0, 2.0);
        if N >= 6 && R > 0 {
            for a in &mut q[3..6] {
                *a *= 0.6;
            }
        }
        Point {
            q,
            qd: rng.array(-1.5, 1.5),
            input: rng.array(-input_scale, input_scale),
            road: rng.array(-0.1, 0.1),
            road_rate: rng.array(-1.0, 1.0),
        }
    }
}

/// `∂f/∂x_j` of a vector function by the fourth-order central difference.
fn difference<const N: usize, const M: usize>(
    f: impl Fn(&[f64; N]) -> [f64; M],
    x: &[f64; N],
    j: usize,
    step: f64,
) -> [f64; M] {
    let at = |s: f64| {
        let mut y = *x;
        y[j] += s * step;
        f(&y)
    };
    let (p1, m1, p2, m2) = (at(1.0), at(-1.0), at(2.0), at(-2.0));
    std::array::from_fn(|i| (8.0 * (p1[i] - m1[i]) - (p2[i] - m2[i])) / (12.0 * step))
}

/// Checks every column of `jacobian` (rows = outputs) against differences of `f`.
fn assert_columns<const N: usize, const M: usize>(
    what: &str,
    jacobian: &[[f64; N]; M],
    f: impl Fn(&[f64; N]) -> [f64; M],
    x: &[f64; N],
) {
    let scale = jacobian
        .iter()
        .flatten()
        .fold(1e-12f64, |m, v| m.max(v.abs()));
    for j in 0..N {
        let column: Vec<f64> = jacobian.iter().map(|row| row[j]).collect();
        let (worst, expected) = STEPS
            .iter()
            .map(|&step| {
                let d = difference(&f, x, j, step);
                let worst = column
                    .iter()
                    .zip(&d)
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                (worst, d)
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .expect("several steps");
        assert!(
            worst / scale < TOLERANCE,
            "{what}, column {j}: deviation {:.1e} of the largest entry\n  generated   {column:?}\n  differences {expected:?}",
            worst / scale
        );
        WORST.with(|w| w.set(w.get().max(worst / scale)));
    }
}

fn inverse_dynamics_derivatives_are_its_differences<
    M: Linearization<N, R>,
    const N: usize,
    const R: usize,
>() {
    let p = M::Params::default();
    let mut rng = Rng::new(51);
    for _ in 0..STATES {
        let x = Point::<N, R>::random(&mut rng, 3.0);
        let (mut tau, mut dq, mut dqd, mut dqdd) =
            ([0.0; N], [[0.0; N]; N], [[0.0; N]; N], [[0.0; N]; N]);
        M::inverse_dynamics_derivatives(
            &p,
            &x.q,
            &x.qd,
            &x.input,
            &x.road,
            &x.road_rate,
            &mut tau,
            &mut dq,
            &mut dqd,
            &mut dqdd,
        );
        let id = |q: &[f64; N], qd: &[f64; N], qdd: &[f64; N]| {
            let mut out = [0.0; N];
            M::inverse_dynamics(&p, q, qd, qdd, &x.road, &x.road_rate, &mut out);
            out
        };
        let name = M::NAME;
        assert!(
            relative_deviation(&tau, &id(&x.q, &x.qd, &x.input)) < 1e-14,
            "{name}: tau"
        );
        assert_columns(
            &format!("{name} dtau/dq"),
            &dq,
            |q| id(q, &x.qd, &x.input),
            &x.q,
        );
        assert_columns(
            &format!("{name} dtau/dqd"),
            &dqd,
            |qd| id(&x.q, qd, &x.input),
            &x.qd,
        );
        assert_columns(
            &format!("{name} dtau/dqdd"),
            &dqdd,
            |qdd| id(&x.q, &x.qd, qdd),
            &x.input,
        );
        let mut h = [[0.0; N]; N];
        M::mass_matrix(&p, &x.q, &mut h);
        assert!(
            relative_deviation(dqdd.as_flattened(), h.as_flattened()) < 1e-14,
            "{name}: dtau/dqdd is not H"
        );
    }
}

fn forward_dynamics_derivatives_are_its_differences<
    M: Linearization<N, R>,
    const N: usize,
    const R: usize,
>() {
    let p = M::Params::default();
    let mut rng = Rng::new(52);
    for _ in 0..STATES {
        let x = Point::<N, R>::random(&mut rng, 50.0);
        let (mut qdd, mut dq, mut dqd, mut dtau) =
            ([0.0; N], [[0.0; N]; N], [[0.0; N]; N], [[0.0; N]; N]);
        M::forward_dynamics_derivatives(
            &p,
            &x.q,
            &x.qd,
            &x.input,
            &x.road,
            &x.road_rate,
            &mut qdd,
            &mut dq,
            &mut dqd,
            &mut dtau,
        );
        let fd = |q: &[f64; N], qd: &[f64; N], tau: &[f64; N]| {
            let mut out = [0.0; N];
            M::forward_dynamics(&p, q, qd, tau, &x.road, &x.road_rate, &mut out);
            out
        };
        let name = M::NAME;
        assert!(
            relative_deviation(&qdd, &fd(&x.q, &x.qd, &x.input)) < 1e-13,
            "{name}: qdd"
        );
        assert_columns(
            &format!("{name} dqdd/dq"),
            &dq,
            |q| fd(q, &x.qd, &x.input),
            &x.q,
        );
        assert_columns(
            &format!("{name} dqdd/dqd"),
            &dqd,
            |qd| fd(&x.q, qd, &x.input),
            &x.qd,
        );
        assert_columns(
            &format!("{name} dqdd/dtau"),
            &dtau,
            |tau| fd(&x.q, &x.qd, tau),
            &x.input,
        );
        // dqdd/dtau is H⁻¹: their product is the identity.
        let mut h = [[0.0; N]; N];
        M::mass_matrix(&p, &x.q, &mut h);
        let product = SMatrix::<f64, N, N>::from_fn(|i, j| h[i][j])
            * SMatrix::<f64, N, N>::from_fn(|i, j| dtau[i][j]);
        let identity = SMatrix::<f64, N, N>::identity();
        assert!(
            relative_deviation(product.as_slice(), identity.as_slice()) < 1e-12,
            "{name}: H dqdd/dtau is not the identity"
        );
    }
}

/// Prints the largest deviation of this test's columns (`--nocapture` shows it).
fn report(what: &str) {
    let worst = WORST.with(|w| w.replace(0.0));
    eprintln!("{what}: largest deviation from the differences {worst:.1e} of the largest entry");
}

#[test]
fn cart_pole_derivatives() {
    inverse_dynamics_derivatives_are_its_differences::<cart_pole::CartPole, 2, 0>();
    forward_dynamics_derivatives_are_its_differences::<cart_pole::CartPole, 2, 0>();
    report("cart_pole");
}

#[test]
fn double_pendulum_derivatives() {
    inverse_dynamics_derivatives_are_its_differences::<double_pendulum::DoublePendulum, 2, 0>();
    forward_dynamics_derivatives_are_its_differences::<double_pendulum::DoublePendulum, 2, 0>();
    report("double_pendulum");
}

#[test]
fn two_puma_derivatives() {
    inverse_dynamics_derivatives_are_its_differences::<two_puma::TwoPuma, 12, 4>();
    forward_dynamics_derivatives_are_its_differences::<two_puma::TwoPuma, 12, 4>();
    report("two_puma");
}

#[test]
fn two_puma_baked_derivatives() {
    inverse_dynamics_derivatives_are_its_differences::<two_puma_baked::TwoPumaBaked, 12, 4>();
    forward_dynamics_derivatives_are_its_differences::<two_puma_baked::TwoPumaBaked, 12, 4>();
    report("two_puma_baked");
}

/// One semi-implicit Euler step of `x = [q; qd]`, built here from the forward dynamics: what
/// `discrete_linearization` documents it linearizes.
fn step(
    p: &two_puma::Params,
    x: &[f64; two_puma::STATES],
    tau: &[f64; two_puma::DOF],
    road: &[f64; two_puma::CORNERS],
    road_rate: &[f64; two_puma::CORNERS],
    dt: f64,
) -> [f64; two_puma::STATES] {
    const N: usize = two_puma::DOF;
    let q: [f64; N] = x[..N].try_into().unwrap();
    let qd: [f64; N] = x[N..].try_into().unwrap();
    let mut qdd = [0.0; N];
    two_puma::forward_dynamics(p, &q, &qd, tau, road, road_rate, &mut qdd);
    let mut next = [0.0; two_puma::STATES];
    for i in 0..N {
        next[N + i] = qd[i] + dt * qdd[i];
        next[i] = q[i] + dt * next[N + i];
    }
    next
}

#[test]
fn discrete_linearization_is_the_jacobian_of_one_step() {
    use two_puma::{CORNERS, DOF, STATES};
    let p = two_puma::Params::default();
    let mut rng = Rng::new(53);
    for dt in [1e-3, 1e-2] {
        for _ in 0..10 {
            let x = Point::<DOF, CORNERS>::random(&mut rng, 50.0);
            let (mut next, mut a, mut b) =
                ([0.0; STATES], [[0.0; STATES]; STATES], [[0.0; DOF]; STATES]);
            two_puma::discrete_linearization(
                &p,
                &x.q,
                &x.qd,
                &x.input,
                &x.road,
                &x.road_rate,
                dt,
                &mut next,
                &mut a,
                &mut b,
            );
            let mut state = [0.0; STATES];
            state[..DOF].copy_from_slice(&x.q);
            state[DOF..].copy_from_slice(&x.qd);
            let stepped = step(&p, &state, &x.input, &x.road, &x.road_rate, dt);
            assert!(relative_deviation(&next, &stepped) < 1e-15, "next state");
            assert_columns(
                "A",
                &a,
                |s| step(&p, s, &x.input, &x.road, &x.road_rate, dt),
                &state,
            );
            assert_columns(
                "B",
                &b,
                |u| step(&p, &state, u, &x.road, &x.road_rate, dt),
                &x.input,
            );
        }
    }
    report("two_puma discrete_linearization");
}

/// The linearization in a control loop: LQR designed on `discrete_linearization` of the
/// cart-pole at its upright equilibrium balances the nonlinear model, which falls without it.
/// (With the gain's sign turned, the same loop throws the pole over: the check can fail.)
#[test]
fn lqr_on_the_linearization_balances_the_cart_pole() {
    use cart_pole::{CORNERS, DOF, STATES};
    type Square = SMatrix<f64, STATES, STATES>;
    let p = cart_pole::Params::default();
    let dt = 0.01;
    let (road, road_rate) = ([0.0; CORNERS], [0.0; CORNERS]);
    let (mut next, mut a, mut b) = ([0.0; STATES], [[0.0; STATES]; STATES], [[0.0; DOF]; STATES]);
    cart_pole::discrete_linearization(
        &p,
        &[0.0; DOF],
        &[0.0; DOF],
        &[0.0; DOF],
        &road,
        &road_rate,
        dt,
        &mut next,
        &mut a,
        &mut b,
    );
    assert!(
        next.iter().all(|&x| x.abs() < 1e-15),
        "upright is an equilibrium"
    );
    let a = Square::from_fn(|i, j| a[i][j]);
    // The only actuator pushes the cart: the first column of B.
    let b = SMatrix::<f64, STATES, 1>::from_fn(|i, _| b[i][0]);
    let (q, r) = (Square::identity(), SMatrix::<f64, 1, 1>::new(0.1));
    let mut riccati = Square::identity();
    for _ in 0..5000 {
        let gain =
            (r + b.transpose() * riccati * b).try_inverse().unwrap() * b.transpose() * riccati * a;
        riccati = q + a.transpose() * riccati * (a - b * gain);
    }
    let gain =
        (r + b.transpose() * riccati * b).try_inverse().unwrap() * b.transpose() * riccati * a;
    let run = |controlled: bool| -> f64 {
        let (mut q, mut qd) = ([0.0, 0.2], [0.0; DOF]);
        let mut largest = 0.0f64;
        for _ in 0..1000 {
            let state = SMatrix::<f64, STATES, 1>::from_column_slice(&[q[0], q[1], qd[0], qd[1]]);
            let push = if controlled { -(gain * state)[0] } else { 0.0 };
            let mut qdd = [0.0; DOF];
            cart_pole::forward_dynamics(&p, &q, &qd, &[push, 0.0], &road, &road_rate, &mut qdd);
            for i in 0..DOF {
                qd[i] += dt * qdd[i];
                q[i] += dt * qd[i];
            }
            largest = largest.max(q[1].abs());
            if largest > 1.5 {
                break;
            }
        }
        if controlled { q[1].abs() } else { largest }
    };
    assert!(run(false) > 1.0, "the pole should fall without control");
    let left = run(true);
    assert!(left < 1e-4, "LQR left the pole at {left} rad after 10 s");
}
