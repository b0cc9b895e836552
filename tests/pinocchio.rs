//! The generated functions against Pinocchio's golden data (tests/reference/make_golden.py).

use generated::models::{
    baxter_platform, cart_pole, double_pendulum, geared_pendulum, kinova_platform, panda_platform,
    pendulum, pr2_platform, screw_lift, tiago_dual_platform, torso_tree, trio_platform,
    trio_platform_baked, two_puma, two_puma_baked, two_puma6,
};
use generated::{Dynamics, Linearization};
use verification::{array, golden, relative_deviation};

/// The largest normwise relative deviation per quantity, over every golden state of a model.
#[derive(Debug, Default)]
struct Deviation {
    mass_matrix: f64,
    velocity_terms: f64,
    gravity_terms: f64,
    platform_jacobian: f64,
    energies: f64,
    fused: f64,
    inverse_dynamics: f64,
    forward_dynamics: f64,
}

impl Deviation {
    fn worst(&self) -> f64 {
        [
            self.mass_matrix,
            self.velocity_terms,
            self.gravity_terms,
            self.platform_jacobian,
            self.energies,
            self.fused,
            self.inverse_dynamics,
            self.forward_dynamics,
        ]
        .into_iter()
        .fold(0.0, f64::max)
    }
}

fn deviation<M: Dynamics<N, R>, const N: usize, const R: usize>(name: &str) -> Deviation {
    let data = golden(name);
    assert_eq!(data.model, format!("models/{name}.toml"));
    assert!(
        data.states.len() >= 100,
        "{name}: only {} golden states",
        data.states.len()
    );
    let p = M::Params::default();
    let mut d = Deviation::default();
    for s in &data.states {
        let q: [f64; N] = array(&s.q, "q");
        let qd: [f64; N] = array(&s.qd, "qd");
        let road: [f64; R] = array(&s.road, "road");
        let road_rate: [f64; R] = array(&s.road_rate, "road_rate");

        let mut h = [[0.0; N]; N];
        M::mass_matrix(&p, &q, &mut h);
        let want: Vec<f64> = s.mass_matrix.concat();
        d.mass_matrix = d
            .mass_matrix
            .max(relative_deviation(h.as_flattened(), &want));

        let mut c = [0.0; N];
        M::velocity_terms(&p, &q, &qd, &road_rate, &mut c);
        d.velocity_terms = d
            .velocity_terms
            .max(relative_deviation(&c, &s.velocity_terms));

        let mut g = [0.0; N];
        M::gravity_terms(&p, &q, &road, &mut g);
        d.gravity_terms = d
            .gravity_terms
            .max(relative_deviation(&g, &s.gravity_terms));

        let mut jb = [[0.0; N]; 6];
        M::platform_jacobian(&p, &q, &mut jb);
        d.platform_jacobian = d.platform_jacobian.max(relative_deviation(
            jb.as_flattened(),
            &s.platform_jacobian.concat(),
        ));

        let (mut hf, mut cf, mut gf) = ([[0.0; N]; N], [0.0; N], [0.0; N]);
        M::dynamics_terms(&p, &q, &qd, &road, &road_rate, &mut hf, &mut cf, &mut gf);
        let fused = [
            relative_deviation(hf.as_flattened(), h.as_flattened()),
            relative_deviation(&cf, &c),
            relative_deviation(&gf, &g),
        ];
        d.fused = fused.into_iter().fold(d.fused, f64::max);

        let qdd: [f64; N] = array(&s.qdd, "qdd");
        let mut tau = [0.0; N];
        M::inverse_dynamics(&p, &q, &qd, &qdd, &road, &road_rate, &mut tau);
        d.inverse_dynamics = d
            .inverse_dynamics
            .max(relative_deviation(&tau, &s.inverse_dynamics));

        let tau: [f64; N] = array(&s.tau, "tau");
        let mut qdd = [0.0; N];
        M::forward_dynamics(&p, &q, &qd, &tau, &road, &road_rate, &mut qdd);
        d.forward_dynamics = d
            .forward_dynamics
            .max(relative_deviation(&qdd, &s.forward_dynamics));

        let energies = [
            M::kinetic_energy(&p, &q, &qd),
            M::potential_energy(&p, &q, &road),
            M::dissipation(&p, &q, &qd, &road_rate),
        ];
        let want = [s.kinetic_energy, s.potential_energy, s.dissipation];
        for (got, want) in energies.iter().zip(want) {
            d.energies = d.energies.max(relative_deviation(&[*got], &[want]));
        }
    }
    println!("{name} vs {}: {d:?}", data.reference);
    d
}

