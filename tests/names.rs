//! Names cannot change the dynamics. models/hostile_names.toml names its coordinates, corners
//! and arms after the generator's own locals (`c_yaw` is the cosine of the angle `yaw`, `t0` a
//! temporary, `p` the parameters, `x_0` a factor of the forward dynamics, `road_rate` an
//! argument, ...); models/plain_names.toml is the same system under plain names. Every
//! generated function of the two must agree, to rounding, at random states. (Before the
//! generator gave every local from one allocator, such names compiled and gave H, C and G off
//! by up to 170%.)

use generated::models::{hostile_names, plain_names};
use generated::{Dynamics, Linearization};
use verification::{Rng, relative_deviation};

const N: usize = hostile_names::DOF;
const R: usize = hostile_names::CORNERS;
type Hostile = hostile_names::HostileNames;
type Plain = plain_names::PlainNames;

/// Everything the model computes at one state, flattened.
fn evaluate<M: Linearization<N, R>>(
    q: &[f64; N],
    qd: &[f64; N],
    qdd: &[f64; N],
    road: &[f64; R],
    road_rate: &[f64; R],
) -> Vec<f64> {
    let p = M::Params::default();
    let mut out = Vec::new();
    let (mut h, mut c, mut g) = ([[0.0; N]; N], [0.0; N], [0.0; N]);
    M::dynamics_terms(&p, q, qd, road, road_rate, &mut h, &mut c, &mut g);
    out.extend(h.iter().flatten().chain(&c).chain(&g));
    M::mass_matrix(&p, q, &mut h);
    M::velocity_terms(&p, q, qd, road_rate, &mut c);
    M::gravity_terms(&p, q, road, &mut g);
    out.extend(h.iter().flatten().chain(&c).chain(&g));
    let mut jb = [[0.0; N]; 6];
    M::platform_jacobian(&p, q, &mut jb);
    out.extend(jb.iter().flatten());
    out.push(M::kinetic_energy(&p, q, qd));
    out.push(M::potential_energy(&p, q, road));
    out.push(M::dissipation(&p, q, qd, road_rate));
    let mut tau = [0.0; N];
    M::inverse_dynamics(&p, q, qd, qdd, road, road_rate, &mut tau);
    out.extend(tau);
    let mut accelerations = [0.0; N];
    M::forward_dynamics(&p, q, qd, &tau, road, road_rate, &mut accelerations);
    out.extend(accelerations);
    let (mut a, mut b, mut d) = ([[0.0; N]; N], [[0.0; N]; N], [[0.0; N]; N]);
    M::inverse_dynamics_derivatives(
        &p, q, qd, qdd, road, road_rate, &mut tau, &mut a, &mut b, &mut d,
    );
    out.extend(
        tau.iter()
            .chain(a.iter().flatten())
            .chain(b.iter().flatten()),
    );
    out.extend(d.iter().flatten());
    M::forward_dynamics_derivatives(
        &p,
        q,
        qd,
        &tau,
        road,
        road_rate,
        &mut accelerations,
        &mut a,
        &mut b,
        &mut d,
    );
    out.extend(accelerations.iter().chain(a.iter().flatten()));
    out.extend(b.iter().flatten().chain(d.iter().flatten()));
    out
}

#[test]
fn names_that_spell_the_generators_locals_give_the_same_dynamics() {
    let mut rng = Rng::new(7);
    let mut worst: f64 = 0.0;
    for _ in 0..20 {
        let mut q: [f64; N] = rng.array(-1.0, 1.0);
        q[2] = rng.uniform(0.2, 0.6);
        let qd: [f64; N] = rng.array(-2.0, 2.0);
        let qdd: [f64; N] = rng.array(-3.0, 3.0);
        let road: [f64; R] = rng.array(-0.05, 0.05);
        let road_rate: [f64; R] = rng.array(-0.5, 0.5);
        let hostile = evaluate::<Hostile>(&q, &qd, &qdd, &road, &road_rate);
        let plain = evaluate::<Plain>(&q, &qd, &qdd, &road, &road_rate);
        assert_eq!(hostile.len(), plain.len());
        worst = worst.max(relative_deviation(&hostile, &plain));
    }
    assert!(
        worst < 1e-12,
        "hostile names change the dynamics by {worst:e}"
    );
}

#[test]
fn the_twins_have_the_same_coordinates_in_the_same_order() {
    assert_eq!(
        Hostile::COORDINATES[..6],
        ["t0", "x_0", "p", "yaw", "cos", "sincos"]
    );
    assert_eq!(Plain::COORDINATES.len(), Hostile::COORDINATES.len());
    assert_eq!(Hostile::COORDINATES[6], "c_yaw");
}
