//! Task space by identities that need no reference: the frame Jacobians against finite
//! differences of the poses, the bias accelerations against finite differences of `J qd`, the
//! platform columns against `J_b`, the centre of mass against its own motion, the wheel loads
//! against Newton's law for the whole system, and two_puma's tool frames at `q = 0` against the
//! arm's lengths.

use generated::Kinematics;
use generated::models::{double_pendulum, two_puma, two_puma_baked};
use verification::Rng;

/// A state away from the Euler singularity, with the platform near its rest height.
fn state<const N: usize>(rng: &mut Rng, floating: bool) -> ([f64; N], [f64; N]) {
    let mut q: [f64; N] = rng.array(-1.0, 1.0);
    let qd: [f64; N] = rng.array(-1.5, 1.5);
    if floating {
        q[2] = 0.5;
        q[4] *= 0.4;
    }
    (q, qd)
}

fn along<const N: usize>(q: &[f64; N], qd: &[f64; N], h: f64) -> [f64; N] {
    std::array::from_fn(|i| q[i] + h * qd[i])
}

/// `J qd`, `frame_velocities` and the central difference of the poses along `qd` agree, and so
/// do `J̇ qd` and the central difference of `J qd`.
fn frames_match_their_derivatives<M, const N: usize, const R: usize, const F: usize>(floating: bool)
where
    M: Kinematics<N, R, F>,
{
    let p = M::Params::default();
    let mut rng = Rng::new(11);
    let h = 1e-6;
    let mut worst: f64 = 0.0;
    for _ in 0..20 {
        let (q, qd) = state::<N>(&mut rng, floating);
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
        let mut velocity = [[0.0; 6]; F];
        M::frame_velocities(&p, &q, &qd, &mut velocity);
        let (mut ahead, mut behind) = (
            ([[0.0; 3]; F], [[[0.0; 3]; 3]; F]),
            ([[0.0; 3]; F], [[[0.0; 3]; 3]; F]),
        );
        M::frame_poses(&p, &along(&q, &qd, h), &mut ahead.0, &mut ahead.1);
        M::frame_poses(&p, &along(&q, &qd, -h), &mut behind.0, &mut behind.1);
        let (mut j_ahead, mut j_behind) = ([[[0.0; N]; 6]; F], [[[0.0; N]; 6]; F]);
        M::frame_jacobians(&p, &along(&q, &qd, h), &mut j_ahead);
        M::frame_jacobians(&p, &along(&q, &qd, -h), &mut j_behind);
        for f in 0..F {
            let jqd = |j: &[[f64; N]; 6]| -> [f64; 6] {
                std::array::from_fn(|r| (0..N).map(|c| j[r][c] * qd[c]).sum())
            };
            let v = jqd(&jacobian[f]);
            // Linear: the origin's velocity. Angular: ω× = Ṙ Rᵀ.
            let mut expected = [0.0; 6];
            for (i, e) in expected.iter_mut().enumerate().take(3) {
                *e = (ahead.0[f][i] - behind.0[f][i]) / (2.0 * h);
            }
            let r_dot: [[f64; 3]; 3] = std::array::from_fn(|i| {
                std::array::from_fn(|j| (ahead.1[f][i][j] - behind.1[f][i][j]) / (2.0 * h))
            });
            let w =
                |i: usize, j: usize| (0..3).map(|k| r_dot[i][k] * rotation[f][j][k]).sum::<f64>();
            expected[3] = 0.5 * (w(2, 1) - w(1, 2));
            expected[4] = 0.5 * (w(0, 2) - w(2, 0));
            expected[5] = 0.5 * (w(1, 0) - w(0, 1));
            let (va, vb) = (jqd(&j_ahead[f]), jqd(&j_behind[f]));
            for r in 0..6 {
                worst = worst.max((v[r] - expected[r]).abs() / (1.0 + v[r].abs()));
                worst = worst.max((v[r] - velocity[f][r]).abs() / (1.0 + v[r].abs()));
                let derivative = (va[r] - vb[r]) / (2.0 * h);
                worst = worst.max((bias[f][r] - derivative).abs() / (1.0 + bias[f][r].abs()));
            }
            // The axes stay orthonormal.
            for i in 0..3 {
                for j in 0..3 {
                    let dot: f64 = (0..3).map(|k| rotation[f][k][i] * rotation[f][k][j]).sum();
                    let unit = if i == j { 1.0 } else { 0.0 };
                    assert!((dot - unit).abs() < 1e-12, "axes {i}, {j}: {dot}");
                }
            }
        }
    }
    assert!(worst < 1e-7, "{}: worst deviation {worst:e}", M::NAME);
}

#[test]
fn frame_jacobians_and_bias_accelerations_match_finite_differences() {
    frames_match_their_derivatives::<
        two_puma::TwoPuma,
        { two_puma::DOF },
        { two_puma::CORNERS },
        { two_puma::FRAMES },
    >(true);
    frames_match_their_derivatives::<
        two_puma_baked::TwoPumaBaked,
        { two_puma_baked::DOF },
        { two_puma_baked::CORNERS },
        { two_puma_baked::FRAMES },
    >(true);
}

