//! Wheels that leave the road and tip-over, from sources independent of the code: the tip angle
//! of two_puma on a slope in closed form (docs/paper-system.md's masses), the momentum balances of the whole
//! system (the wheel loads against the centre of mass's acceleration and the angular momentum's
//! rate), and the angular momentum's bias against finite differences of `A_G qd`.

use generated::models::{two_puma, two_puma6};
use generated::runtime::stability;
use generated::{Dynamics, Kinematics};
use verification::Rng;

/// two_puma's centre of mass above the platform's CM with the arms at `q = 0`, from docs/paper-system.md:
/// the platform (3000 kg) at the origin; per arm, link 1 (80 kg) at z = 0.6, links 2 and 3
/// (50 kg each) at z = 1.1; x = 0.5, 1.0, 2.0; the arms side by side at y = ±0.25.
fn centre_of_mass_in_closed_form() -> [f64; 3] {
    let total = 3000.0 + 2.0 * 180.0;
    let x = 2.0 * (80.0 * 0.5 + 50.0 * 1.0 + 50.0 * 2.0) / total;
    let z = 2.0 * (80.0 * 0.6 + 50.0 * 1.1 + 50.0 * 1.1) / total;
    [x, 0.0, z]
}

/// The measures at rest with the platform turned by `roll` (or `pitch`), on a level road.
fn at_rest(roll: f64, pitch: f64) -> generated::runtime::Stability<4> {
    let p = two_puma::Params::default();
    let mut q = [0.0; two_puma::DOF];
    q[2] = 0.5;
    q[4] = roll;
    q[5] = pitch;
    let zero = [0.0; two_puma::DOF];
    stability::<two_puma::TwoPuma, 12, 4, 2>(&p, &q, &zero, &zero, &[0.0; 4], &[true; 4]).unwrap()
}

/// On a slope (the platform rolled by `φ`, at rest), the machine tips over its lower side when
/// its centre of mass is straight above the edge through the lower wheels: the corners' upper
/// points are at y = -0.5, z = -0.1 in the platform frame, so `tan φ* = 0.5 / (c_z + 0.1)`.
/// Every measure is zero there, positive below and negative above.
#[test]
fn on_a_slope_every_measure_is_zero_at_the_closed_form_tip_angle() {
    let c = centre_of_mass_in_closed_form();
    let roll = (0.5 / (c[2] + 0.1)).atan();
    let tip = at_rest(roll, 0.0);
    // The weakest edge is the right one (front_right = 1, rear_right = 3).
    let (a, b) = tip.weakest_edge();
    assert_eq!([a.min(b), a.max(b)], [1, 3]);
    assert!(
        tip.force_angle_min().abs() < 1e-9,
        "{}",
        tip.force_angle_min()
    );
    assert!(
        tip.moment_height_min().abs() < 1e-9,
        "{}",
        tip.moment_height_min()
    );
    assert!(
        tip.zmp_margin.unwrap().abs() < 1e-12,
        "{:?}",
        tip.zmp_margin
    );
    for (delta, sign) in [(-0.01, 1.0), (0.01, -1.0)] {
        let near = at_rest(roll + delta, 0.0);
        assert!(sign * near.force_angle_min() > 0.0);
        assert!(sign * near.moment_height_min() > 0.0);
        assert!(sign * near.zmp_margin.unwrap() > 0.0);
    }
    // Pitched forward (nose down: pitch about y, positive lifts the rear for z-x-y), the arms'
    // weight in front tips it over the front edge at tan θ* = (1 - c_x) / (c_z + 0.1).
    let pitch = ((1.0 - c[0]) / (c[2] + 0.1)).atan();
    let front = at_rest(0.0, pitch);
    let (a, b) = front.weakest_edge();
    assert_eq!([a.min(b), a.max(b)], [0, 1]);
    assert!(
        front.force_angle_min().abs() < 1e-9,
        "{}",
        front.force_angle_min()
    );
    assert!(front.zmp_margin.unwrap().abs() < 1e-12);
}

