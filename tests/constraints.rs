//! The constrained dynamics of the runtime (two hands on one object: a closed kinematic loop)
//! against Pinocchio's constraintDynamics (tests/reference/make_constraints.py), and the
//! identities a constraint that does no work must keep: energy conserved, the constraint kept.

use generated::models::two_puma6::{self, CORNERS, DOF, FRAMES, Params, TwoPuma6};
use generated::runtime::{
    Applied, ConstrainedWorkspace, Constraint, ConstraintKind, Integrator, SimError, Stabilization,
    State, Stepper, constrained_forward_dynamics, constrained_forward_dynamics_in,
    constrained_static_equilibrium, constraint_errors, constraint_rows, project,
};
use generated::{Dynamics, Kinematics};
use serde::Deserialize;
use verification::{array, relative_deviation, root};

#[derive(Deserialize)]
struct Golden {
    reference: String,
    frames: Vec<String>,
    states: Vec<GoldenState>,
}

#[derive(Deserialize)]
struct GoldenState {
    kind: String,
    q: Vec<f64>,
    qd: Vec<f64>,
    road: Vec<f64>,
    road_rate: Vec<f64>,
    tau: Vec<f64>,
    qdd: Vec<f64>,
    generalized: Vec<f64>,
}

/// The constraint between the two tools as they are placed at `q`.
fn as_placed(kind: ConstraintKind, p: &Params, q: &[f64; DOF]) -> Constraint {
    let (mut position, mut rotation) = ([[0.0; 3]; FRAMES], [[[0.0; 3]; 3]; FRAMES]);
    TwoPuma6::frame_poses(p, q, &mut position, &mut rotation);
    match kind {
        ConstraintKind::Weld => Constraint::weld_as_placed(0, 1, &position, &rotation),
        ConstraintKind::Point => Constraint::point_as_placed(0, 1, &position, &rotation),
    }
}

#[test]
fn constrained_accelerations_and_forces_match_pinocchio() {
    let text = std::fs::read_to_string(root().join("tests/golden/two_puma6_constraints.json"))
        .expect("run tests/reference/make_constraints.py");
    let golden: Golden = serde_json::from_str(&text).unwrap();
    assert_eq!(golden.frames, two_puma6::FRAME_NAMES[..2]);
    let p = Params::default();
    let (mut worst_qdd, mut worst_force, mut worst_velocity) = (0.0f64, 0.0f64, 0.0f64);
    let mut kinds = [0; 2];
    // One workspace for all the states, welds and points mixed, as an integrator keeps it.
    let mut workspace = ConstrainedWorkspace::new();
    for s in &golden.states {
        let kind = match s.kind.as_str() {
            "weld" => ConstraintKind::Weld,
            _ => ConstraintKind::Point,
        };
        kinds[usize::from(kind == ConstraintKind::Point)] += 1;
        let q: [f64; DOF] = array(&s.q, "q");
        let qd: [f64; DOF] = array(&s.qd, "qd");
        let tau: [f64; DOF] = array(&s.tau, "tau");
        let road: [f64; CORNERS] = array(&s.road, "road");
        let road_rate: [f64; CORNERS] = array(&s.road_rate, "road_rate");
        let constraint = as_placed(kind, &p, &q);
        // Pinocchio's projection of qd and our constraint rows agree on what keeps the tools
        // together.
        let (translation, rotation, velocity) =
            constraint_errors::<TwoPuma6, DOF, CORNERS, FRAMES>(&p, &q, &qd, &[constraint])
                .unwrap();
        assert!(
            translation < 1e-15 && rotation < 1e-15,
            "{translation} {rotation}"
        );
        worst_velocity = worst_velocity.max(velocity);
        let out = constrained_forward_dynamics_in::<TwoPuma6, DOF, CORNERS, FRAMES>(
            &mut workspace,
            &p,
            &q,
            &qd,
            &tau,
            &road,
            &road_rate,
            &[constraint],
            Stabilization::NONE,
        )
        .unwrap();
        worst_qdd = worst_qdd.max(relative_deviation(&out.qdd, &s.qdd));
        worst_force = worst_force.max(relative_deviation(&out.generalized, &s.generalized));
    }
    println!(
        "constrained dynamics vs {} ({} weld, {} point states): qdd {worst_qdd:.1e}, Jcᵀλ {worst_force:.1e}, velocity error of the projected qd {worst_velocity:.1e}",
        golden.reference, kinds[0], kinds[1]
    );
    assert!(kinds[0] >= 10 && kinds[1] >= 10);
    assert!(worst_velocity < 1e-12);
    assert!(worst_qdd < 1e-9 && worst_force < 1e-9);
}