#[test]
fn the_platform_columns_of_every_frame_are_those_of_the_platform_jacobian() {
    let p = two_puma::Params::default();
    let mut rng = Rng::new(5);
    const N: usize = two_puma::DOF;
    for _ in 0..10 {
        let (q, _) = state::<N>(&mut rng, true);
        let mut jacobian = [[[0.0; N]; 6]; two_puma::FRAMES];
        two_puma::frame_jacobians(&p, &q, &mut jacobian);
        let mut jb = [[0.0; N]; 6];
        two_puma::platform_jacobian(&p, &q, &mut jb);
        for j in &jacobian {
            for r in 0..3 {
                // Translating the platform moves every point with it; turning it turns every
                // body with it.
                assert_eq!(&j[r][..3], &jb[r][..3]);
                for c in 3..6 {
                    assert!((j[3 + r][c] - jb[3 + r][c]).abs() < 1e-14);
                }
            }
        }
    }
}

#[test]
fn the_tool_frames_sit_at_the_forearm_tips() {
    let p = two_puma::Params::default();
    let mut q = [0.0; two_puma::DOF];
    q[0] = 0.3;
    q[2] = 0.5;
    let (mut position, mut rotation) = ([[0.0; 3]; 2], [[[0.0; 3]; 3]; 2]);
    two_puma::frame_poses(&p, &q, &mut position, &mut rotation);
    // Mount (0.5, ±0.25, 0.1), column 1 m up, upper arm and forearm 1 m forward each.
    assert_eq!(two_puma::FRAME_NAMES, ["a1_tool", "a2_tool"]);
    for (f, y) in [(0, 0.25), (1, -0.25)] {
        let expected = [0.3 + 0.5 + 2.0, y, 0.5 + 0.1 + 1.0];
        for i in 0..3 {
            assert!((position[f][i] - expected[i]).abs() < 1e-15, "{position:?}");
        }
    }
    // Shoulder down by 90 degrees (about +y): the tip hangs 2 m below the shoulder.
    q[7] = std::f64::consts::FRAC_PI_2;
    two_puma::frame_poses(&p, &q, &mut position, &mut rotation);
    let expected = [0.3 + 0.5, 0.25, 0.5 + 0.1 + 1.0 - 2.0];
    for i in 0..3 {
        assert!(
            (position[0][i] - expected[i]).abs() < 1e-15,
            "{:?}",
            position[0]
        );
    }
}

/// `J_com qd` and `J̇_com qd` against central differences of the centre of mass.
fn com_matches_its_derivatives<M, const N: usize, const R: usize, const F: usize>(floating: bool)
where
    M: Kinematics<N, R, F>,
{
    let p = M::Params::default();
    let mut rng = Rng::new(3);
    let h = 1e-6;
    for _ in 0..20 {
        let (q, qd) = state::<N>(&mut rng, floating);
        let (mut c, mut jc, mut bias) = ([0.0; 3], [[0.0; N]; 3], [0.0; 3]);
        M::center_of_mass(&p, &q, &qd, &mut c, &mut jc, &mut bias);
        let at = |h: f64| {
            let (mut c, mut jc, mut b) = ([0.0; 3], [[0.0; N]; 3], [0.0; 3]);
            M::center_of_mass(&p, &along(&q, &qd, h), &qd, &mut c, &mut jc, &mut b);
            let v: [f64; 3] = std::array::from_fn(|r| (0..N).map(|k| jc[r][k] * qd[k]).sum());
            (c, v)
        };
        let ((ca, va), (cb, vb)) = (at(h), at(-h));
        for r in 0..3 {
            let v: f64 = (0..N).map(|k| jc[r][k] * qd[k]).sum();
            let dc = (ca[r] - cb[r]) / (2.0 * h);
            let dv = (va[r] - vb[r]) / (2.0 * h);
            assert!(
                (v - dc).abs() < 1e-7 * (1.0 + v.abs()),
                "{}: {v} vs {dc}",
                M::NAME
            );
            assert!(
                (bias[r] - dv).abs() < 1e-6 * (1.0 + dv.abs()),
                "{}: {} vs {dv}",
                M::NAME,
                bias[r]
            );
        }
    }
}

#[test]
fn the_centre_of_mass_moves_as_its_jacobian_says() {
    com_matches_its_derivatives::<
        two_puma::TwoPuma,
        { two_puma::DOF },
        { two_puma::CORNERS },
        { two_puma::FRAMES },
    >(true);
    com_matches_its_derivatives::<
        double_pendulum::DoublePendulum,
        { double_pendulum::DOF },
        { double_pendulum::CORNERS },
        { double_pendulum::FRAMES },
    >(false);
}

