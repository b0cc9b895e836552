//! Identities that need no reference: H is symmetric positive definite and is the Hessian of T
//! in qd; C and G are what Lagrange's equation makes of finite differences of T, U and D.

use generated::Dynamics;
use generated::models::{cart_pole, double_pendulum, pendulum, two_puma, two_puma6};
use nalgebra::SMatrix;
use verification::{Rng, relative_deviation};

const STATES: usize = 40;

/// A random state away from the Euler singularity: `(q, qd, road, road_rate)`.
fn state<const N: usize, const R: usize>(
    rng: &mut Rng,
) -> ([f64; N], [f64; N], [f64; R], [f64; R]) {
    let mut q: [f64; N] = rng.array(-2.0, 2.0);
    if N >= 6 && R > 0 {
        // The platform's angles: the middle Euler angle stays clear of +-pi/2.
        for a in &mut q[3..6] {
            *a *= 0.6;
        }
    }
    (
        q,
        rng.array(-1.5, 1.5),
        rng.array(-0.1, 0.1),
        rng.array(-1.0, 1.0),
    )
}

fn unit<const N: usize>(i: usize, h: f64) -> [f64; N] {
    let mut e = [0.0; N];
    e[i] = h;
    e
}

fn plus<const N: usize>(a: &[f64; N], b: &[f64; N], s: f64) -> [f64; N] {
    std::array::from_fn(|i| a[i] + s * b[i])
}

/// Central difference of `f` at `x` along `direction`.
fn central<const N: usize>(
    f: impl Fn(&[f64; N]) -> f64,
    x: &[f64; N],
    direction: &[f64; N],
    h: f64,
) -> f64 {
    (f(&plus(x, direction, h)) - f(&plus(x, direction, -h))) / (2.0 * h)
}

fn mass_matrix_is_symmetric_positive_definite<M: Dynamics<N, R>, const N: usize, const R: usize>() {
    let p = M::Params::default();
    let mut rng = Rng::new(1);
    for _ in 0..STATES {
        let (q, ..) = state::<N, R>(&mut rng);
        let mut h = [[0.0; N]; N];
        M::mass_matrix(&p, &q, &mut h);
        let m = SMatrix::<f64, N, N>::from_fn(|i, j| h[i][j]);
        assert_eq!(m, m.transpose(), "{}: H not symmetric at {q:?}", M::NAME);
        assert!(
            m.cholesky().is_some(),
            "{}: H not positive definite at {q:?}",
            M::NAME
        );
    }
}

fn mass_matrix_is_the_hessian_of_kinetic_energy<
    M: Dynamics<N, R>,
    const N: usize,
    const R: usize,
>() {
    let p = M::Params::default();
    let mut rng = Rng::new(2);
    for _ in 0..STATES {
        let (q, qd, ..) = state::<N, R>(&mut rng);
        let mut h = [[0.0; N]; N];
        M::mass_matrix(&p, &q, &mut h);
        let t = |v: &[f64; N]| M::kinetic_energy(&p, &q, v);
        // T is quadratic in qd, so a second difference of any step is exact up to rounding.
        let step = 0.5;
        let hessian: [[f64; N]; N] = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let (ei, ej) = (unit::<N>(i, step), unit::<N>(j, step));
                let pp = t(&plus(&plus(&qd, &ei, 1.0), &ej, 1.0));
                let pm = t(&plus(&plus(&qd, &ei, 1.0), &ej, -1.0));
                let mp = t(&plus(&plus(&qd, &ei, -1.0), &ej, 1.0));
                let mm = t(&plus(&plus(&qd, &ei, -1.0), &ej, -1.0));
                (pp - pm - mp + mm) / (4.0 * step * step)
            })
        });
        let d = relative_deviation(h.as_flattened(), hessian.as_flattened());
        assert!(
            d < 1e-9,
            "{}: H differs from the Hessian of T by {d:e}",
            M::NAME
        );
    }
}