const TOLERANCE: f64 = 1e-9;

#[test]
fn two_puma_matches_pinocchio() {
    let d = deviation::<two_puma::TwoPuma, { two_puma::DOF }, { two_puma::CORNERS }>("two_puma");
    assert!(d.worst() < TOLERANCE, "{d:?}");
}

#[test]
fn two_puma_baked_matches_pinocchio() {
    let d = deviation::<
        two_puma_baked::TwoPumaBaked,
        { two_puma_baked::DOF },
        { two_puma_baked::CORNERS },
    >("two_puma_baked");
    assert!(d.worst() < TOLERANCE, "{d:?}");
}

#[test]
fn pendulum_matches_pinocchio() {
    let d = deviation::<pendulum::Pendulum, { pendulum::DOF }, { pendulum::CORNERS }>("pendulum");
    assert!(d.worst() < TOLERANCE, "{d:?}");
}

/// Armature (Pinocchio's model.armature), viscous damping and smoothed Coulomb friction at the
/// joint.
#[test]
fn geared_pendulum_matches_pinocchio() {
    let d = deviation::<
        geared_pendulum::GearedPendulum,
        { geared_pendulum::DOF },
        { geared_pendulum::CORNERS },
    >("geared_pendulum");
    assert!(d.worst() < 1e-12, "{d:?}");
    let [dq, dqd, dqdd, fq, fqd, ftau] = derivative_deviation::<
        geared_pendulum::GearedPendulum,
        { geared_pendulum::DOF },
        { geared_pendulum::CORNERS },
    >("geared_pendulum");
    assert!(
        [dq, dqd, dqdd, fq, fqd, ftau].iter().all(|&x| x < 1e-12),
        "{:?}",
        [dq, dqd, dqdd, fq, fqd, ftau]
    );
}

#[test]
fn double_pendulum_matches_pinocchio() {
    let d = deviation::<
        double_pendulum::DoublePendulum,
        { double_pendulum::DOF },
        { double_pendulum::CORNERS },
    >("double_pendulum");
    assert!(d.worst() < TOLERANCE, "{d:?}");
}

#[test]
fn cart_pole_matches_pinocchio() {
    let d =
        deviation::<cart_pole::CartPole, { cart_pole::DOF }, { cart_pole::CORNERS }>("cart_pole");
    assert!(d.worst() < TOLERANCE, "{d:?}");
}

/// The paper's application: two PUMA 560 arms, the object a payload on arm 1's flange (which
/// Pinocchio appends to that joint at the frame's placement).
#[test]
fn two_puma6_with_its_payload_matches_pinocchio() {
    let d =
        deviation::<two_puma6::TwoPuma6, { two_puma6::DOF }, { two_puma6::CORNERS }>("two_puma6");
    assert!(d.worst() < REAL_ROBOT_TOLERANCE, "{d:?}");
    let t = task_space_deviation::<
        two_puma6::TwoPuma6,
        { two_puma6::DOF },
        { two_puma6::CORNERS },
        { two_puma6::FRAMES },
    >("two_puma6");
    assert!(t.iter().all(|&x| x < REAL_ROBOT_TOLERANCE), "{t:?}");
}

/// Vendors' URDF files (models/urdf/): the generated model against Pinocchio's own parse of the
/// same file, with the side bodies merged, the mimic joints projected and the locked joints
/// locked by Pinocchio.
const REAL_ROBOT_TOLERANCE: f64 = 1e-12;

#[test]
fn panda_with_a_mimic_finger_matches_pinocchio() {
    let d = deviation::<
        panda_platform::PandaPlatform,
        { panda_platform::DOF },
        { panda_platform::CORNERS },
    >("panda_platform");
    assert!(d.worst() < REAL_ROBOT_TOLERANCE, "{d:?}");
    let t = task_space_deviation::<
        panda_platform::PandaPlatform,
        { panda_platform::DOF },
        { panda_platform::CORNERS },
        { panda_platform::FRAMES },
    >("panda_platform");
    assert!(t.iter().all(|&x| x < REAL_ROBOT_TOLERANCE), "{t:?}");
}

