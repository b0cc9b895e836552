//! The inverse dynamics regressor `tau = Y π`: an identity with the generated inverse dynamics at
//! random states (every column counts: parameters varied away from the model's values), and its
//! rigid-body columns against Pinocchio's computeJointTorqueRegressor (golden data).

use generated::Dynamics;
use generated::models::{geared_pendulum, torso_tree, two_puma};
use verification::{Rng, array, golden, relative_deviation};

/// `Y(q, qd, qdd, road, road_rate) π(p) = inverse_dynamics(p, ...)` at random states, with the
/// parameters `p` scaled at random from the model's values.
macro_rules! regressor_identity {
    ($module:ident, $model:ty, $seed:expr) => {{
        use $module::{CORNERS, DOF, PARAMETERS, Params};
        let mut rng = Rng::new($seed);
        let mut worst = 0.0f64;
        for _ in 0..30 {
            let mut p = Params::default();
            for name in <Params as generated::Parameters>::NAMES {
                let value = generated::Parameters::get(&p, name).unwrap();
                generated::Parameters::set(&mut p, name, value * rng.uniform(0.5, 1.5));
            }
            let q: [f64; DOF] = rng.array(-1.0, 1.0);
            let qd: [f64; DOF] = rng.array(-1.0, 1.0);
            let qdd: [f64; DOF] = rng.array(-1.0, 1.0);
            let road: [f64; CORNERS] = rng.array(-0.1, 0.1);
            let road_rate: [f64; CORNERS] = rng.array(-0.5, 0.5);
            let mut y = [[0.0; PARAMETERS]; DOF];
            $module::inverse_dynamics_regressor(&p, &q, &qd, &qdd, &road, &road_rate, &mut y);
            let mut pi = [0.0; PARAMETERS];
            $module::standard_parameters(&p, &mut pi);
            let product: Vec<f64> = y
                .iter()
                .map(|row| row.iter().zip(&pi).map(|(a, b)| a * b).sum())
                .collect();
            let mut tau = [0.0; DOF];
            <$model>::inverse_dynamics(&p, &q, &qd, &qdd, &road, &road_rate, &mut tau);
            worst = worst.max(relative_deviation(&product, &tau));
        }
        worst
    }};
}

#[test]
fn the_regressor_times_the_standard_parameters_is_the_inverse_dynamics() {
    let puma = regressor_identity!(two_puma, two_puma::TwoPuma, 14);
    let geared = regressor_identity!(geared_pendulum, geared_pendulum::GearedPendulum, 15);
    let tree = regressor_identity!(torso_tree, torso_tree::TorsoTree, 16);
    println!(
        "Y π against the inverse dynamics: two_puma {puma:.1e}, geared_pendulum {geared:.1e}, torso_tree {tree:.1e}"
    );
    assert!(
        puma < 1e-12 && geared < 1e-12 && tree < 1e-12,
        "{puma} {geared} {tree}"
    );
    assert_eq!(two_puma::PARAMETERS, 7 * 10 + 4 * 3 + 6 * 3);
    assert_eq!(two_puma::PARAMETER_NAMES[0], "platform_m");
    assert_eq!(two_puma::PARAMETER_NAMES[70], "front_left_k");
    assert_eq!(two_puma::PARAMETER_NAMES[82], "a1_q1_armature");
}

