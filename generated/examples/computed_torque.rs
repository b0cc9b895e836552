//! Computed-torque tracking of an arm motion while the platform rides the paper's road.
//!
//! The controller depends on the generated crate the way a user's would: every control cycle it
//! reads the state and the road under the wheels, evaluates the generated `H`, `C` and `G` of
//! `two_puma`, and commands the six arm torques that give the arms the accelerations
//! `qdd_a = qdd_ref + Kd ė + Kp e`. Because the platform moves with the arms, it first solves the
//! platform's rows, `H_bb qdd_b = -C_b - G_b - H_ba qdd_a`, then sets
//! `τ_a = H_ab qdd_b + H_aa qdd_a + C_a + G_a`. The runtime closes the loop: all twelve
//! coordinates are free, the arms driven only by these torques.
//!
//!     cargo run --release -p generated --features runtime --example computed_torque

use generated::models::two_puma::{self, CORNERS, DOF, Params, TwoPuma};
use generated::runtime::{Applied, Integrator, Road, Simulator, State, Trajectory, solve};

/// The platform's coordinates, then the arms' (a1_q1..a1_q3, a2_q1..a2_q3).
const PLATFORM: std::ops::Range<usize> = 0..6;
const ARM: std::ops::Range<usize> = 6..DOF;

/// The computed-torque law for the arm joints.
struct Controller {
    params: Params,
    road: [Road; CORNERS],
    reference: [Trajectory; 6],
    kp: f64,
    kd: f64,
}

impl Controller {
    fn torques(&self, t: f64, s: &State<DOF>) -> [f64; DOF] {
        let (mut road, mut road_rate) = ([0.0; CORNERS], [0.0; CORNERS]);
        for (i, r) in self.road.iter().enumerate() {
            (road[i], road_rate[i]) = r.height_and_rate(t);
        }
        let (mut h, mut c, mut g) = ([[0.0; DOF]; DOF], [0.0; DOF], [0.0; DOF]);
        two_puma::mass_matrix(&self.params, &s.q, &mut h);
        two_puma::velocity_terms(&self.params, &s.q, &s.qd, &road_rate, &mut c);
        two_puma::gravity_terms(&self.params, &s.q, &road, &mut g);

        let mut qdd = [0.0; DOF];
        for (k, i) in ARM.enumerate() {
            let (q, qd, qdd_ref) = self.reference[k].eval(t);
            qdd[i] = qdd_ref + self.kd * (qd - s.qd[i]) + self.kp * (q - s.q[i]);
        }
        let h_bb: [[f64; 6]; 6] = std::array::from_fn(|i| std::array::from_fn(|j| h[i][j]));
        let rhs: [f64; 6] =
            std::array::from_fn(|i| -c[i] - g[i] - ARM.map(|j| h[i][j] * qdd[j]).sum::<f64>());
        let qdd_b = solve(h_bb, rhs).unwrap_or([0.0; 6]);
        qdd[PLATFORM].copy_from_slice(&qdd_b);

        let mut tau = [0.0; DOF];
        for i in ARM {
            tau[i] = c[i] + g[i] + (0..DOF).map(|j| h[i][j] * qdd[j]).sum::<f64>();
        }
        tau
    }
}

/// The paper's road (Table 1).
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

fn main() {
    let swing = |to: f64| Trajectory::Quintic {
        start: 0.5,
        end: 2.5,
        from: 0.0,
        to,
    };
    let reference = [
        swing(0.6),
        swing(-0.4),
        swing(0.8),
        swing(-0.6),
        swing(0.3),
        swing(-0.5),
    ];
    let controller = Controller {
        params: Params::default(),
        road: paper_road(),
        reference: reference.clone(),
        kp: 400.0,
        kd: 40.0,
    };
    let mut plant = Simulator::<TwoPuma, _, DOF, CORNERS>::new(
        Params::default(),
        std::array::from_fn(|_| None),
        paper_road(),
        move |t, s: &State<DOF>| Applied {
            joint: controller.torques(t, s),
            wrench: [0.0; 6],
        },
    );

    let mut start = State {
        q: [0.0; DOF],
        qd: [0.0; DOF],
    };
    start.q[2] = 0.554;
    start.qd[0] = 2.0;
    let mut worst = 0.0f64;
    let run = plant
        .run(
            Integrator::Adaptive {
                tolerance: 1e-9,
                max_step: 0.005,
            },
            0.0,
            start,
            3.0,
            0.01,
            |sample| {
                for (k, i) in ARM.enumerate() {
                    worst = worst.max((reference[k].eval(sample.t).0 - sample.state.q[i]).abs());
                }
            },
        )
        .expect("the closed loop runs");
    println!(
        "3 s of closed-loop driving over the paper's road in {} integrator steps",
        run.steps
    );
    println!("largest arm tracking error: {worst:.3e} rad");
    let finals: Vec<String> = ARM
        .map(|i| format!("{} = {:.4}", two_puma::COORDINATES[i], run.state.q[i]))
        .collect();
    println!("final arm angles: {}", finals.join(", "));
}