#[test]
fn kinova_with_fixed_fingers_beside_the_chain_matches_pinocchio() {
    let d = deviation::<
        kinova_platform::KinovaPlatform,
        { kinova_platform::DOF },
        { kinova_platform::CORNERS },
    >("kinova_platform");
    assert!(d.worst() < REAL_ROBOT_TOLERANCE, "{d:?}");
    let t = task_space_deviation::<
        kinova_platform::KinovaPlatform,
        { kinova_platform::DOF },
        { kinova_platform::CORNERS },
        { kinova_platform::FRAMES },
    >("kinova_platform");
    assert!(t.iter().all(|&x| x < REAL_ROBOT_TOLERANCE), "{t:?}");
}

#[test]
fn three_vendors_arms_on_one_platform_match_pinocchio() {
    let d = deviation::<
        trio_platform::TrioPlatform,
        { trio_platform::DOF },
        { trio_platform::CORNERS },
    >("trio_platform");
    assert!(d.worst() < REAL_ROBOT_TOLERANCE, "{d:?}");
    let t = task_space_deviation::<
        trio_platform::TrioPlatform,
        { trio_platform::DOF },
        { trio_platform::CORNERS },
        { trio_platform::FRAMES },
    >("trio_platform");
    assert!(t.iter().all(|&x| x < REAL_ROBOT_TOLERANCE), "{t:?}");
    let d = deviation::<
        trio_platform_baked::TrioPlatformBaked,
        { trio_platform_baked::DOF },
        { trio_platform_baked::CORNERS },
    >("trio_platform_baked");
    assert!(d.worst() < REAL_ROBOT_TOLERANCE, "{d:?}");
}

#[test]
fn baxter_with_locked_and_mimic_fingers_matches_pinocchio() {
    let d = deviation::<
        baxter_platform::BaxterPlatform,
        { baxter_platform::DOF },
        { baxter_platform::CORNERS },
    >("baxter_platform");
    assert!(d.worst() < REAL_ROBOT_TOLERANCE, "{d:?}");
    let t = task_space_deviation::<
        baxter_platform::BaxterPlatform,
        { baxter_platform::DOF },
        { baxter_platform::CORNERS },
        { baxter_platform::FRAMES },
    >("baxter_platform");
    assert!(t.iter().all(|&x| x < REAL_ROBOT_TOLERANCE), "{t:?}");
}

/// Whole robots as trees: TIAGo++ and PR2 from one URDF file each (the platform from the file's
/// base link, the torso carrying both arms and the head as one tree), against Pinocchio's own
/// parse of the whole file; and a tree written in the model file (arms mounted on a torso's
/// link).
fn tree_deviation<M, const N: usize, const R: usize, const F: usize>(name: &str)
where
    M: generated::Kinematics<N, R, F>,
{
    let d = deviation::<M, N, R>(name);
    assert!(d.worst() < REAL_ROBOT_TOLERANCE, "{name}: {d:?}");
    let t = task_space_deviation::<M, N, R, F>(name);
    assert!(t.iter().all(|&x| x < REAL_ROBOT_TOLERANCE), "{name}: {t:?}");
    println!("{name}: worst {:.1e} over H, C, G, ID, FD", d.worst());
}

#[test]
fn tiago_dual_as_one_tree_matches_pinocchio() {
    tree_deviation::<
        tiago_dual_platform::TiagoDualPlatform,
        { tiago_dual_platform::DOF },
        { tiago_dual_platform::CORNERS },
        { tiago_dual_platform::FRAMES },
    >("tiago_dual_platform");
}

#[test]
fn pr2_as_one_tree_with_mimic_grippers_matches_pinocchio() {
    tree_deviation::<
        pr2_platform::Pr2Platform,
        { pr2_platform::DOF },
        { pr2_platform::CORNERS },
        { pr2_platform::FRAMES },
    >("pr2_platform");
}

#[test]
fn arms_mounted_on_a_torso_match_pinocchio() {
    tree_deviation::<
        torso_tree::TorsoTree,
        { torso_tree::DOF },
        { torso_tree::CORNERS },
        { torso_tree::FRAMES },
    >("torso_tree");
}