/// `C_i = d/dt ∂T/∂qd_i - ∂T/∂q_i + ∂D/∂qd_i` with `qdd = 0` and `G_i = ∂U/∂q_i`, every
/// derivative by central differences of the generated energies.
fn lagrange_terms_match_finite_differences<M: Dynamics<N, R>, const N: usize, const R: usize>() {
    let p = M::Params::default();
    let mut rng = Rng::new(3);
    let h = 1e-5;
    let mut worst: f64 = 0.0;
    for _ in 0..STATES {
        let (q, qd, road, road_rate) = state::<N, R>(&mut rng);
        let mut c = [0.0; N];
        M::velocity_terms(&p, &q, &qd, &road_rate, &mut c);
        let mut g = [0.0; N];
        M::gravity_terms(&p, &q, &road, &mut g);
        let mut c_fd = [0.0; N];
        let mut g_fd = [0.0; N];
        for i in 0..N {
            let e = unit::<N>(i, 1.0);
            // ∂T/∂qd_i is exact by a central difference of any step: T is quadratic in qd.
            let momentum = |at: &[f64; N]| central(|v| M::kinetic_energy(&p, at, v), &qd, &e, 1.0);
            let momentum_rate = central(momentum, &q, &qd, h);
            let dt_dq = central(|x| M::kinetic_energy(&p, x, &qd), &q, &e, h);
            let dd_dqd = central(|v| M::dissipation(&p, &q, v, &road_rate), &qd, &e, 1.0);
            c_fd[i] = momentum_rate - dt_dq + dd_dqd;
            g_fd[i] = central(|x| M::potential_energy(&p, x, &road), &q, &e, h);
        }
        worst = worst
            .max(relative_deviation(&c, &c_fd))
            .max(relative_deviation(&g, &g_fd));
    }
    println!(
        "{}: C and G against finite differences, worst relative deviation {worst:e}",
        M::NAME
    );
    assert!(worst < 1e-6, "{}: worst deviation {worst:e}", M::NAME);
}

fn all_identities<M: Dynamics<N, R>, const N: usize, const R: usize>() {
    mass_matrix_is_symmetric_positive_definite::<M, N, R>();
    mass_matrix_is_the_hessian_of_kinetic_energy::<M, N, R>();
    lagrange_terms_match_finite_differences::<M, N, R>();
}

#[test]
fn two_puma_identities() {
    all_identities::<two_puma::TwoPuma, { two_puma::DOF }, { two_puma::CORNERS }>();
}

#[test]
fn two_puma6_identities() {
    all_identities::<two_puma6::TwoPuma6, { two_puma6::DOF }, { two_puma6::CORNERS }>();
}

/// A payload's values are `Params` fields a controller can change: the object picked up or put
/// down changes the total mass by its mass, and `H`, whose payload part is `m (...)` plus terms
/// of its inertia, changes by equal steps for equal steps of the mass.
#[test]
fn a_payload_is_a_run_time_parameter() {
    use generated::Kinematics;
    use two_puma6::{DOF, Params, TwoPuma6};
    let with = |mass: f64| Params {
        object_mass: mass,
        ..Params::default()
    };
    let total = |mass: f64| TwoPuma6::total_mass(&with(mass));
    assert!((total(4.0) - total(0.0) - 4.0).abs() < 1e-12);
    let mut rng = Rng::new(6);
    let q: [f64; DOF] = std::array::from_fn(|_| rng.uniform(-1.0, 1.0));
    let h = |mass: f64| {
        let mut h = [[0.0; DOF]; DOF];
        TwoPuma6::mass_matrix(&with(mass), &q, &mut h);
        h
    };
    let (h0, h4, h8) = (h(0.0), h(4.0), h(8.0));
    let step: Vec<f64> = (0..DOF * DOF)
        .map(|k| h4[k / DOF][k % DOF] - h0[k / DOF][k % DOF])
        .collect();
    let next: Vec<f64> = (0..DOF * DOF)
        .map(|k| h8[k / DOF][k % DOF] - h4[k / DOF][k % DOF])
        .collect();
    assert!(relative_deviation(&next, &step) < 1e-12);
    assert!(step.iter().any(|x| x.abs() > 1e-3), "the payload moves H");
}

#[test]
fn pendulum_identities() {
    all_identities::<pendulum::Pendulum, { pendulum::DOF }, { pendulum::CORNERS }>();
}

#[test]
fn double_pendulum_identities() {
    all_identities::<
        double_pendulum::DoublePendulum,
        { double_pendulum::DOF },
        { double_pendulum::CORNERS },
    >();
}

