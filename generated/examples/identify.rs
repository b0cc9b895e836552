//! Identifying an unknown payload and the suspension of two_puma from its motion, with the
//! generated base regressor.
//!
//! The "real" robot is two_puma with a 5 kg payload (a point mass) at arm 1's tool point, 1.0 m
//! out along its last link (which the model does not know), on the paper's road. Its arm
//! joints follow an exciting trajectory, a sum of two sines per joint at frequencies no two joints
//! share (a one-period Fourier series is the usual choice; two terms are enough here because the
//! platform's free motion adds excitation), and the runtime simulates it; the "measurements" are
//! the sampled `q`, `qd`, `qdd` and the joint torques, with noise: 1e-5 rad or m on `q`, 1e-4 on
//! `qd`, 1e-3 on `qdd` and 0.5 N m (or N) on the torques, from a fixed seed. The platform's rows
//! count too: no force acts on its coordinates but the suspension's, which the regressor holds.
//!
//! The base parameters are the weighted least-squares solution of `Y_base β = τ` over every
//! sample, each coordinate's rows weighted by the inverse of its residual's spread after a first,
//! unweighted solve. The payload's mass is the change of the base parameter
//! `a1_q2_mx + a1_q3_m` from the model's own, its first moment that of `a1_q3_mx`;
//! the springs and dampers are base parameters of their own (`<corner>_k`, `<corner>_c`). The
//! estimate then predicts the torques of a second, different trajectory.
//!
//! ```sh
//! cargo run --release -p generated --features runtime --example identify
//! ```

use generated::models::two_puma::{
    self, BASE_PARAMETER_COMBINATIONS, BASE_PARAMETERS, CORNERS, DOF, Params, TwoPuma,
};
use generated::runtime::{
    Applied, Integrator, Road, Simulator, State, Trajectory, static_equilibrium,
};
use nalgebra::{DMatrix, DVector};

/// The payload the model does not know: mass, and position in arm 1's last link frame (on the
/// link's axis, where the model's `Params` can hold the merged link exactly: its CM has only an
/// x component and its inertia no xx entry).
const PAYLOAD_MASS: f64 = 5.0;
const PAYLOAD_AT: [f64; 3] = [1.0, 0.0, 0.0];

/// Measurement noise (standard deviations).
const NOISE_Q: f64 = 1e-5;
const NOISE_QD: f64 = 1e-4;
const NOISE_QDD: f64 = 1e-3;
const NOISE_TAU: f64 = 0.5;

/// Simulated time and sampling.
const DURATION: f64 = 20.0;
const INTERVAL: f64 = 0.01;