/// Arms and platform free, no control, the dampers off: with the two tools welded the
/// constraint force does no work, so `T + U` stays as it was, and the projection after each
/// step keeps the tools together to 1e-9.
#[test]
fn a_welded_loop_conserves_energy_and_keeps_the_constraint() {
    let p = Params {
        front_left_damping: 0.0,
        front_right_damping: 0.0,
        rear_left_damping: 0.0,
        rear_right_damping: 0.0,
        ..Params::default()
    };
    let mut q = [0.0; DOF];
    // Arms reaching forward and towards each other, the platform a little off its rest.
    q[2] = 0.35;
    q[4] = 0.02;
    let arm = [0.6, 0.3, -0.4, 0.2, 0.5, 0.1];
    for i in 0..6 {
        q[6 + i] = arm[i];
        q[12 + i] = if i == 0 { -arm[i] } else { arm[i] };
    }
    let mut qd = [0.0; DOF];
    qd[2] = 0.1;
    qd[6] = 0.4;
    qd[13] = -0.3;
    let constraints = [as_placed(ConstraintKind::Weld, &p, &q)];
    let left =
        project::<TwoPuma6, DOF, CORNERS, FRAMES>(&p, &mut q, &mut qd, &constraints, 1e-12, 5)
            .unwrap();
    assert!(left < 1e-12);
    let road = [0.0; CORNERS];
    let energy = |q: &[f64; DOF], qd: &[f64; DOF]| {
        TwoPuma6::kinetic_energy(&p, q, qd) + TwoPuma6::potential_energy(&p, q, &road)
    };
    let start = energy(&q, &qd);
    let stabilization = Stabilization {
        frequency: 20.0,
        damping_ratio: 1.0,
    };
    let mut derivative = |_t: f64, y: &State<DOF>| {
        constrained_forward_dynamics::<TwoPuma6, DOF, CORNERS, FRAMES>(
            &p,
            &y.q,
            &y.qd,
            &[0.0; DOF],
            &road,
            &road,
            &constraints,
            stabilization,
        )
        .map(|c| State { q: y.qd, qd: c.qdd })
        .map_err(SimError::from)
    };
    let mut stepper = Stepper::new(Integrator::Adaptive {
        tolerance: 1e-11,
        max_step: 0.002,
    });
    let (mut t, mut state) = (0.0, State { q, qd });
    let (mut worst_energy, mut worst_drift, mut worst_before) = (0.0f64, 0.0f64, 0.0f64);
    for k in 1..=300 {
        stepper
            .advance(&mut derivative, &mut t, &mut state, 0.002 * k as f64)
            .unwrap();
        let before = constraint_errors::<TwoPuma6, DOF, CORNERS, FRAMES>(
            &p,
            &state.q,
            &state.qd,
            &constraints,
        )
        .unwrap();
        worst_before = worst_before.max(before.0).max(before.1);
        project::<TwoPuma6, DOF, CORNERS, FRAMES>(
            &p,
            &mut state.q,
            &mut state.qd,
            &constraints,
            1e-12,
            5,
        )
        .unwrap();
        let after = constraint_errors::<TwoPuma6, DOF, CORNERS, FRAMES>(
            &p,
            &state.q,
            &state.qd,
            &constraints,
        )
        .unwrap();
        worst_drift = worst_drift.max(after.0).max(after.1);
        worst_energy = worst_energy.max((energy(&state.q, &state.qd) - start).abs() / start.abs());
    }
    println!(
        "welded loop, 0.6 s: energy {worst_energy:.1e} relative, constraint error {worst_before:.1e} before projection and {worst_drift:.1e} after"
    );
    assert!(worst_drift < 1e-9, "{worst_drift}");
    assert!(worst_energy < 1e-7, "{worst_energy}");
}