/// The largest deviation of the first `$columns` columns of the regressor (the bodies' inertial
/// parameters) from Pinocchio's joint torque regressor (its per-joint parameters `[m, m c, I]`
/// about the joint frame, which is our body frame; the order of the inertia entries mapped),
/// over the golden states that have it, with the count of those states.
macro_rules! rigid_columns {
    ($module:ident, $columns:expr) => {{
        use $module::{CORNERS, DOF, PARAMETERS};
        let data = golden(stringify!($module));
        let p = $module::Params::default();
        let mut worst = 0.0f64;
        let mut states = 0;
        for s in &data.states {
            let Some(want) = &s.rigid_regressor else {
                continue;
            };
            states += 1;
            let q: [f64; DOF] = array(&s.q, "q");
            let qd: [f64; DOF] = array(&s.qd, "qd");
            let qdd: [f64; DOF] = array(&s.qdd, "qdd");
            let road: [f64; CORNERS] = array(&s.road, "road");
            let road_rate: [f64; CORNERS] = array(&s.road_rate, "road_rate");
            let mut y = [[0.0; PARAMETERS]; DOF];
            $module::inverse_dynamics_regressor(&p, &q, &qd, &qdd, &road, &road_rate, &mut y);
            let ours: Vec<f64> = y.iter().flat_map(|row| row[..$columns].to_vec()).collect();
            let theirs: Vec<f64> = want.concat();
            worst = worst.max(relative_deviation(&ours, &theirs));
        }
        println!(
            "{} rigid-body regressor vs {} ({states} states): {worst:.1e}",
            stringify!($module),
            data.reference
        );
        (worst, states)
    }};
}

/// The bodies' columns against Pinocchio's, on two_puma (the platform and six links) and on a
/// kinematic tree (torso_tree: the platform, a torso lift and the two arms it carries).
#[test]
fn the_rigid_body_columns_match_pinocchio() {
    for (worst, states) in [rigid_columns!(two_puma, 70), rigid_columns!(torso_tree, 60)] {
        assert!(states >= 20);
        assert!(worst < 1e-12, "{worst}");
    }
}

/// `Y_base β = Y π` (so `= inverse_dynamics`) at random states with the parameters varied, and
/// the base regressor stacked over random states has full column rank while the full one has
/// not: the base parameters are what the motion determines.
#[test]
fn the_base_regressor_has_full_rank_and_the_same_torques() {
    use two_puma::{BASE_PARAMETERS, CORNERS, DOF, PARAMETERS, Params};
    let mut rng = Rng::new(16);
    let mut worst = 0.0f64;
    let (mut full_rows, mut base_rows) = (Vec::new(), Vec::new());
    for _ in 0..20 {
        let mut p = Params::default();
        for name in <Params as generated::Parameters>::NAMES {
            let value = generated::Parameters::get(&p, name).unwrap();
            generated::Parameters::set(&mut p, name, value * rng.uniform(0.5, 1.5));
        }
        // The geometry stays the model's: the base parameters' coefficients are its.
        let defaults = Params::default();
        for name in two_puma::BASE_REGRESSOR_GEOMETRY {
            let value = generated::Parameters::get(&defaults, name).unwrap();
            generated::Parameters::set(&mut p, name, value);
        }
        let q: [f64; DOF] = rng.array(-1.0, 1.0);
        let qd: [f64; DOF] = rng.array(-1.0, 1.0);
        let qdd: [f64; DOF] = rng.array(-1.0, 1.0);
        let road: [f64; CORNERS] = rng.array(-0.1, 0.1);
        let road_rate: [f64; CORNERS] = rng.array(-0.5, 0.5);
        let mut y = [[0.0; BASE_PARAMETERS]; DOF];
        two_puma::base_regressor(&p, &q, &qd, &qdd, &road, &road_rate, &mut y);
        let mut beta = [0.0; BASE_PARAMETERS];
        two_puma::base_parameters(&p, &mut beta);
        let product: Vec<f64> = y
            .iter()
            .map(|row| row.iter().zip(&beta).map(|(a, b)| a * b).sum())
            .collect();
        let mut tau = [0.0; DOF];
        two_puma::TwoPuma::inverse_dynamics(&p, &q, &qd, &qdd, &road, &road_rate, &mut tau);
        worst = worst.max(relative_deviation(&product, &tau));
        let mut full = [[0.0; PARAMETERS]; DOF];
        two_puma::inverse_dynamics_regressor(&p, &q, &qd, &qdd, &road, &road_rate, &mut full);
        full_rows.extend(full.iter().map(|r| r.to_vec()));
        base_rows.extend(y.iter().map(|r| r.to_vec()));
    }
    let rank = |rows: &[Vec<f64>]| {
        let m = nalgebra::DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j]);
        let s = m.singular_values();
        let largest = s.max();
        s.iter().filter(|&&x| x > 1e-9 * largest).count()
    };
    println!(
        "two_puma: {PARAMETERS} standard parameters, {BASE_PARAMETERS} base; Y_base β against the inverse dynamics {worst:.1e}; ranks over 20 states: full {} base {}",
        rank(&full_rows),
        rank(&base_rows)
    );
    assert!(worst < 1e-10, "{worst}");
    assert_eq!(rank(&base_rows), BASE_PARAMETERS);
    assert_eq!(rank(&full_rows), BASE_PARAMETERS);
}