/// At rest on level ground the force-angle angle of each edge is the angle between the
/// vertical and the normal from the centre of mass to the edge: `atan(d / h)` with `d` the
/// horizontal distance and `h` the height of the centre of mass above the road.
#[test]
fn at_rest_the_force_angle_is_the_angle_of_the_centre_of_mass_over_each_edge() {
    let c = centre_of_mass_in_closed_form();
    let level = at_rest(0.0, 0.0);
    let height = 0.5 + c[2];
    let weight = (3000.0 + 360.0) * 9.81;
    // Corner order 0 fl, 1 fr, 2 rl, 3 rr; the hull counter-clockwise from the rear.
    let expected = |from: usize, to: usize| -> f64 {
        let distance = match (from, to) {
            (3, 1) | (1, 3) => 0.5,        // right side
            (0, 2) | (2, 0) => 0.5,        // left side
            (1, 0) | (0, 1) => 1.0 - c[0], // front
            _ => 1.0 + c[0],               // rear
        };
        (distance / height).atan() * weight
    };
    for k in 0..level.edges {
        let (from, to) = (level.polygon[k], level.polygon[(k + 1) % level.edges]);
        let want = expected(from, to);
        assert!(
            (level.force_angle[k] - want).abs() < 1e-9 * want,
            "edge {from}-{to}: {} against {want}",
            level.force_angle[k]
        );
    }
    let zmp = level.zmp.unwrap();
    assert!(
        (zmp[0] - c[0]).abs() < 1e-12 && zmp[1].abs() < 1e-12,
        "{zmp:?}"
    );
}

/// With every coordinate free and no force applied, the only forces from outside are gravity and
/// the wheels' vertical loads at the corners: `M c̈ = M g + Σ f_i e_z` and
/// `L̇_G = Σ (p_i - c) × f_i e_z`, with `c̈` and `L̇_G` from the generated kinematics and `qdd`
/// from the generated forward dynamics.
fn momentum_balances<M, const N: usize, const R: usize, const F: usize>()
where
    M: Kinematics<N, R, F>,
{
    let p = M::Params::default();
    let mut rng = Rng::new(24);
    let mass = M::total_mass(&p);
    for _ in 0..20 {
        let mut q: [f64; N] = rng.array(-0.6, 0.6);
        q[2] = 0.45;
        let qd: [f64; N] = rng.array(-1.0, 1.0);
        let road: [f64; R] = rng.array(-0.05, 0.05);
        let road_rate: [f64; R] = rng.array(-0.5, 0.5);
        let mut qdd = [0.0; N];
        M::forward_dynamics(&p, &q, &qd, &[0.0; N], &road, &road_rate, &mut qdd);
        let (mut c, mut jc, mut bc) = ([0.0; 3], [[0.0; N]; 3], [0.0; 3]);
        M::center_of_mass(&p, &q, &qd, &mut c, &mut jc, &mut bc);
        let (mut a, mut ba) = ([[0.0; N]; 3], [0.0; 3]);
        M::centroidal_angular_momentum(&p, &q, &qd, &mut a, &mut ba);
        let (mut loads, mut rows) = ([0.0; R], [[0.0; N]; R]);
        M::suspension(&p, &q, &qd, &road, &road_rate, &mut loads, &mut rows);
        let mut points = [[0.0; 3]; R];
        M::corner_points(&p, &q, &mut points);
        let dot = |row: &[f64; N]| row.iter().zip(&qdd).map(|(x, y)| x * y).sum::<f64>();
        let acceleration: [f64; 3] = std::array::from_fn(|i| dot(&jc[i]) + bc[i]);
        let support: f64 = loads.iter().sum();
        let weight = mass * 9.81;
        assert!(
            acceleration[0].abs() * mass < 1e-9 * weight,
            "{acceleration:?}"
        );
        assert!(acceleration[1].abs() * mass < 1e-9 * weight);
        let vertical = mass * (acceleration[2] + 9.81) - support;
        assert!(
            vertical.abs() < 1e-9 * weight,
            "vertical balance off by {vertical} N"
        );
        let rate: [f64; 3] = std::array::from_fn(|i| dot(&a[i]) + ba[i]);
        let mut moment = [0.0; 3];
        for (point, load) in points.iter().zip(loads) {
            let arm = [point[0] - c[0], point[1] - c[1]];
            // (arm × f e_z) = (arm_y f, -arm_x f, 0).
            moment[0] += arm[1] * load;
            moment[1] -= arm[0] * load;
        }
        for i in 0..3 {
            assert!(
                (rate[i] - moment[i]).abs() < 1e-8 * weight,
                "axis {i}: L̇_G = {} against the loads' moment {}",
                rate[i],
                moment[i]
            );
        }
    }
}