/// A workspace kept from one call to the next leaves nothing of one state in the next: after a
/// weld and a point at other states, each call gives exactly what a fresh one does, and the
/// workspace holds the rows of the state just evaluated.
#[test]
fn a_kept_workspace_gives_what_a_fresh_one_gives() {
    let p = Params::default();
    let mut workspace = ConstrainedWorkspace::new();
    for k in 0..6 {
        let (q, qd, tau) = test_state::<DOF>(k);
        let kind = if k % 2 == 0 {
            ConstraintKind::Weld
        } else {
            ConstraintKind::Point
        };
        // Placed at another state, so the errors and the stabilization are not zero.
        let constraint = as_placed(kind, &p, &test_state::<DOF>(k + 7).0);
        let road = [0.01 * k as f64; CORNERS];
        let stabilization = Stabilization {
            frequency: 20.0,
            damping_ratio: 1.0,
        };
        let constraints = [constraint];
        let kept = constrained_forward_dynamics_in::<TwoPuma6, DOF, CORNERS, FRAMES>(
            &mut workspace,
            &p,
            &q,
            &qd,
            &tau,
            &road,
            &road,
            &constraints,
            stabilization,
        )
        .unwrap();
        let fresh = constrained_forward_dynamics::<TwoPuma6, DOF, CORNERS, FRAMES>(
            &p,
            &q,
            &qd,
            &tau,
            &road,
            &road,
            &constraints,
            stabilization,
        )
        .unwrap();
        assert_eq!(kept, fresh, "state {k}");
        assert_eq!(kept.rows, kind.rows());
        let rows =
            constraint_rows::<TwoPuma6, DOF, CORNERS, FRAMES>(&p, &q, &qd, &constraints).unwrap();
        assert_eq!(workspace.rows.count, rows.count);
        for r in 0..rows.count {
            let deviation = relative_deviation(&workspace.rows.jacobian[r], &rows.jacobian[r]);
            assert!(deviation < 1e-12, "state {k}, row {r}: {deviation}");
        }
    }
}

/// The `k`-th test state of a model with `N` coordinates (as the bench's: the platform 0.55 m up).
fn test_state<const N: usize>(k: usize) -> ([f64; N], [f64; N], [f64; N]) {
    let x = k as f64;
    let q = std::array::from_fn(|i| 0.3 * (x + i as f64).sin() + if i == 2 { 0.55 } else { 0.0 });
    let qd = std::array::from_fn(|i| (0.7 * x + i as f64).cos());
    let tau = std::array::from_fn(|i| 5.0 * (1.3 * x + i as f64).sin());
    (q, qd, tau)
}