/// Helical joints (a lead-screw lift and a screw wrist on a tilted axis) against Pinocchio's own
/// JointModelHelicalUnaligned: H, C, G, the inverse and forward dynamics, the frame's pose,
/// Jacobian and bias acceleration, the centre of mass, and the derivatives.
#[test]
fn helical_joints_match_pinocchios_screw_joint() {
    let d = deviation::<screw_lift::ScrewLift, { screw_lift::DOF }, { screw_lift::CORNERS }>(
        "screw_lift",
    );
    assert!(d.worst() < 1e-12, "{d:?}");
    let t = task_space_deviation::<
        screw_lift::ScrewLift,
        { screw_lift::DOF },
        { screw_lift::CORNERS },
        { screw_lift::FRAMES },
    >("screw_lift");
    assert!(t.iter().all(|&x| x < 1e-12), "{t:?}");
    let derivatives = derivative_deviation::<
        screw_lift::ScrewLift,
        { screw_lift::DOF },
        { screw_lift::CORNERS },
    >("screw_lift");
    assert!(
        derivatives.iter().all(|&x| x < DERIVATIVE_TOLERANCE),
        "{derivatives:?}"
    );
    println!(
        "screw_lift: worst {:.1e} over H, C, G, ID, FD; task space {t:?}; derivatives {derivatives:?}",
        d.worst()
    );
}

/// The generated derivatives against Pinocchio's computeRNEADerivatives and
/// computeABADerivatives (plus the suspension's) on every golden state that has them; returns
/// the largest normwise relative deviation of each of the six matrices.
fn derivative_deviation<M: Linearization<N, R>, const N: usize, const R: usize>(
    name: &str,
) -> [f64; 6] {
    let data = golden(name);
    let p = M::Params::default();
    let mut worst = [0.0f64; 6];
    let mut states = 0;
    for s in &data.states {
        let Some(want) = &s.derivatives else {
            continue;
        };
        states += 1;
        let q: [f64; N] = array(&s.q, "q");
        let qd: [f64; N] = array(&s.qd, "qd");
        let qdd: [f64; N] = array(&s.qdd, "qdd");
        let tau: [f64; N] = array(&s.tau, "tau");
        let road: [f64; R] = array(&s.road, "road");
        let road_rate: [f64; R] = array(&s.road_rate, "road_rate");
        let mut id = ([0.0; N], [[0.0; N]; N], [[0.0; N]; N], [[0.0; N]; N]);
        M::inverse_dynamics_derivatives(
            &p, &q, &qd, &qdd, &road, &road_rate, &mut id.0, &mut id.1, &mut id.2, &mut id.3,
        );
        let mut fd = ([0.0; N], [[0.0; N]; N], [[0.0; N]; N], [[0.0; N]; N]);
        M::forward_dynamics_derivatives(
            &p, &q, &qd, &tau, &road, &road_rate, &mut fd.0, &mut fd.1, &mut fd.2, &mut fd.3,
        );
        let pairs = [
            (&id.1, &want.dtau_dq),
            (&id.2, &want.dtau_dqd),
            (&id.3, &want.dtau_dqdd),
            (&fd.1, &want.dqdd_dq),
            (&fd.2, &want.dqdd_dqd),
            (&fd.3, &want.dqdd_dtau),
        ];
        for (k, (got, want)) in pairs.into_iter().enumerate() {
            worst[k] = worst[k].max(relative_deviation(got.as_flattened(), &want.concat()));
        }
    }
    assert!(
        states >= 20,
        "{name}: only {states} golden states with derivatives"
    );
    println!(
        "{name} derivatives vs {} ({states} states): dtau/dq {:.1e}, dtau/dqd {:.1e}, dtau/dqdd {:.1e}, dqdd/dq {:.1e}, dqdd/dqd {:.1e}, dqdd/dtau {:.1e}",
        data.reference, worst[0], worst[1], worst[2], worst[3], worst[4], worst[5]
    );
    worst
}

/// The suspension's Hessian in the golden data comes from differences (error ~1e-13), so
/// the derivatives get a little more room than the dynamics.
const DERIVATIVE_TOLERANCE: f64 = 1e-9;

#[test]
fn derivatives_match_pinocchio() {
    let all = [
        derivative_deviation::<two_puma::TwoPuma, { two_puma::DOF }, { two_puma::CORNERS }>(
            "two_puma",
        ),
        derivative_deviation::<
            two_puma_baked::TwoPumaBaked,
            { two_puma_baked::DOF },
            { two_puma_baked::CORNERS },
        >("two_puma_baked"),
        derivative_deviation::<cart_pole::CartPole, { cart_pole::DOF }, { cart_pole::CORNERS }>(
            "cart_pole",
        ),
        derivative_deviation::<
            double_pendulum::DoublePendulum,
            { double_pendulum::DOF },
            { double_pendulum::CORNERS },
        >("double_pendulum"),
        derivative_deviation::<torso_tree::TorsoTree, { torso_tree::DOF }, { torso_tree::CORNERS }>(
            "torso_tree",
        ),
    ];
    for worst in all {
        assert!(worst.iter().all(|&w| w < DERIVATIVE_TOLERANCE), "{worst:?}");
    }
}

