//! Energy balances of the runtime, the torques it reports, and its stop at the Euler singularity.

use super::*;

#[test]
fn without_dampers_energy_is_conserved() {
    let mut sim = free_platform(0.0);
    // The running simulator is borrowed by its run; a twin evaluates the energies.
    let probe = free_platform(0.0);
    let start = lively_start();
    let e0 = total_energy(&probe, 0.0, &start);
    let mut energies = Vec::new();
    sim.run(
        Integrator::Adaptive {
            tolerance: 1e-11,
            max_step: 0.005,
        },
        0.0,
        start,
        2.0,
        0.01,
        |s| energies.push(total_energy(&probe, s.t, &s.state)),
    )
    .unwrap();
    let drift = energies.iter().fold(0.0f64, |m, e| m.max((e - e0).abs()));
    println!("energy {e0:.6} J, largest drift {drift:e} J");
    assert!(
        drift < 1e-6 * e0.abs(),
        "energy drifts by {drift:e} J of {e0} J"
    );
}

#[test]
fn with_dampers_energy_falls_by_the_dissipated_work() {
    let damping = 9e3;
    let mut sim = free_platform(damping);
    let probe = free_platform(damping);
    let start = lively_start();
    let interval = 0.001;
    let mut samples: Vec<(f64, f64)> = Vec::new(); // (energy, dissipated power 2D)
    sim.run(
        Integrator::Adaptive {
            tolerance: 1e-11,
            max_step: 0.002,
        },
        0.0,
        start,
        1.0,
        interval,
        |s| {
            let (t_kin, u, d) = probe.energies(s.t, &s.state);
            samples.push((t_kin + u, 2.0 * d));
        },
    )
    .unwrap();
    // Simpson's rule over pairs of intervals for the dissipated work.
    let mut work = 0.0;
    let mut worst: f64 = 0.0;
    let e0 = samples[0].0;
    for k in (2..samples.len()).step_by(2) {
        work += interval / 3.0 * (samples[k - 2].1 + 4.0 * samples[k - 1].1 + samples[k].1);
        worst = worst.max((samples[k].0 + work - e0).abs());
    }
    let lost = e0 - samples.last().unwrap().0;
    println!("energy lost {lost:.6} J, dissipated work {work:.6} J, largest imbalance {worst:e} J");
    assert!(lost > 100.0, "the dampers must take energy out ({lost} J)");
    assert!(
        worst < 1e-6 * lost,
        "energy balance off by {worst:e} J of {lost} J"
    );
}

/// The torques the runtime reports for the prescribed arms are the inverse dynamics of the
/// simulated motion: `(H qdd + C + G)` at the sampled state, with the free coordinates'
/// accelerations taken by central differences of the sampled rates (not from the runtime's solve).
#[test]
fn the_joint_torques_are_the_inverse_dynamics_of_the_simulated_motion() {
    let root = verification::root();
    let text = std::fs::read_to_string(root.join("models/two_puma.paper.toml")).unwrap();
    let text = text
        .replace("duration = 5.0", "duration = 0.3")
        .replace("output_interval = 0.01", "output_interval = 0.0002");
    let scenario = Scenario::parse(text, "two_puma.paper.toml (shortened)").unwrap();
    let report = simulation::run(&scenario, &root.join("models"), false).unwrap();
    let p = two_puma::Params::default();
    let dt = 0.0002;
    let road: Vec<Road> = ["0.09 1", "0.08 1", "0.12 -1", "0.16 -1"]
        .iter()
        .map(|s| {
            let mut f = s.split(' ').map(|x| x.parse::<f64>().unwrap());
            Road::Sinusoid {
                amplitude: f.next().unwrap(),
                wavelength: 0.6,
                speed: 2.0,
                offset: f.next().unwrap(),
            }
        })
        .collect();
    let column = |i: usize| -> Vec<f64> { report.rows.iter().map(|r| r[i]).collect() };
    // Largest absolute deviation and largest torque, for a normwise relative deviation: the
    // difference quotient's error (the road's fourth derivative is 2e4 m/s^4) is absolute.
    let (mut worst, mut scale): (f64, f64) = (0.0, 0.0);
    for k in 1..report.rows.len() - 1 {
        let row = &report.rows[k];
        let t = row[0];
        let q: [f64; 12] = std::array::from_fn(|i| row[1 + i]);
        let qd: [f64; 12] = std::array::from_fn(|i| row[13 + i]);
        let qdd: [f64; 12] = std::array::from_fn(|i| {
            let rates = column(13 + i);
            (rates[k + 1] - rates[k - 1]) / (2.0 * dt)
        });
        let heights: [f64; 4] = std::array::from_fn(|i| road[i].height_and_rate(t).0);
        let rates: [f64; 4] = std::array::from_fn(|i| road[i].height_and_rate(t).1);
        let (mut h, mut c, mut g) = ([[0.0; 12]; 12], [0.0; 12], [0.0; 12]);
        two_puma::mass_matrix(&p, &q, &mut h);
        two_puma::velocity_terms(&p, &q, &qd, &rates, &mut c);
        two_puma::gravity_terms(&p, &q, &heights, &mut g);
        for (n, i) in (6..12).enumerate() {
            let inverse: f64 = (0..12).map(|j| h[i][j] * qdd[j]).sum::<f64>() + c[i] + g[i];
            let reported = row[25 + n];
            worst = worst.max((inverse - reported).abs());
            scale = scale.max(reported.abs());
        }
    }
    let relative = worst / scale;
    println!(
        "joint torques against inverse dynamics: largest deviation {worst:e} N m of {scale:.1} N m ({relative:e})"
    );
    assert!(
        relative < 1e-5,
        "joint torques differ from the inverse dynamics by {relative:e} of the largest"
    );
}

#[test]
fn the_runtime_stops_at_the_euler_singularity_with_a_clear_error() {
    let mut sim = free_platform(9e3);
    let mut state = lively_start();
    // Roll (the middle angle of z-x-y) just short of pi/2.
    state.q[4] = std::f64::consts::FRAC_PI_2 - 1e-4;
    let err = sim.evaluate(0.0, &state).unwrap_err();
    assert!(
        matches!(
            err,
            generated::runtime::SimError::EulerSingularity { angle: "roll", .. }
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("`roll`"), "{err}");
    // Rolling at 10 rad/s from 1.45 rad reaches it within the run, which stops there.
    let mut start = lively_start();
    (start.q[4], start.qd[4]) = (1.45, 10.0);
    let result = sim.run(
        Integrator::Rk4 { step: 1e-4 },
        0.0,
        start,
        1.0,
        0.01,
        |_| {},
    );
    let err = result.unwrap_err();
    assert!(
        matches!(err, generated::runtime::SimError::EulerSingularity { .. }),
        "{err:?}"
    );
}