/// `forward_dynamics_and_factor`, which the constrained dynamics stands on: its `qdd` is the
/// forward dynamics', and its factors solve `H x = b` (`runtime::solve_with_factor`), `H` from the
/// generated mass matrix solved densely by nalgebra's LU (independent of the generated
/// factorization), on two_puma6 and on TIAGo++'s tree (whose H has other structural zeros),
/// for one row and twelve.
#[test]
fn the_solves_beside_the_forward_dynamics_are_those_of_the_mass_matrix() {
    fn check<M: Dynamics<N, R>, const N: usize, const R: usize>(label: &str) {
        let p = M::Params::default();
        for k in 0..4 {
            let (q, qd, tau) = test_state::<N>(k);
            let road = [0.01; R];
            let mut h = [[0.0; N]; N];
            M::mass_matrix(&p, &q, &mut h);
            let lu = nalgebra::DMatrix::from_fn(N, N, |i, j| h[i][j]).lu();
            let mut expected_qdd = [0.0; N];
            M::forward_dynamics(&p, &q, &qd, &tau, &road, &road, &mut expected_qdd);
            for count in [1, 12] {
                let given: Vec<[f64; N]> = (0..count)
                    .map(|r| std::array::from_fn(|i| ((r * N + i) as f64 * 0.37 + k as f64).sin()))
                    .collect();
                let mut rows = given.clone();
                let (mut qdd, mut factor) = ([0.0; N], [[0.0; N]; N]);
                M::forward_dynamics_and_factor(
                    &p,
                    &q,
                    &qd,
                    &tau,
                    &road,
                    &road,
                    &mut qdd,
                    &mut factor,
                );
                assert_eq!(qdd, expected_qdd, "{label}: the forward dynamics");
                for row in &mut rows {
                    generated::runtime::solve_with_factor(&factor, row);
                }
                for (row, b) in rows.iter().zip(&given) {
                    let x = lu
                        .solve(&nalgebra::DVector::from_row_slice(b))
                        .expect("H is regular");
                    let deviation = relative_deviation(row, x.as_slice());
                    assert!(deviation < 1e-10, "{label}: H⁻¹ b off by {deviation:e}");
                }
            }
        }
    }
    check::<TwoPuma6, DOF, CORNERS>("two_puma6");
    use generated::models::tiago_dual_platform::{self as tiago, TiagoDualPlatform};
    check::<TiagoDualPlatform, { tiago::DOF }, { tiago::CORNERS }>("tiago_dual_platform");
}

/// `forward_dynamics_with_frames`, one generated function for two_puma6 (`closed_chains = true`)
/// and the trait's two calls for TIAGo++, gives what `forward_dynamics_and_factor` and
/// `frame_kinematics` give one after the other: the emitter schedules the solve, its factors and
/// the frames' arrays of one function together.
#[test]
fn the_forward_dynamics_with_the_frames_is_the_two_functions() {
    fn check<M: Kinematics<N, R, F>, const N: usize, const R: usize, const F: usize>(label: &str) {
        let p = M::Params::default();
        for k in 0..4 {
            let (q, qd, tau) = test_state::<N>(k);
            let road = [0.01; R];
            let (mut qdd, mut factor) = ([0.0; N], [[0.0; N]; N]);
            M::forward_dynamics_and_factor(&p, &q, &qd, &tau, &road, &road, &mut qdd, &mut factor);
            let (mut position, mut rotation) = ([[0.0; 3]; F], [[[0.0; 3]; 3]; F]);
            let (mut jacobian, mut bias) = ([[[0.0; N]; 6]; F], [[0.0; 6]; F]);
            M::frame_kinematics(
                &p,
                &q,
                &qd,
                &mut position,
                &mut rotation,
                &mut jacobian,
                &mut bias,
            );
            let mut fused_qdd = [f64::NAN; N];
            let mut fused_factor = [[f64::NAN; N]; N];
            let (mut fused_position, mut fused_rotation) =
                ([[f64::NAN; 3]; F], [[[f64::NAN; 3]; 3]; F]);
            let (mut fused_jacobian, mut fused_bias) =
                ([[[f64::NAN; N]; 6]; F], [[f64::NAN; 6]; F]);
            M::forward_dynamics_with_frames(
                &p,
                &q,
                &qd,
                &tau,
                &road,
                &road,
                &mut fused_qdd,
                &mut fused_factor,
                &mut fused_position,
                &mut fused_rotation,
                &mut fused_jacobian,
                &mut fused_bias,
            );
            let pairs = [
                ("qdd", qdd.to_vec(), fused_qdd.to_vec()),
                (
                    "factor",
                    factor.as_flattened().to_vec(),
                    fused_factor.as_flattened().to_vec(),
                ),
                (
                    "position",
                    position.as_flattened().to_vec(),
                    fused_position.as_flattened().to_vec(),
                ),
                (
                    "rotation",
                    rotation.as_flattened().as_flattened().to_vec(),
                    fused_rotation.as_flattened().as_flattened().to_vec(),
                ),
                (
                    "jacobian",
                    jacobian.as_flattened().as_flattened().to_vec(),
                    fused_jacobian.as_flattened().as_flattened().to_vec(),
                ),
                (
                    "bias",
                    bias.as_flattened().to_vec(),
                    fused_bias.as_flattened().to_vec(),
                ),
            ];
            for (name, separate, fused) in pairs {
                assert!(
                    fused.iter().all(|x| x.is_finite()),
                    "{label}: {name} not all written"
                );
                let deviation = relative_deviation(&fused, &separate);
                assert!(deviation < 1e-13, "{label}: {name} off by {deviation:e}");
            }
        }
    }
    check::<TwoPuma6, DOF, CORNERS, FRAMES>("two_puma6");
    use generated::models::tiago_dual_platform::{self as tiago, TiagoDualPlatform};
    check::<TiagoDualPlatform, { tiago::DOF }, { tiago::CORNERS }, { tiago::FRAMES }>(
        "tiago_dual_platform",
    );
}