/// The task-space functions against Pinocchio's oMf, getFrameJacobian(LOCAL_WORLD_ALIGNED),
/// getFrameClassicalAcceleration at qdd = 0, centerOfMass, jacobianCenterOfMass and
/// computeTotalMass, and the wheel loads against the springs and dampers of the golden data;
/// returns the largest normwise relative deviation of each of poses, Jacobians, bias
/// accelerations, centre of mass (with Jacobian and bias), total mass and wheel loads.
fn task_space_deviation<M, const N: usize, const R: usize, const F: usize>(name: &str) -> [f64; 6]
where
    M: generated::Kinematics<N, R, F>,
{
    let data = golden(name);
    let p = M::Params::default();
    let mut worst = [0.0f64; 6];
    let mut states = 0;
    for s in &data.states {
        let Some(want) = &s.task_space else { continue };
        states += 1;
        assert_eq!(want.frames.len(), F, "{name}: frames");
        let q: [f64; N] = array(&s.q, "q");
        let qd: [f64; N] = array(&s.qd, "qd");
        let road: [f64; R] = array(&s.road, "road");
        let road_rate: [f64; R] = array(&s.road_rate, "road_rate");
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
        for (f, frame) in want.frames.iter().enumerate() {
            let pose: Vec<f64> = position[f]
                .iter()
                .chain(rotation[f].as_flattened())
                .copied()
                .collect();
            let wanted: Vec<f64> = frame
                .position
                .iter()
                .chain(frame.rotation.concat().iter())
                .copied()
                .collect();
            worst[0] = worst[0].max(relative_deviation(&pose, &wanted));
            worst[1] = worst[1].max(relative_deviation(
                jacobian[f].as_flattened(),
                &frame.jacobian.concat(),
            ));
            worst[2] = worst[2].max(relative_deviation(&bias[f], &frame.bias));
        }
        let (mut com, mut com_jacobian, mut com_bias) = ([0.0; 3], [[0.0; N]; 3], [0.0; 3]);
        M::center_of_mass(&p, &q, &qd, &mut com, &mut com_jacobian, &mut com_bias);
        worst[3] = worst[3]
            .max(relative_deviation(&com, &want.com))
            .max(relative_deviation(
                com_jacobian.as_flattened(),
                &want.com_jacobian.concat(),
            ))
            .max(relative_deviation(&com_bias, &want.com_bias));
        worst[4] = worst[4].max(relative_deviation(&[M::total_mass(&p)], &[want.total_mass]));
        let mut loads = [0.0; R];
        M::wheel_loads(&p, &q, &qd, &road, &road_rate, &mut loads);
        worst[5] = worst[5].max(relative_deviation(&loads, &want.wheel_loads));
    }
    assert!(
        states >= 20,
        "{name}: only {states} golden states with the task space"
    );
    println!(
        "{name} task space vs {} ({states} states): poses {:.1e}, Jacobians {:.1e}, J̇ qd {:.1e}, centre of mass {:.1e}, total mass {:.1e}, wheel loads {:.1e}",
        data.reference, worst[0], worst[1], worst[2], worst[3], worst[4], worst[5]
    );
    worst
}

#[test]
fn task_space_matches_pinocchio() {
    let all = [
        task_space_deviation::<
            two_puma::TwoPuma,
            { two_puma::DOF },
            { two_puma::CORNERS },
            { two_puma::FRAMES },
        >("two_puma"),
        task_space_deviation::<
            two_puma_baked::TwoPumaBaked,
            { two_puma_baked::DOF },
            { two_puma_baked::CORNERS },
            { two_puma_baked::FRAMES },
        >("two_puma_baked"),
        task_space_deviation::<
            pendulum::Pendulum,
            { pendulum::DOF },
            { pendulum::CORNERS },
            { pendulum::FRAMES },
        >("pendulum"),
        task_space_deviation::<
            double_pendulum::DoublePendulum,
            { double_pendulum::DOF },
            { double_pendulum::CORNERS },
            { double_pendulum::FRAMES },
        >("double_pendulum"),
        task_space_deviation::<
            cart_pole::CartPole,
            { cart_pole::DOF },
            { cart_pole::CORNERS },
            { cart_pole::FRAMES },
        >("cart_pole"),
    ];
    for worst in all {
        assert!(worst.iter().all(|&w| w < 1e-12), "{worst:?}");
    }
}