fn main() {
    let truth = with_payload(&Params::default());
    let (excite, check) = (experiment(&truth, 0), experiment(&truth, 1));
    let geometry = Params::default();
    let (estimate, condition) = identify(&geometry, &excite);
    let mut nominal = [0.0; BASE_PARAMETERS];
    two_puma::base_parameters(&Params::default(), &mut nominal);
    let mut exact = [0.0; BASE_PARAMETERS];
    two_puma::base_parameters(&truth, &mut exact);
    let index = |text: &str| {
        BASE_PARAMETER_COMBINATIONS
            .iter()
            .position(|c| *c == text)
            .unwrap_or_else(|| panic!("no base parameter `{text}`"))
    };
    let change = |k: usize| estimate[k] - nominal[k];
    let mass = change(index("a1_q2_mx + a1_q3_m"));
    let x = change(index("a1_q3_mx")) / mass;
    println!(
        "{} samples of {DOF} coordinates, {BASE_PARAMETERS} base parameters; condition number of the column-scaled stacked base regressor: {condition:.1}",
        excite.len()
    );
    println!(
        "payload mass: {mass:.4} kg (true {PAYLOAD_MASS}), error {:.2} %",
        100.0 * (mass - PAYLOAD_MASS).abs() / PAYLOAD_MASS
    );
    println!(
        "payload position along the link: {x:.4} m (true {}), error {:.1} mm",
        PAYLOAD_AT[0],
        1e3 * (x - PAYLOAD_AT[0]).abs()
    );
    for corner in ["front_left", "front_right", "rear_left", "rear_right"] {
        let (k, c) = (
            estimate[index(&format!("{corner}_k"))],
            estimate[index(&format!("{corner}_c"))],
        );
        println!(
            "{corner}: K {k:.1} N/m (true {:.1}, {:+.3} %), C {c:.1} N s/m (true {:.1}, {:+.3} %)",
            exact[index(&format!("{corner}_k"))],
            100.0 * (k / exact[index(&format!("{corner}_k"))] - 1.0),
            exact[index(&format!("{corner}_c"))],
            100.0 * (c / exact[index(&format!("{corner}_c"))] - 1.0),
        );
    }
    // From the platform's motion alone (its rows, no joint torque), the arms as the model has
    // them (the payload unknown): the corners' parameters only.
    let suspension: Vec<usize> = (0..BASE_PARAMETERS)
        .filter(|&k| {
            ["front_", "rear_"]
                .iter()
                .any(|p| BASE_PARAMETER_COMBINATIONS[k].starts_with(p))
        })
        .collect();
    let alone = platform_only(&geometry, &nominal, &suspension, &excite);
    for corner in ["front_left", "front_right", "rear_left", "rear_right"] {
        let (k, c) = (index(&format!("{corner}_k")), index(&format!("{corner}_c")));
        let at = |i: usize| alone[suspension.iter().position(|&s| s == i).unwrap()];
        println!(
            "{corner} from the platform's motion alone: K {:.1} N/m ({:+.3} %), C {:.1} N s/m ({:+.3} %)",
            at(k),
            100.0 * (at(k) / exact[k] - 1.0),
            at(c),
            100.0 * (at(c) / exact[c] - 1.0)
        );
    }
    let (rms, torque_rms) = prediction_error(&geometry, &estimate, &check);
    println!(
        "second trajectory: torque prediction error {rms:.3} N m RMS over the arm joints ({:.2} % of their RMS torque {torque_rms:.1} N m)",
        100.0 * rms / torque_rms
    );
}

/// The model's parameters with the payload merged into arm 1's last link (its mass, CM and
/// inertia about the new CM by the parallel-axis theorem).
fn with_payload(p: &Params) -> Params {
    let m1 = p.a1_q3_mass;
    let c1 = [p.a1_q3_com_x, 0.0, 0.0];
    let total = m1 + PAYLOAD_MASS;
    let c: [f64; 3] = std::array::from_fn(|i| (m1 * c1[i] + PAYLOAD_MASS * PAYLOAD_AT[i]) / total);
    let shift = |m: f64, d: [f64; 3], i: usize, j: usize| {
        let dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        m * (if i == j { dd } else { 0.0 } - d[i] * d[j])
    };
    let d1: [f64; 3] = std::array::from_fn(|i| c1[i] - c[i]);
    let d2: [f64; 3] = std::array::from_fn(|i| PAYLOAD_AT[i] - c[i]);
    let inertia =
        |i: usize, j: usize, own: f64| own + shift(m1, d1, i, j) + shift(PAYLOAD_MASS, d2, i, j);
    Params {
        a1_q3_mass: total,
        a1_q3_com_x: c[0],
        a1_q3_inertia_yy: inertia(1, 1, p.a1_q3_inertia_yy),
        a1_q3_inertia_zz: inertia(2, 2, p.a1_q3_inertia_zz),
        ..*p
    }
}

/// One sample: the noisy measurements and the torques.
struct Sample {
    q: [f64; DOF],
    qd: [f64; DOF],
    qdd: [f64; DOF],
    tau: [f64; DOF],
    t: f64,
}