/// The constrained dynamics with prescribed coordinates: prescribing some coordinates the very
/// accelerations the free constrained dynamics gives them reproduces the free solution, and
/// they then need no force beyond the applied ones; prescribing others, the equations of motion
/// and the constraint hold (residuals from the generated `H`, `C`, `G` and the rows).
#[test]
fn prescribed_coordinates_of_a_closed_loop_keep_its_equations() {
    use generated::runtime::{constrained_hybrid_dynamics, constraint_rows};
    let p = Params::default();
    let chosen = [6usize, 11, 17];
    for k in 0..4 {
        let x = k as f64;
        let q: [f64; DOF] =
            std::array::from_fn(|i| 0.3 * (x + i as f64).sin() + if i == 2 { 0.55 } else { 0.0 });
        let qd: [f64; DOF] = std::array::from_fn(|i| (0.7 * x + i as f64).cos());
        let tau: [f64; DOF] = std::array::from_fn(|i| 3.0 * (0.3 * x + i as f64).cos());
        let road = [0.02; CORNERS];
        let weld = [as_placed(ConstraintKind::Weld, &p, &q)];
        let free = constrained_forward_dynamics::<TwoPuma6, DOF, CORNERS, FRAMES>(
            &p,
            &q,
            &qd,
            &tau,
            &road,
            &road,
            &weld,
            Stabilization::NONE,
        )
        .unwrap();
        let mut prescribed = [None; DOF];
        for &i in &chosen {
            prescribed[i] = Some(free.qdd[i]);
        }
        let (same, forces) = constrained_hybrid_dynamics::<TwoPuma6, DOF, CORNERS, FRAMES>(
            &p,
            &q,
            &qd,
            &tau,
            &road,
            &road,
            &weld,
            Stabilization::NONE,
            &prescribed,
        )
        .unwrap();
        assert!(relative_deviation(&same.qdd, &free.qdd) < 1e-9);
        assert!(forces.iter().all(|f| f.abs() < 1e-6), "{forces:?}");

        // Other accelerations: the residuals of H qdd + C + G = tau + Jcᵀ λ + forces.
        for &i in &chosen {
            prescribed[i] = Some(0.5 - 0.1 * i as f64);
        }
        let (moved, forces) = constrained_hybrid_dynamics::<TwoPuma6, DOF, CORNERS, FRAMES>(
            &p,
            &q,
            &qd,
            &tau,
            &road,
            &road,
            &weld,
            Stabilization::NONE,
            &prescribed,
        )
        .unwrap();
        let (mut h, mut c, mut g) = ([[0.0; DOF]; DOF], [0.0; DOF], [0.0; DOF]);
        TwoPuma6::dynamics_terms(&p, &q, &qd, &road, &road, &mut h, &mut c, &mut g);
        let rows = constraint_rows::<TwoPuma6, DOF, CORNERS, FRAMES>(&p, &q, &qd, &weld).unwrap();
        for i in 0..DOF {
            let lhs: f64 = (0..DOF).map(|j| h[i][j] * moved.qdd[j]).sum::<f64>() + c[i] + g[i];
            let constraint: f64 = (0..rows.count)
                .map(|r| rows.jacobian[r][i] * moved.lambda[r])
                .sum();
            let residual = lhs - tau[i] - constraint - forces[i];
            assert!(
                residual.abs() < 1e-7 * (1.0 + lhs.abs()),
                "row {i}: {residual:e}"
            );
            if prescribed[i].is_none() {
                assert_eq!(forces[i], 0.0);
            } else {
                assert_eq!(moved.qdd[i], prescribed[i].unwrap());
            }
        }
        for r in 0..rows.count {
            let along: f64 = (0..DOF).map(|j| rows.jacobian[r][j] * moved.qdd[j]).sum();
            assert!((along + rows.bias[r]).abs() < 1e-8, "constraint row {r}");
        }
    }
}