/// The base regressor holds at the model file's geometry, which it bakes in: with a geometry
/// field changed (a mount, a joint origin, gravity) the dynamics change, the full regressor
/// follows them exactly, and `Y_base β` stays the dynamics of the model file's geometry with
/// the inertial parameters of `p`, as its documentation says.
#[test]
fn the_base_regressor_keeps_the_geometry_it_was_found_at() {
    use generated::Parameters;
    use two_puma::{BASE_PARAMETERS, BASE_REGRESSOR_GEOMETRY, CORNERS, DOF, PARAMETERS, Params};
    assert!(BASE_REGRESSOR_GEOMETRY.contains(&"gravity_z"));
    assert!(BASE_REGRESSOR_GEOMETRY.contains(&"a1_q2_origin_z"));
    let mut rng = Rng::new(28);
    let defaults = Params::default();
    let mut moved = defaults;
    for (name, value) in [
        ("a1_q2_origin_z", 1.3),
        ("a2_mount_y", -0.4),
        ("gravity_z", -3.0),
    ] {
        assert!(moved.set(name, value), "{name}");
    }
    moved.set("a1_q3_mass", 65.0);
    let mut inertial_only = defaults;
    inertial_only.set("a1_q3_mass", 65.0);
    let mut worst_full = 0.0f64;
    let mut worst_base = 0.0f64;
    let mut changed = 0.0f64;
    for _ in 0..10 {
        let q: [f64; DOF] = rng.array(-1.0, 1.0);
        let qd: [f64; DOF] = rng.array(-1.0, 1.0);
        let qdd: [f64; DOF] = rng.array(-1.0, 1.0);
        let road: [f64; CORNERS] = rng.array(-0.1, 0.1);
        let road_rate: [f64; CORNERS] = rng.array(-0.5, 0.5);
        let tau_of = |p: &Params| {
            let mut tau = [0.0; DOF];
            two_puma::TwoPuma::inverse_dynamics(p, &q, &qd, &qdd, &road, &road_rate, &mut tau);
            tau
        };
        // The full regressor follows the new geometry.
        let mut y = [[0.0; PARAMETERS]; DOF];
        two_puma::inverse_dynamics_regressor(&moved, &q, &qd, &qdd, &road, &road_rate, &mut y);
        let mut pi = [0.0; PARAMETERS];
        two_puma::standard_parameters(&moved, &mut pi);
        let full: Vec<f64> = y
            .iter()
            .map(|r| r.iter().zip(&pi).map(|(a, b)| a * b).sum())
            .collect();
        worst_full = worst_full.max(relative_deviation(&full, &tau_of(&moved)));
        // The base regressor does not read the geometry: the same with either Params.
        let base_of = |p: &Params| {
            let mut y = [[0.0; BASE_PARAMETERS]; DOF];
            two_puma::base_regressor(p, &q, &qd, &qdd, &road, &road_rate, &mut y);
            y
        };
        assert_eq!(base_of(&moved), base_of(&inertial_only));
        let mut beta = [0.0; BASE_PARAMETERS];
        two_puma::base_parameters(&moved, &mut beta);
        let base: Vec<f64> = base_of(&moved)
            .iter()
            .map(|r| r.iter().zip(&beta).map(|(a, b)| a * b).sum())
            .collect();
        worst_base = worst_base.max(relative_deviation(&base, &tau_of(&inertial_only)));
        changed = changed.max(relative_deviation(&tau_of(&moved), &tau_of(&inertial_only)));
    }
    assert!(worst_full < 1e-10, "{worst_full}");
    assert!(worst_base < 1e-10, "{worst_base}");
    assert!(changed > 1e-2, "the geometry moved the dynamics: {changed}");
}