/// Simulates the real robot along exciting trajectory `set` and returns the noisy samples.
fn experiment(truth: &Params, set: usize) -> Vec<Sample> {
    let frequencies = [
        [1.1, 2.3, 1.7, 0.9, 2.9, 1.3],
        [0.7, 1.9, 2.6, 1.4, 0.8, 2.2],
    ][set];
    let mut prescribed: [Option<Trajectory>; DOF] = std::array::from_fn(|_| None);
    for (k, &f) in frequencies.iter().enumerate() {
        // The waist swings wide, shoulder and elbow less, about a bent pose.
        let amplitude = [0.8, 0.5, 0.6][k % 3];
        let offset = [0.0, -0.4, 0.8][k % 3];
        prescribed[6 + k] = Some(Trajectory::Sinusoid {
            offset,
            amplitude,
            frequency: f,
            phase: 0.3 * k as f64,
        });
    }
    let road = paper_road();
    let mut sim = Simulator::<TwoPuma, _, DOF, CORNERS>::new(
        *truth,
        prescribed,
        road.clone(),
        |_t, _s: &State<DOF>| Applied::NONE,
    );
    let mut start = State {
        q: [0.0; DOF],
        qd: [0.0; DOF],
    };
    start.q[2] = 0.3;
    sim.enforce(0.0, &mut start);
    let free: [bool; DOF] = std::array::from_fn(|i| i < 6);
    let mut initial = static_equilibrium::<TwoPuma, DOF, CORNERS>(
        truth,
        &start,
        &free,
        &[0.0; CORNERS],
        &Applied::NONE,
    )
    .expect("an equilibrium");
    initial.qd[0] = 2.0;
    let mut noise = Noise(0x0005_DEEC_E66D + set as u64);
    let mut samples = Vec::new();
    sim.run(
        Integrator::Adaptive {
            tolerance: 1e-10,
            max_step: 0.005,
        },
        0.0,
        initial,
        DURATION,
        INTERVAL,
        |s| {
            let mut tau = s.evaluation.prescribed_forces;
            for (i, x) in tau.iter_mut().enumerate() {
                if i >= 6 {
                    *x += NOISE_TAU * noise.normal();
                }
            }
            let mut perturbed =
                |v: &[f64; DOF], sigma: f64| std::array::from_fn(|i| v[i] + sigma * noise.normal());
            samples.push(Sample {
                q: perturbed(&s.state.q, NOISE_Q),
                qd: perturbed(&s.state.qd, NOISE_QD),
                qdd: perturbed(&s.evaluation.qdd, NOISE_QDD),
                tau,
                t: s.t,
            });
        },
    )
    .expect("the simulation runs");
    samples
}

/// Table 1's road at the platform's 2 m/s.
fn paper_road() -> [Road; CORNERS] {
    [(0.09, 1.0), (0.08, 1.0), (0.12, -1.0), (0.16, -1.0)].map(|(amplitude, offset)| {
        Road::Sinusoid {
            amplitude,
            wavelength: 0.6,
            speed: 2.0,
            offset,
        }
    })
}

/// Every row `Y_base(sample)` with its torque.
fn rows(
    geometry: &Params,
    samples: &[Sample],
) -> (Vec<[f64; BASE_PARAMETERS]>, Vec<f64>, Vec<usize>) {
    let road = paper_road();
    let (mut a, mut b, mut coordinate) = (Vec::new(), Vec::new(), Vec::new());
    for s in samples {
        let at = road.clone().map(|r| r.height_and_rate(s.t));
        let (heights, rates) = (at.map(|h| h.0), at.map(|h| h.1));
        let mut y = [[0.0; BASE_PARAMETERS]; DOF];
        two_puma::base_regressor(geometry, &s.q, &s.qd, &s.qdd, &heights, &rates, &mut y);
        for (i, row) in y.iter().enumerate() {
            a.push(*row);
            b.push(s.tau[i]);
            coordinate.push(i);
        }
    }
    (a, b, coordinate)
}

