//! Task-space control: both arms hold their tools at fixed points of the inertial frame while the
//! platform, standing on its suspension, rides the paper's road (heaving, pitching and rolling
//! under the wheels), against a joint-space controller with the same gains that holds the arm
//! joints still.
//!
//! Written against the generated crate as a user's controller would be. Each cycle it reads the
//! state and the road, and evaluates with the generated functions of `two_puma`:
//! `frame_kinematics` (tool positions `x`, the 6 x 12 Jacobian `J` of their positions and
//! `J̇ qd`) and `forward_dynamics` (`qdd = H⁻¹ (τ - C - G)`, the generated H, C and G solved by
//! their unrolled factorization). The platform is free: the arm torques `τ_a` are the only
//! inputs, and they move the platform too. Because `qdd` is affine in `τ`,
//! `qdd = qdd₀ + H⁻¹ Sᵀ τ_a` (with `qdd₀` at `τ = 0`, and `H⁻¹ Sᵀ` from one call per arm
//! joint), the tools' accelerations are `a = J qdd₀ + J H⁻¹ Sᵀ τ_a + J̇ qd`; the controller
//! solves `J H⁻¹ Sᵀ τ_a = a* - J qdd₀ - J̇ qd` for the torques that give the wanted
//! accelerations `a* = Kp (x_ref - x) - Kd v`: exact task-space computed torque on a floating
//! base. The run starts at rest on the road as it is at t = 0, and reports the tools' position
//! errors (this machine: task space 1.6e-12 m largest, 7.9e-13 m RMS; joint space 8.5e-2 m
//! largest, 5.5e-2 m RMS: holding the joints still lets the platform carry the tools).
//!
//!     cargo run --release -p generated --features runtime --example task_space_control

use generated::models::two_puma::{self, CORNERS, DOF, FRAMES, Params, TwoPuma};
use generated::runtime::{Applied, Integrator, Road, Simulator, State, solve, static_equilibrium};

/// The arm joints' coordinates (a1_q1..a1_q3, a2_q1..a2_q3).
const ARM: std::ops::Range<usize> = 6..DOF;
const KP: f64 = 400.0;
const KD: f64 = 40.0;

/// The road heights and rates under the corners at `t`.
fn road_at(road: &[Road; CORNERS], t: f64) -> ([f64; CORNERS], [f64; CORNERS]) {
    let (mut h, mut hd) = ([0.0; CORNERS], [0.0; CORNERS]);
    for (i, r) in road.iter().enumerate() {
        (h[i], hd[i]) = r.height_and_rate(t);
    }
    (h, hd)
}

/// Holds both tools at `target` (inertial frame).
struct TaskSpace {
    params: Params,
    road: [Road; CORNERS],
    target: [[f64; 3]; FRAMES],
}

impl TaskSpace {
    fn torques(&self, t: f64, s: &State<DOF>) -> [f64; DOF] {
        let p = &self.params;
        let (road, road_rate) = road_at(&self.road, t);
        let (mut x, mut rotation) = ([[0.0; 3]; FRAMES], [[[0.0; 3]; 3]; FRAMES]);
        let (mut jacobian, mut bias) = ([[[0.0; DOF]; 6]; FRAMES], [[0.0; 6]; FRAMES]);
        two_puma::frame_kinematics(
            p,
            &s.q,
            &s.qd,
            &mut x,
            &mut rotation,
            &mut jacobian,
            &mut bias,
        );
        // The tools' positions only: rows 0-2 of each frame's Jacobian, stacked.
        let row = |k: usize| &jacobian[k / 3][k % 3];
        let accelerations = |tau: &[f64; DOF]| {
            let mut qdd = [0.0; DOF];
            two_puma::forward_dynamics(p, &s.q, &s.qd, tau, &road, &road_rate, &mut qdd);
            qdd
        };
        let free = accelerations(&[0.0; DOF]);
        let mut gain = [[0.0; 6]; 6];
        for (column, joint) in ARM.enumerate() {
            let mut unit = [0.0; DOF];
            unit[joint] = 1.0;
            let with = accelerations(&unit);
            for (k, g) in gain.iter_mut().enumerate() {
                g[column] = (0..DOF).map(|i| row(k)[i] * (with[i] - free[i])).sum();
            }
        }
        let rhs: [f64; 6] = std::array::from_fn(|k| {
            let (f, axis) = (k / 3, k % 3);
            let v: f64 = (0..DOF).map(|i| row(k)[i] * s.qd[i]).sum();
            let wanted = KP * (self.target[f][axis] - x[f][axis]) - KD * v;
            let drift: f64 = (0..DOF).map(|i| row(k)[i] * free[i]).sum();
            wanted - drift - bias[f][axis]
        });
        let arm = solve(gain, rhs).unwrap_or([0.0; 6]);
        let mut tau = [0.0; DOF];
        tau[ARM].copy_from_slice(&arm);
        tau
    }
}

/// Holds the arm joints at `target` with the same gains: joint-space computed torque, the
/// platform's accelerations solved from its rows as in examples/computed_torque.rs.
struct JointSpace {
    params: Params,
    road: [Road; CORNERS],
    target: [f64; DOF],
}