#[test]
fn the_wheel_loads_and_gravity_give_the_momentum_rates_of_two_puma() {
    momentum_balances::<two_puma::TwoPuma, 12, 4, 2>();
}

#[test]
fn the_wheel_loads_and_gravity_give_the_momentum_rates_of_two_puma6() {
    momentum_balances::<two_puma6::TwoPuma6, 18, 4, 3>();
}

/// `Ȧ_G qd` is the rate of `A_G qd` along the motion at `qdd = 0`: a central difference.
#[test]
fn the_angular_momentum_bias_is_the_rate_of_the_momentum() {
    type M = two_puma6::TwoPuma6;
    let p = two_puma6::Params::default();
    let mut rng = Rng::new(7);
    for _ in 0..10 {
        let mut q: [f64; 18] = rng.array(-1.0, 1.0);
        q[4] *= 0.5;
        let qd: [f64; 18] = rng.array(-1.0, 1.0);
        let momentum = |q: &[f64; 18]| {
            let (mut a, mut b) = ([[0.0; 18]; 3], [0.0; 3]);
            M::centroidal_angular_momentum(&p, q, &qd, &mut a, &mut b);
            let l: [f64; 3] =
                std::array::from_fn(|i| a[i].iter().zip(&qd).map(|(x, y)| x * y).sum());
            (l, b)
        };
        let h = 1e-6;
        let ahead: [f64; 18] = std::array::from_fn(|i| q[i] + h * qd[i]);
        let behind: [f64; 18] = std::array::from_fn(|i| q[i] - h * qd[i]);
        let (_, bias) = momentum(&q);
        let (la, _) = momentum(&ahead);
        let (lb, _) = momentum(&behind);
        for i in 0..3 {
            let rate = (la[i] - lb[i]) / (2.0 * h);
            assert!(
                (rate - bias[i]).abs() < 1e-6 * (1.0 + bias[i].abs()),
                "{rate} against {}",
                bias[i]
            );
        }
    }
    let _ = <M as Dynamics<18, 4>>::NAME;
}

/// The measures against tests/reference/make_stability.py: Pinocchio's centre of mass, its
/// acceleration, the rate of the centroidal angular momentum and the locked inertia (ccrba) at
/// random states of two_puma6, with the measures computed from them in numpy. Per edge (matched
/// by its two corners, counter-clockwise) the force-angle angle and measure and the
/// moment-height measure; the zero-moment point and its margin.
#[test]
fn the_measures_match_pinocchio_centre_of_mass_and_momentum_computed_apart() {
    type M = two_puma6::TwoPuma6;
    let path = verification::root().join("tests/golden/two_puma6_stability.json");
    let text = std::fs::read_to_string(&path).unwrap();
    let golden: serde_json::Value = serde_json::from_str(&text).unwrap();
    let p = two_puma6::Params::default();
    let array = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let mut worst: f64 = 0.0;
    let states = golden["states"].as_array().unwrap();
    assert!(states.len() >= 20);
    for state in states {
        let q: [f64; 18] = array(&state["q"]).try_into().unwrap();
        let qd: [f64; 18] = array(&state["qd"]).try_into().unwrap();
        let qdd: [f64; 18] = array(&state["qdd"]).try_into().unwrap();
        let road: [f64; 4] = array(&state["road"]).try_into().unwrap();
        let ours = stability::<M, 18, 4, 3>(&p, &q, &qd, &qdd, &road, &[true; 4]).unwrap();
        let order: Vec<usize> = array(&state["polygon"])
            .iter()
            .map(|&x| x as usize)
            .collect();
        assert_eq!(ours.edges, order.len());
        for (k, want) in [
            ("angle", &ours.angle),
            ("force_angle", &ours.force_angle),
            ("moment_height", &ours.moment_height),
        ] {
            let reference = array(&state[k]);
            for (e, value) in reference.iter().enumerate() {
                let edge = (order[e], order[(e + 1) % order.len()]);
                let mine = (0..ours.edges)
                    .find(|&j| (ours.polygon[j], ours.polygon[(j + 1) % ours.edges]) == edge)
                    .unwrap_or_else(|| panic!("edge {edge:?} not in {:?}", ours.polygon));
                let d = (want[mine] - value).abs() / (1.0 + value.abs());
                assert!(
                    d < 1e-9,
                    "{k} of edge {edge:?}: {} against {value}",
                    want[mine]
                );
                worst = worst.max(d);
            }
        }
        let zmp = array(&state["zmp"]);
        let ours_zmp = ours.zmp.unwrap();
        for i in 0..2 {
            assert!(
                (ours_zmp[i] - zmp[i]).abs() < 1e-9 * (1.0 + zmp[i].abs()),
                "{ours_zmp:?} {zmp:?}"
            );
        }
        let margin = state["zmp_margin"].as_f64().unwrap();
        assert!((ours.zmp_margin.unwrap() - margin).abs() < 1e-9 * (1.0 + margin.abs()));
    }
    println!("largest relative deviation {worst:e}");
}