/// Weighted least squares for `β`, and the condition number of the column-scaled system.
fn identify(geometry: &Params, samples: &[Sample]) -> ([f64; BASE_PARAMETERS], f64) {
    let (a, b, coordinate) = rows(geometry, samples);
    let solve = |weights: &[f64]| -> (DVector<f64>, f64) {
        let m = DMatrix::from_fn(a.len(), BASE_PARAMETERS, |r, c| {
            weights[coordinate[r]] * a[r][c]
        });
        // Columns scaled to unit norm for the solve and the condition number.
        let scales: Vec<f64> = (0..BASE_PARAMETERS)
            .map(|c| m.column(c).norm().max(1e-300))
            .collect();
        let scaled = DMatrix::from_fn(a.len(), BASE_PARAMETERS, |r, c| m[(r, c)] / scales[c]);
        let rhs = DVector::from_fn(b.len(), |r, _| weights[coordinate[r]] * b[r]);
        let svd = scaled.svd(true, true);
        let s = &svd.singular_values;
        let condition = s.max() / s.min();
        let x = svd.solve(&rhs, 1e-14).expect("a least-squares solution");
        (
            DVector::from_fn(BASE_PARAMETERS, |c, _| x[c] / scales[c]),
            condition,
        )
    };
    let (first, _) = solve(&[1.0; DOF]);
    // Each coordinate's residual spread after the unweighted solve: its rows' weight.
    let mut sums = [(0.0, 0usize); DOF];
    for (r, row) in a.iter().enumerate() {
        let predicted: f64 = row.iter().zip(first.iter()).map(|(y, x)| y * x).sum();
        let e = b[r] - predicted;
        sums[coordinate[r]].0 += e * e;
        sums[coordinate[r]].1 += 1;
    }
    let weights: Vec<f64> = sums
        .iter()
        .map(|&(s, n)| 1.0 / (s / n as f64).sqrt().max(1e-9))
        .collect();
    let (beta, condition) = solve(&weights);
    (std::array::from_fn(|k| beta[k]), condition)
}

/// The base parameters `unknown` from the platform's rows only (no force acts on its coordinates
/// but the suspension's), the others held at `known`.
fn platform_only(
    geometry: &Params,
    known: &[f64; BASE_PARAMETERS],
    unknown: &[usize],
    samples: &[Sample],
) -> Vec<f64> {
    let (a, b, coordinate) = rows(geometry, samples);
    let platform: Vec<usize> = (0..a.len()).filter(|&r| coordinate[r] < 6).collect();
    let m = DMatrix::from_fn(platform.len(), unknown.len(), |i, j| {
        a[platform[i]][unknown[j]]
    });
    let rhs = DVector::from_fn(platform.len(), |i, _| {
        let r = platform[i];
        let others: f64 = (0..BASE_PARAMETERS)
            .filter(|k| !unknown.contains(k))
            .map(|k| a[r][k] * known[k])
            .sum();
        b[r] - others
    });
    let scales: Vec<f64> = (0..unknown.len())
        .map(|c| m.column(c).norm().max(1e-300))
        .collect();
    let scaled = DMatrix::from_fn(m.nrows(), m.ncols(), |r, c| m[(r, c)] / scales[c]);
    let x = scaled
        .svd(true, true)
        .solve(&rhs, 1e-14)
        .expect("a least-squares solution");
    (0..unknown.len()).map(|c| x[c] / scales[c]).collect()
}

/// The RMS error of the torques predicted by `β` on `samples` (over the arm joints), and their
/// RMS.
fn prediction_error(
    geometry: &Params,
    beta: &[f64; BASE_PARAMETERS],
    samples: &[Sample],
) -> (f64, f64) {
    let (a, b, coordinate) = rows(geometry, samples);
    let (mut error, mut size, mut count) = (0.0, 0.0, 0usize);
    for (r, row) in a.iter().enumerate() {
        if coordinate[r] < 6 {
            continue;
        }
        let predicted: f64 = row.iter().zip(beta).map(|(y, x)| y * x).sum();
        error += (predicted - b[r]).powi(2);
        size += b[r] * b[r];
        count += 1;
    }
    ((error / count as f64).sqrt(), (size / count as f64).sqrt())
}

/// Gaussian noise from a fixed seed (xorshift and Box–Muller).
struct Noise(u64);

impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}