impl JointSpace {
    fn torques(&self, t: f64, s: &State<DOF>) -> [f64; DOF] {
        let (road, road_rate) = road_at(&self.road, t);
        let (mut h, mut c, mut g) = ([[0.0; DOF]; DOF], [0.0; DOF], [0.0; DOF]);
        two_puma::dynamics_terms(
            &self.params,
            &s.q,
            &s.qd,
            &road,
            &road_rate,
            &mut h,
            &mut c,
            &mut g,
        );
        let mut qdd = [0.0; DOF];
        for i in ARM {
            qdd[i] = KP * (self.target[i] - s.q[i]) - KD * s.qd[i];
        }
        let h_bb: [[f64; 6]; 6] = std::array::from_fn(|i| std::array::from_fn(|j| h[i][j]));
        let rhs: [f64; 6] =
            std::array::from_fn(|i| -c[i] - g[i] - ARM.map(|j| h[i][j] * qdd[j]).sum::<f64>());
        qdd[..6].copy_from_slice(&solve(h_bb, rhs).unwrap_or([0.0; 6]));
        let mut tau = [0.0; DOF];
        for i in ARM {
            tau[i] = c[i] + g[i] + (0..DOF).map(|j| h[i][j] * qdd[j]).sum::<f64>();
        }
        tau
    }
}

/// The paper's road (Table 1), under a platform that stands: the road moves under the wheels.
fn paper_road() -> [Road; CORNERS] {
    let corner = |amplitude, offset| Road::Sinusoid {
        amplitude,
        wavelength: 0.6,
        speed: 2.0,
        offset,
    };
    [
        corner(0.09, 1.0),
        corner(0.08, 1.0),
        corner(0.12, -1.0),
        corner(0.16, -1.0),
    ]
}

/// Tool position errors over a 5 s run: (largest, RMS), m.
fn run(
    forces: impl FnMut(f64, &State<DOF>) -> Applied<DOF>,
    start: State<DOF>,
    target: [[f64; 3]; FRAMES],
) -> (f64, f64) {
    let p = Params::default();
    let mut plant = Simulator::<TwoPuma, _, DOF, CORNERS>::new(
        p,
        std::array::from_fn(|_| None),
        paper_road(),
        forces,
    );
    let (mut worst, mut sum, mut count) = (0.0f64, 0.0, 0usize);
    plant
        .run(
            Integrator::Adaptive {
                tolerance: 1e-9,
                max_step: 0.002,
            },
            0.0,
            start,
            5.0,
            0.005,
            |sample| {
                let (mut x, mut r) = ([[0.0; 3]; FRAMES], [[[0.0; 3]; 3]; FRAMES]);
                two_puma::frame_poses(&p, &sample.state.q, &mut x, &mut r);
                for f in 0..FRAMES {
                    let e2: f64 = (0..3).map(|i| (x[f][i] - target[f][i]).powi(2)).sum();
                    worst = worst.max(e2.sqrt());
                    sum += e2;
                    count += 1;
                }
            },
        )
        .expect("the closed loop runs");
    (worst, (sum / count as f64).sqrt())
}

fn main() {
    let p = Params::default();
    // Standing on the springs, arms bent (shoulder 0.8 rad down, elbow 1.6 rad: well inside the reach, away from the
    // stretched-arm singularity).
    let mut guess = State {
        q: [0.0; DOF],
        qd: [0.0; DOF],
    };
    guess.q[2] = 0.554;
    for arm in [6, 9] {
        guess.q[arm + 1] = 0.8;
        guess.q[arm + 2] = 1.6;
    }
    // At rest on the road as it is at t = 0, the arms held where they are.
    let platform: [bool; DOF] = std::array::from_fn(|i| i < 6);
    let start = static_equilibrium::<TwoPuma, DOF, CORNERS>(
        &p,
        &guess,
        &platform,
        &road_at(&paper_road(), 0.0).0,
        &Applied::NONE,
    )
    .expect("the platform has an equilibrium");
    let (mut target, mut r) = ([[0.0; 3]; FRAMES], [[[0.0; 3]; 3]; FRAMES]);
    two_puma::frame_poses(&p, &start.q, &mut target, &mut r);

    let task = TaskSpace {
        params: p,
        road: paper_road(),
        target,
    };
    let (task_worst, task_rms) = run(
        move |t, s| Applied {
            joint: task.torques(t, s),
            wrench: [0.0; 6],
        },
        start,
        target,
    );
    let joint = JointSpace {
        params: p,
        road: paper_road(),
        target: start.q,
    };
    let (joint_worst, joint_rms) = run(
        move |t, s| Applied {
            joint: joint.torques(t, s),
            wrench: [0.0; 6],
        },
        start,
        target,
    );

    println!(
        "5 s on the paper's road, both tools held at their starting points (Kp = {KP}, Kd = {KD}):"
    );
    println!(
        "  task-space computed torque:  largest error {task_worst:.3e} m, RMS {task_rms:.3e} m"
    );
    println!(
        "  joint-space computed torque: largest error {joint_worst:.3e} m, RMS {joint_rms:.3e} m"
    );
}