/// On either side of contact the derivatives are those of the dynamics the runtime integrates:
/// `unilateral_forward_dynamics_derivatives` against central differences of the runtime's own
/// accelerations (`Simulator::evaluate` with the wheels' modes held), with every wheel on the
/// road and with two of them off, at states where the lifted wheels' loads are negative.
#[test]
fn the_derivatives_with_wheels_off_the_road_match_the_runtimes_accelerations() {
    use generated::Contact;
    use generated::runtime::{
        Applied, Road, Simulator, State, unilateral_forward_dynamics_derivatives,
    };
    type M = two_puma::TwoPuma;
    const N: usize = two_puma::DOF;
    let p = two_puma::Params::default();
    let mut rng = Rng::new(5);
    let road = [Road::Flat, Road::Flat, Road::Flat, Road::Flat];
    for touching in [[true; 4], [false, true, false, true]] {
        for _ in 0..5 {
            let mut q: [f64; N] = rng.array(-0.5, 0.5);
            q[2] = 0.5;
            let qd: [f64; N] = rng.array(-1.0, 1.0);
            let tau: [f64; N] = rng.array(-50.0, 50.0);
            let mut sim = Simulator::<M, _, N, 4>::new(
                p,
                std::array::from_fn(|_| None),
                road.clone(),
                move |_, _: &State<N>| Applied {
                    joint: tau,
                    wrench: [0.0; 6],
                },
            );
            sim.contact = [Contact::Unilateral; 4];
            sim.touching = touching;
            let mut accelerations =
                |q: [f64; N], qd: [f64; N]| sim.evaluate(0.0, &State { q, qd }).unwrap().qdd;
            let (mut qdd, mut dq, mut dqd, mut dtau) =
                ([0.0; N], [[0.0; N]; N], [[0.0; N]; N], [[0.0; N]; N]);
            unilateral_forward_dynamics_derivatives::<M, N, 4>(
                &p, &q, &qd, &tau, &[0.0; 4], &[0.0; 4], &touching, &mut qdd, &mut dq, &mut dqd,
                &mut dtau,
            );
            let at = accelerations(q, qd);
            let scale = at.iter().fold(1.0f64, |m, x| m.max(x.abs()));
            for i in 0..N {
                assert!((qdd[i] - at[i]).abs() < 1e-9 * scale, "qdd[{i}]");
            }
            let h = 1e-6;
            for k in 0..N {
                let step = |x: &[f64; N], s: f64| -> [f64; N] {
                    let mut y = *x;
                    y[k] += s;
                    y
                };
                let by_q: Vec<f64> = {
                    let (a, b) = (
                        accelerations(step(&q, h), qd),
                        accelerations(step(&q, -h), qd),
                    );
                    (0..N).map(|i| (a[i] - b[i]) / (2.0 * h)).collect()
                };
                let by_qd: Vec<f64> = {
                    let (a, b) = (
                        accelerations(q, step(&qd, h)),
                        accelerations(q, step(&qd, -h)),
                    );
                    (0..N).map(|i| (a[i] - b[i]) / (2.0 * h)).collect()
                };
                for i in 0..N {
                    let tolerance = 1e-5 * (1.0 + dq[i][k].abs().max(dqd[i][k].abs()));
                    assert!(
                        (dq[i][k] - by_q[i]).abs() < tolerance,
                        "∂qdd[{i}]/∂q[{k}] {} against {}",
                        dq[i][k],
                        by_q[i]
                    );
                    assert!(
                        (dqd[i][k] - by_qd[i]).abs() < tolerance,
                        "∂qdd[{i}]/∂qd[{k}] {} against {}",
                        dqd[i][k],
                        by_qd[i]
                    );
                }
            }
        }
    }
}