#[test]
fn the_total_mass_is_the_sum_of_the_model_files_masses() {
    let p = two_puma::Params::default();
    assert!((two_puma::total_mass(&p) - (3000.0 + 2.0 * (80.0 + 50.0 + 50.0))).abs() < 1e-12);
}

/// Newton's law for the whole system: the only external forces are gravity and the
/// spring-dampers (joint torques are internal), so `Σ loads = M (c̈_z - g_z)`; at rest in
/// equilibrium the loads carry exactly the weight.
#[test]
fn the_wheel_loads_carry_the_weight_and_accelerate_the_centre_of_mass() {
    use two_puma::{CORNERS, DOF};
    let p = two_puma::Params::default();
    let mut rng = Rng::new(8);
    let mass = two_puma::total_mass(&p);
    for _ in 0..20 {
        let (q, qd) = state::<DOF>(&mut rng, true);
        let road: [f64; CORNERS] = rng.array(-0.05, 0.05);
        let road_rate: [f64; CORNERS] = rng.array(-0.3, 0.3);
        // Torques on the arm joints only: internal forces.
        let mut tau: [f64; DOF] = rng.array(-200.0, 200.0);
        tau[..6].fill(0.0);
        let mut qdd = [0.0; DOF];
        two_puma::forward_dynamics(&p, &q, &qd, &tau, &road, &road_rate, &mut qdd);
        let (mut c, mut jc, mut bias) = ([0.0; 3], [[0.0; DOF]; 3], [0.0; 3]);
        two_puma::center_of_mass(&p, &q, &qd, &mut c, &mut jc, &mut bias);
        let accel_z = bias[2] + (0..DOF).map(|k| jc[2][k] * qdd[k]).sum::<f64>();
        let mut loads = [0.0; CORNERS];
        two_puma::wheel_loads(&p, &q, &qd, &road, &road_rate, &mut loads);
        let total: f64 = loads.iter().sum();
        let expected = mass * (accel_z + 9.81);
        assert!(
            (total - expected).abs() < 1e-8 * expected.abs().max(1.0),
            "{total} vs {expected}"
        );
        // Nothing but the springs and gravity acts horizontally: c̈_x = c̈_y = 0.
        for r in 0..2 {
            let a = bias[r] + (0..DOF).map(|k| jc[r][k] * qdd[k]).sum::<f64>();
            assert!(a.abs() < 1e-9, "horizontal CoM acceleration {a}");
        }
    }
}

/// The skeleton `cargo xtask view` draws (codegen::skeleton, numbers composed from the model
/// file) puts every named frame where the generated `frame_poses` does.
fn skeleton_matches_the_generated_frames<M, const N: usize, const R: usize, const F: usize>(
    model_file: &str,
) where
    M: Kinematics<N, R, F>,
{
    let model = codegen::model::load(&verification::root().join(model_file)).unwrap();
    let p = M::Params::default();
    let mut rng = Rng::new(5);
    let mut worst: f64 = 0.0;
    for _ in 0..10 {
        let (q, _) = state::<N>(&mut rng, model.platform.is_some());
        let (mut position, mut rotation) = ([[0.0; 3]; F], [[[0.0; 3]; 3]; F]);
        M::frame_poses(&p, &q, &mut position, &mut rotation);
        let skeleton = codegen::skeleton::at(&model, &q, &[]);
        assert_eq!(skeleton.frames.len(), F);
        for (f, mark) in skeleton.frames.iter().enumerate() {
            let pose = mark.pose;
            assert_eq!(mark.name, M::FRAME_NAMES[f]);
            let ours = pose.origin.iter().chain(pose.rotation.iter().flatten());
            let generated = position[f].iter().chain(rotation[f].iter().flatten());
            for (a, b) in ours.zip(generated) {
                worst = worst.max((a - b).abs());
            }
        }
    }
    assert!(worst < 1e-12, "{model_file}: skeleton off by {worst:e}");
}

#[test]
fn the_pictures_skeleton_is_where_the_generated_frames_are() {
    use generated::models::{
        baxter_platform as b, panda_platform as p, two_puma as t, two_puma6 as t6,
    };
    skeleton_matches_the_generated_frames::<t::TwoPuma, { t::DOF }, { t::CORNERS }, { t::FRAMES }>(
        "models/two_puma.toml",
    );
    skeleton_matches_the_generated_frames::<
        t6::TwoPuma6,
        { t6::DOF },
        { t6::CORNERS },
        { t6::FRAMES },
    >("models/two_puma6.toml");
    skeleton_matches_the_generated_frames::<
        p::PandaPlatform,
        { p::DOF },
        { p::CORNERS },
        { p::FRAMES },
    >("models/panda_platform.toml");
    skeleton_matches_the_generated_frames::<
        b::BaxterPlatform,
        { b::DOF },
        { b::CORNERS },
        { b::FRAMES },
    >("models/baxter_platform.toml");
}