/// The static equilibrium of the welded loop: at the state and holding torques found, the
/// constrained dynamics accelerate nothing (every coordinate at rest, the platform on its
/// springs), and the weld's load sharing is the one of least holding torque: the holding
/// torques are orthogonal to every constraint direction on the held joints (the normal
/// equations of that least-squares problem).
#[test]
fn a_welded_loop_at_static_equilibrium_is_at_rest_with_the_least_holding_torques() {
    let p = Params::default();
    let mut guess = State {
        q: [0.0; DOF],
        qd: [0.0; DOF],
    };
    guess.q[2] = 0.3;
    // Both hands near the object's ends (models/two_puma6.carry.toml's grasp), a weld as placed.
    let arms = [
        0.05, 1.32, 2.98, 1.59, 1.62, -1.16, 0.54, 1.32, 2.98, -1.34, 1.08, 1.10,
    ];
    guess.q[6..].copy_from_slice(&arms);
    let weld = as_placed(ConstraintKind::Weld, &p, &guess.q);
    let free: [bool; DOF] = std::array::from_fn(|i| i < 6);
    let rest = constrained_static_equilibrium::<TwoPuma6, DOF, CORNERS, FRAMES>(
        &p,
        &guess,
        &free,
        &[0.0; CORNERS],
        &Applied::NONE,
        &[weld],
    )
    .unwrap();
    assert_eq!(rest.state.q[6..], arms, "the arms are held where they were");
    assert!(rest.holding[..6].iter().all(|&x| x == 0.0));
    let out = constrained_forward_dynamics::<TwoPuma6, DOF, CORNERS, FRAMES>(
        &p,
        &rest.state.q,
        &[0.0; DOF],
        &rest.holding,
        &[0.0; CORNERS],
        &[0.0; CORNERS],
        &[weld],
        Stabilization::NONE,
    )
    .unwrap();
    let fastest = out.qdd.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(fastest < 1e-8, "qdd at rest: {:?}", out.qdd);
    let rows =
        constraint_rows::<TwoPuma6, DOF, CORNERS, FRAMES>(&p, &rest.state.q, &[0.0; DOF], &[weld])
            .unwrap();
    let torque = rest.holding.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for k in 0..rows.count {
        let along: f64 = (6..DOF)
            .map(|i| rows.jacobian[k][i] * rest.holding[i])
            .sum();
        assert!(along.abs() < 1e-9 * torque, "row {k}: {along:e}");
    }
    // The weld does carry load (the object hangs from a1's flange, a2 helps).
    assert!(rest.lambda[..rows.count].iter().any(|l| l.abs() > 1.0));
}