#[test]
fn cart_pole_identities() {
    all_identities::<cart_pole::CartPole, { cart_pole::DOF }, { cart_pole::CORNERS }>();
}

#[test]
fn platform_jacobian_maps_speeds_to_the_platform_velocity() {
    // The CM moves with (x, y, z)' and the angular velocity's world-frame skew matrix is
    // R' Rᵀ; both from finite differences of the corner heights would need R, so check the
    // translational rows and that a pure roll rate turns about the yawed x axis.
    let p = two_puma::Params::default();
    let mut rng = Rng::new(4);
    for _ in 0..STATES {
        let (q, ..) = state::<{ two_puma::DOF }, { two_puma::CORNERS }>(&mut rng);
        let mut jb = [[0.0; two_puma::DOF]; 6];
        two_puma::platform_jacobian(&p, &q, &mut jb);
        for (i, row) in jb.iter().enumerate().take(3) {
            for (j, &v) in row.iter().enumerate() {
                assert_eq!(v, if i == j { 1.0 } else { 0.0 });
            }
        }
        let yaw = q[3];
        let roll_axis = [yaw.cos(), yaw.sin(), 0.0];
        for k in 0..3 {
            assert!((jb[3 + k][4] - roll_axis[k]).abs() < 1e-15);
            assert_eq!(jb[3 + k][3], [0.0, 0.0, 1.0][k]);
        }
        assert!(
            jb.iter().all(|row| row[6..].iter().all(|&v| v == 0.0)),
            "arms do not move the platform"
        );
    }
}

/// The generated forward dynamics (unrolled sparse LᵀDL) against nalgebra's LU on `H`, `C`, `G`,
/// and the inverse dynamics against `H qdd + C + G`.
fn forward_and_inverse_dynamics_agree_with_linear_algebra<
    M: Dynamics<N, R>,
    const N: usize,
    const R: usize,
>() {
    let p = M::Params::default();
    let mut rng = Rng::new(5);
    for _ in 0..STATES {
        let (q, qd, road, road_rate) = state::<N, R>(&mut rng);
        let tau: [f64; N] = rng.array(-200.0, 200.0);
        let (mut h, mut c, mut g) = ([[0.0; N]; N], [0.0; N], [0.0; N]);
        M::dynamics_terms(&p, &q, &qd, &road, &road_rate, &mut h, &mut c, &mut g);
        let hm = nalgebra::DMatrix::from_fn(N, N, |i, j| h[i][j]);
        let rhs = nalgebra::DVector::from_fn(N, |i, _| tau[i] - c[i] - g[i]);
        let want = hm.clone().lu().solve(&rhs).expect("H is regular");
        let mut qdd = [0.0; N];
        M::forward_dynamics(&p, &q, &qd, &tau, &road, &road_rate, &mut qdd);
        let d = relative_deviation(&qdd, want.as_slice());
        assert!(d < 1e-10, "{}: forward dynamics off by {d:e}", M::NAME);
        let mut back = [0.0; N];
        M::inverse_dynamics(&p, &q, &qd, &qdd, &road, &road_rate, &mut back);
        let d = relative_deviation(&back, &tau);
        assert!(
            d < 1e-10,
            "{}: inverse of forward dynamics off by {d:e}",
            M::NAME
        );
    }
}

#[test]
fn forward_and_inverse_dynamics_of_every_model() {
    forward_and_inverse_dynamics_agree_with_linear_algebra::<
        two_puma::TwoPuma,
        { two_puma::DOF },
        { two_puma::CORNERS },
    >();
    forward_and_inverse_dynamics_agree_with_linear_algebra::<
        pendulum::Pendulum,
        { pendulum::DOF },
        { pendulum::CORNERS },
    >();
    forward_and_inverse_dynamics_agree_with_linear_algebra::<
        double_pendulum::DoublePendulum,
        { double_pendulum::DOF },
        { double_pendulum::CORNERS },
    >();
    forward_and_inverse_dynamics_agree_with_linear_algebra::<
        cart_pole::CartPole,
        { cart_pole::DOF },
        { cart_pole::CORNERS },
    >();
}
