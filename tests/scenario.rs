//! The paper's scenario against an independent reference, and energy balances of the runtime.

use generated::models::two_puma::{self, TwoPuma};
use generated::runtime::{Applied, Integrator, Road, Simulator, State};
use lab::run::{self as simulation, Report};
use lab::scenario::Scenario;

fn run_file(path: &str) -> Report {
    let root = verification::root();
    let scenario = Scenario::load(&root.join(path), path).unwrap_or_else(|e| panic!("{e}"));
    simulation::run(&scenario, &root.join("models"), false).unwrap_or_else(|e| panic!("{e:#}"))
}

/// The reference CSV made by tests/reference/simulate_paper.py: header, then rows.
fn reference() -> (Vec<String>, Vec<Vec<f64>>) {
    let table = reference_table();
    (table.columns, table.rows)
}

fn reference_table() -> simulation::Table {
    let path = verification::root().join("tests/golden/two_puma_paper.csv");
    simulation::Table::load(&path).unwrap_or_else(|e| panic!("{e:#}"))
}

/// A fresh folder under the system's temporary directory.
fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Width and height of a PNG file, from its header.
fn png_size(path: &std::path::Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(
        &bytes[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is a PNG",
        path.display()
    );
    let word = |at: usize| u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap());
    (word(16), word(20))
}

#[test]
fn the_figures_compare_every_plotted_column_with_the_reference() {
    let ours = run_file("models/two_puma.paper.toml");
    let table = reference_table();
    let model = codegen::model::load(&verification::root().join("models/two_puma.toml")).unwrap();
    let out = scratch("figures");
    let figures = lab::pictures::figures::plot_report(&ours, &model, &out, Some(&table)).unwrap();
    // The reference has t, x, y (not plotted), then z, the angles and the torques.
    let expected: Vec<&str> = table.columns[3..].iter().map(String::as_str).collect();
    assert_eq!(figures.compared, expected);
    // A compared figure has the difference axis under the plot: it is taller than a plain one.
    let (_, compared) = png_size(&out.join("pitch.png"));
    let (_, plain) = png_size(&out.join("wheel_loads.png"));
    assert!(compared > plain + 150, "{compared} px against {plain} px");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn the_animation_has_a_frame_every_forty_milliseconds() {
    let root = verification::root();
    let ours = run_file("models/two_puma.paper.toml");
    let model = codegen::model::load(&root.join("models/two_puma.toml")).unwrap();
    let path = "models/two_puma.paper.toml";
    let scenario = Scenario::load(&root.join(path), path).unwrap();
    let corners: Vec<&str> = model.corners.iter().map(|c| c.name.as_str()).collect();
    let roads = scenario.road_under(&corners, &root.join("models")).unwrap();
    let out = scratch("animation");
    let file = out.join("animation.gif");
    let animation = lab::pictures::animate::animation(&file, &model, &ours, &roads, false).unwrap();
    // 5 s from t = 0, both ends included.
    assert_eq!(animation.frames, 126);
    assert_eq!(animation.interval, lab::pictures::animate::FRAME_INTERVAL);
    assert_eq!(&std::fs::read(&file).unwrap()[..6], b"GIF89a");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn the_picture_of_a_model_has_its_four_views() {
    let root = verification::root();
    let model = codegen::model::load(&root.join("models/two_puma6.toml")).unwrap();
    let skeleton = codegen::skeleton::at(&model, &vec![0.0; model.dof()], &[]);
    let out = scratch("picture");
    let file = out.join("two_puma6.png");
    lab::pictures::view::picture(&file, &skeleton, "two_puma6").unwrap();
    assert_eq!(png_size(&file), (1600, 1270));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_reference_that_is_not_a_table_of_numbers_is_refused_with_the_place() {
    let e = simulation::Table::parse("t,z\n0,1\n0.01,abc\n").unwrap_err();
    assert_eq!(e.to_string(), "line 3, field 2: `abc` is not a number");
    let e = simulation::Table::parse("t,z\n0,1,2\n").unwrap_err();
    assert_eq!(e.to_string(), "line 2 has 3 fields, the header 2");
    assert!(simulation::Table::parse("").is_err());
    for (text, message) in [
        (
            "t,z\n0,1\n0.01,nan\n",
            "line 3, field 2: `nan` is not a finite number",
        ),
        (
            "t,z\n0,inf\n0.01,1\n",
            "line 2, field 2: `inf` is not a finite number",
        ),
        (
            "time,z\n0,1\n0.01,1\n",
            "line 1: the header has no column `t` (time)",
        ),
        (
            "t,z,z\n0,1,1\n0.01,1,1\n",
            "line 1: the CSV would have two columns `z`",
        ),
        ("t,z\n", "the reference has 0 rows of numbers"),
        ("t,z\n0,1\n", "the reference has 1 rows of numbers"),
        (
            "t,z\n0,1\n0.02,1\n0.01,1\n",
            "line 4: the time 0.01 does not come after the time before it, 0.02",
        ),
        (
            "t,z\n0,1\n0,1\n",
            "line 3: the time 0 does not come after the time before it, 0",
        ),
    ] {
        let e = simulation::Table::parse(text).unwrap_err().to_string();
        assert!(e.starts_with(message), "{text:?}: {e}");
    }
}

#[test]
fn the_paper_scenario_matches_the_pinocchio_scipy_reference() {
    let ours = run_file("models/two_puma.paper.toml");
    let (header, rows) = reference();
    assert_eq!(ours.rows.len(), rows.len(), "same output times");
    let mut worst_motion: f64 = 0.0;
    let mut worst_torque: f64 = 0.0;
    for (k, name) in header.iter().enumerate().skip(1) {
        let column = ours.column(name).unwrap();
        let reference: Vec<f64> = rows.iter().map(|r| r[k]).collect();
        let t = ours.column("t").unwrap();
        for i in 0..rows.len() {
            assert!((t[i] - rows[i][0]).abs() < 1e-12);
        }
        if name.starts_with("tau_") {
            let scale = reference.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let d = column
                .iter()
                .zip(&reference)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
                / scale;
            worst_torque = worst_torque.max(d);
        } else {
            let d = column
                .iter()
                .zip(&reference)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            println!("{name}: largest deviation {d:e}");
            if ["z", "roll", "pitch"].contains(&name.as_str()) {
                worst_motion = worst_motion.max(d);
            }
        }
    }
    println!(
        "pitch, roll, z: largest deviation {worst_motion:e}; joint torques: largest relative deviation {worst_torque:e}"
    );
    assert!(
        worst_motion < 1e-6,
        "pitch, roll or z deviates by {worst_motion:e}"
    );
    assert!(
        worst_torque < 1e-6,
        "a joint torque deviates by {worst_torque:e} (relative)"
    );
}

#[test]
fn the_initial_state_is_the_static_equilibrium_of_the_reference() {
    let ours = run_file("models/two_puma.paper.toml");
    let (header, rows) = reference();
    for name in ["z", "roll", "pitch"] {
        let k = header.iter().position(|h| h == name).unwrap();
        let i = two_puma::COORDINATES
            .iter()
            .position(|c| *c == name)
            .unwrap();
        assert!(
            (ours.initial[i] - rows[0][k]).abs() < 1e-10,
            "{name}: {} vs {}",
            ours.initial[i],
            rows[0][k]
        );
    }
}

/// Every coordinate free, a flat road, gravity and springs; `damping` on every corner.
fn free_platform(
    damping: f64,
) -> Simulator<TwoPuma, impl FnMut(f64, &State<12>) -> Applied<12>, 12, 4> {
    let params = two_puma::Params {
        front_left_damping: damping,
        front_right_damping: damping,
        rear_left_damping: damping,
        rear_right_damping: damping,
        ..Default::default()
    };
    let road = std::array::from_fn(|_| Road::Flat);
    Simulator::new(
        params,
        std::array::from_fn(|_| None),
        road,
        |_, _: &State<12>| Applied::NONE,
    )
}

/// A lively start: the platform tilted and bouncing, the arms swinging.
fn lively_start() -> State<12> {
    let mut q = [0.0; 12];
    let mut qd = [0.0; 12];
    (q[2], q[4], q[5], q[7], q[10]) = (0.52, 0.02, -0.03, 0.4, -0.3);
    (qd[0], qd[2], qd[3], qd[6], qd[8], qd[11]) = (2.0, 0.1, 0.05, 0.5, -0.8, 0.6);
    State { q, qd }
}

fn total_energy(
    sim: &Simulator<TwoPuma, impl FnMut(f64, &State<12>) -> Applied<12>, 12, 4>,
    t: f64,
    s: &State<12>,
) -> f64 {
    let (t_kin, u, _) = sim.energies(t, s);
    t_kin + u
}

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

#[test]
fn a_run_with_a_zero_interval_is_refused() {
    let mut sim = free_platform(9e3);
    let result = sim.run(
        Integrator::Rk4 { step: 1e-3 },
        0.0,
        lively_start(),
        1.0,
        0.0,
        |_| {},
    );
    assert_eq!(
        result.unwrap_err(),
        generated::runtime::SimError::InvalidRun
    );
}

#[test]
fn scenario_mistakes_are_located_and_hinted() {
    let root = verification::root();
    let text = std::fs::read_to_string(root.join("models/two_puma.paper.toml")).unwrap();
    let cases = [
        (
            text.replace("a2_q3 = {", "a2_q4 = {"),
            "the model has no coordinate `a2_q4`",
            Some("did you mean `a2_q1`?"),
        ),
        (
            text.replace("rear_right = {", "rear_rigth = {"),
            "the model has no corner `rear_rigth`",
            Some("did you mean `rear_right`?"),
        ),
        (
            text.replace("duration = 5.0", "duration = -5.0"),
            "duration must be positive, got -5",
            None,
        ),
        (
            text.replace("kind = \"adaptive\"", "kind = \"euler\""),
            "unknown variant `euler`",
            None,
        ),
        (
            text.replace("tolerance = 1e-10", "tolerance = 1e-300"),
            "the integrator's tolerance 1e-300 is below what f64 arithmetic can deliver",
            None,
        ),
        (
            text.replace("max_step = 0.005", "max_step = 1e-300"),
            "is below the resolution of the time over this run",
            None,
        ),
        (
            text.replace("output_interval = 0.01", "output_interval = 1e-9"),
            "more than a run writes",
            None,
        ),
        (
            text.replace("rates = { x = 2.0 }", "rates = { x = nan }"),
            "`nan` is not a finite number",
            None,
        ),
        (
            text.replace(
                "wavelength = 0.6, speed = 2.0, offset = 1.0 }\nfront_right",
                "wavelength = inf, speed = 2.0, offset = 1.0 }\nfront_right",
            ),
            "`inf` is not a finite number",
            None,
        ),
        (
            format!("{text}\n[parameters]\na1_q1_mass = -80.0\n"),
            "parameter `a1_q1_mass` must be positive, got -80",
            None,
        ),
        (
            format!(
                "{text}\n[[force]]\ncoordinate = \"a1_q1\"\nvalue = 1.0\nstart = 2.0\nend = 1.0\n"
            ),
            "a force's window must end after it starts",
            None,
        ),
        (
            format!("{text}\n[[force]]\nplatform_force = [0.0, 0.0, -500.0, 1.0]\n"),
            "`platform_force` must have 3 components (x, y, z), got 4",
            None,
        ),
        (
            text.replace(
                "model = \"two_puma\"",
                "model = \"two_puma\"\ncontact = \"sticky\"",
            ),
            "unknown contact `sticky`",
            None,
        ),
        (
            format!("{text}\n[stability]\nthreshold = \"low\"\n"),
            "invalid type: string \"low\", expected f64",
            None,
        ),
        (
            format!("{text}\n[stability]\nmeasure = \"tilt\"\nthreshold = 1.0\n"),
            "unknown stability measure `tilt`",
            None,
        ),
        (
            format!("{text}\n[stability]\nthreshold = -100.0\n"),
            "the stability `threshold` must not be negative, got -100",
            None,
        ),
    ];
    for (broken, message, help) in cases {
        let scenario = Scenario::parse(broken, "paper.toml");
        let err = match scenario {
            Err(e) => e,
            Ok(s) => match simulation::run(&s, &root.join("models"), false) {
                Err(e) => e
                    .downcast::<lab::scenario::ScenarioError>()
                    .expect("a scenario error"),
                Ok(_) => panic!("accepted: {message}"),
            },
        };
        let text = err.to_string();
        assert!(
            text.starts_with("paper.toml:") && text.contains(message),
            "{text}"
        );
        let hint = miette::Diagnostic::help(&err).map(|h| h.to_string());
        assert_eq!(hint.as_deref(), help, "{text}");
    }
}

#[test]
fn a_road_table_without_a_header_is_refused() {
    let root = verification::root();
    let dir = root.join("target/scenario-tests");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("no_header.csv"), "0.0,0.0\n1.0,0.05\n").unwrap();
    let text = std::fs::read_to_string(root.join("models/two_puma.paper.toml"))
        .unwrap()
        .replace(
            "rear_right = { kind = \"sinusoid\", amplitude = 0.16, wavelength = 0.6, speed = 2.0, offset = -1.0 }",
            "rear_right = { kind = \"table\", file = \"no_header.csv\" }",
        );
    let scenario = Scenario::parse(text, "paper.toml").unwrap();
    let err = simulation::run(&scenario, &dir, false)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("road table `no_header.csv`: line 1 must be a header such as `t,h`"),
        "{err}"
    );
}

#[test]
fn samples_stop_at_the_duration_and_the_last_one_is_at_its_end() {
    let root = verification::root();
    let text = std::fs::read_to_string(root.join("models/two_puma.paper.toml"))
        .unwrap()
        .replace("duration = 5.0", "duration = 1.0")
        .replace("output_interval = 0.01", "output_interval = 0.6");
    let scenario = Scenario::parse(text, "paper.toml").unwrap();
    let report = simulation::run(&scenario, &root.join("models"), false).unwrap();
    assert_eq!(report.column("t").unwrap(), [0.0, 0.6, 1.0]);
}

#[test]
fn a_long_run_streams_every_sample_and_holds_a_bounded_number() {
    let text = r#"
model = "pendulum"
duration = 1.0
output_interval = 5e-6

[integrator]
kind = "rk4"
step = 5e-6

[initial]
kind = "explicit"
q = { arm_q = 0.3 }
"#;
    let scenario = Scenario::parse(text.to_string(), "long.toml").unwrap();
    let mut csv = Vec::new();
    let report =
        simulation::run_to(&scenario, &verification::root(), false, Some(&mut csv)).unwrap();
    let csv = String::from_utf8(csv).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "t,arm_q,arm_q_rate");
    assert_eq!(lines.len(), 1 + 200_001, "a header and every sample");
    let last = lines[lines.len() - 1];
    assert_eq!(
        last.split(',').next().map(str::parse::<f64>),
        Some(Ok(1.0)),
        "{last}"
    );
    assert_eq!(report.stride, 3);
    assert!(report.rows.len() <= lab::run::KEPT_ROWS);
    // The third sample, 15 µs, as the grid writes it (3.0 * 5e-6 is 1.5000000000000002e-5).
    assert_eq!(report.rows[1][0], 1.5e-5);
}

#[test]
fn a_run_reports_the_tool_positions_and_wheel_loads_and_warns_when_a_wheel_lifts() {
    let report = run_file("models/two_puma.paper.toml");
    for column in [
        "a1_tool_x",
        "a2_tool_z",
        "load_front_left",
        "load_rear_right",
    ] {
        assert!(
            report.columns.iter().any(|c| c == column),
            "{:?}",
            report.columns
        );
    }
    // The paper's road lifts every wheel off in the linear model, and the run says so.
    let lifted: Vec<&String> = report
        .warnings
        .iter()
        .filter(|w| w.contains("reached zero by t = "))
        .collect();
    assert_eq!(lifted.len(), 4, "{:?}", report.warnings);
    assert!(lifted[3].contains("corner `rear_right`"), "{lifted:?}");
    // Where fewer than three wheels push, the stability measures are undefined, and it says so.
    assert!(
        report
            .warnings
            .iter()
            .any(|w| w.contains("no support polygon")),
        "{:?}",
        report.warnings
    );
    let supporting = report.column("supporting").unwrap();
    let force_angle = report.column("force_angle").unwrap();
    for (s, f) in supporting.iter().zip(&force_angle) {
        assert_eq!(*s < 3.0, f.is_nan(), "supporting {s}, force-angle {f}");
    }
}

#[test]
fn on_flat_ground_the_wheels_carry_the_weight_at_the_start_and_stay_down() {
    let root = verification::root();
    let text = std::fs::read_to_string(root.join("models/two_puma.paper.toml")).unwrap();
    let flat: String = text
        .lines()
        .filter(|l| !l.contains("kind = \"sinusoid\", amplitude = 0.") || l.starts_with("a"))
        .collect::<Vec<_>>()
        .join("\n");
    assert!(!flat.contains("front_left = {"), "the road is removed");
    let scenario = Scenario::parse(flat, "flat.toml").unwrap();
    let report = simulation::run(&scenario, &root.join("models"), false).unwrap();
    let start: f64 = ["front_left", "front_right", "rear_left", "rear_right"]
        .iter()
        .map(|c| report.column(&format!("load_{c}")).unwrap()[0])
        .sum();
    let weight = (3000.0 + 2.0 * 180.0) * 9.81;
    assert!(
        (start - weight).abs() < 1e-6 * weight,
        "{start} vs {weight}"
    );
    assert!(report.warnings.is_empty(), "{:?}", report.warnings);
}

/// The paper's application, shortened: two PUMA 560 arms welded through the object while the
/// platform drives over the road, the arms by the computed law at 1 kHz. The constraint is kept
/// to 1e-9 (m and rad) at every sample, the object within 1 mm and 1 mrad of its target, the
/// squeeze within 1 N of its command, the platform on its path. The full run is
/// `cargo xtask sim models/two_puma6.toml models/two_puma6.carry.toml`.
#[test]
fn the_carry_scenario_keeps_the_loop_closed_and_the_object_held() {
    let report = shortened_carry("two_puma6.carry.toml", 0.5, &[]);
    let column = |name: &str| report.column(name).unwrap();
    let worst = |name: &str| column(name).iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(worst("constraint_error_position") < 1e-9);
    assert!(worst("constraint_error_rotation") < 1e-9);
    let squeeze = column("grip_squeeze");
    assert!(
        squeeze.iter().all(|s| (s - 50.0).abs() < 1.0),
        "{squeeze:?}"
    );
    for axis in ["x", "y", "z"] {
        assert!(worst(&format!("object_error_{axis}")) < 1e-3);
    }
    assert!(worst("object_error_angle") < 1e-3);
    assert!(worst("path_error") < 0.01);
    // The wrench of the weld is in the CSV, and the platform drove.
    assert!(report.columns.iter().any(|c| c == "grip_tz"));
    assert!(column("x").last().unwrap() > &0.7);
}

/// The computed law inverts the closed chain exactly: evaluated at every stage of the
/// integrator (no hold), the object starts on its target and stays there to numerical
/// precision, and the constraint carries exactly the commanded squeeze, while the road pitches
/// the platform under it. Any error of the law's model (a wrong Jacobian, bias or platform row)
/// shows as a drift.
#[test]
fn the_computed_carrying_law_inverts_the_closed_chain() {
    let report = shortened_carry(
        "two_puma6.carry.toml",
        0.3,
        &[("rate = 1000.0", "continuous = true")],
    );
    let column = |name: &str| report.column(name).unwrap();
    let worst = |name: &str| column(name).iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for axis in ["x", "y", "z"] {
        assert!(worst(&format!("object_error_{axis}")) < 1e-7, "{axis}");
    }
    assert!(worst("object_error_angle") < 1e-7);
    let squeeze = column("grip_squeeze");
    assert!(
        squeeze.iter().all(|s| (s - 50.0).abs() < 1e-6),
        "{squeeze:?}"
    );
    // The platform did pitch: the target moved, and the object with it.
    assert!(worst("pitch") > 1e-3);
}

/// The impedance law the computed one replaced, run as it was (evaluated at every stage of the
/// integrator): still closed and held, within the centimetres it always had.
#[test]
fn the_impedance_carrying_law_holds_the_object() {
    let report = shortened_carry("two_puma6.carry_impedance.toml", 0.5, &[]);
    let column = |name: &str| report.column(name).unwrap();
    let worst = |name: &str| column(name).iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(worst("constraint_error_position") < 1e-9);
    for axis in ["x", "y", "z"] {
        assert!(worst(&format!("object_error_{axis}")) < 0.03);
    }
    let squeeze = column("grip_squeeze");
    let settled = &squeeze[squeeze.len() / 2..];
    assert!(
        settled.iter().all(|s| (s - 50.0).abs() < 10.0),
        "{settled:?}"
    );
}

/// A closed loop with a prescribed coordinate: the carrying run without its controller, arm 1's
/// shoulder swinging on a sinusoid. The coordinate is on its trajectory at every sample, the
/// loop stays closed (the other joints move with it), and the CSV has the force the shoulder
/// needs.
#[test]
fn a_closed_loop_takes_prescribed_coordinates() {
    let root = verification::root();
    let text = std::fs::read_to_string(root.join("models/two_puma6.carry.toml")).unwrap();
    let at = text.find("[controller]").unwrap();
    let text = format!(
        "{}[prescribed]\na1_q1 = {{ kind = \"sinusoid\", offset = 0.050439332990693, amplitude = 0.05, frequency = 6.0 }}\n",
        &text[..at]
    )
    .replace("duration = 12.5", "duration = 0.3");
    let scenario = Scenario::parse(text, "carry.toml (prescribed)").unwrap();
    let report =
        simulation::run(&scenario, &root.join("models"), false).unwrap_or_else(|e| panic!("{e:#}"));
    let column = |name: &str| report.column(name).unwrap();
    let worst = |name: &str| column(name).iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(worst("constraint_error_position") < 1e-9);
    assert!(worst("constraint_error_rotation") < 1e-9);
    for (t, q) in column("t").iter().zip(column("a1_q1")) {
        let expected = 0.050439332990693 + 0.05 * (6.0 * t).sin();
        assert!(
            (q - expected).abs() < 1e-12,
            "t = {t}: {q} against {expected}"
        );
    }
    // The loop moved: arm 2's shoulder followed arm 1's through the object.
    let a2 = column("a2_q1");
    assert!(a2.iter().fold(0.0f64, |m, x| m.max((x - a2[0]).abs())) > 1e-3);
    assert!(column("tau_a1_q1").iter().all(|x| x.is_finite()));
}

/// The static equilibrium of a closed loop balances the arms too: the carrying run without its
/// controller, its road or its initial speed starts at rest, its arms held by the torques the
/// equilibrium found (against gravity and through the object), and nothing moves for a second.
/// Without those torques the arms fall at once.
#[test]
fn a_closed_loop_at_static_equilibrium_stays_at_rest() {
    let root = verification::root();
    let text = std::fs::read_to_string(root.join("models/two_puma6.carry.toml")).unwrap();
    let (road, constraint) = (
        text.find("# Table 1's road").unwrap(),
        text.find("[[constraint]]").unwrap(),
    );
    let controller = text.find("[controller]").unwrap();
    let text = format!("{}{}", &text[..road], &text[constraint..controller])
        .replace("duration = 12.5", "duration = 1.0")
        .replace("rates = { x = 1.5 }", "");
    let scenario = Scenario::parse(text, "carry.toml (at rest)").unwrap();
    let report =
        simulation::run(&scenario, &root.join("models"), false).unwrap_or_else(|e| panic!("{e:#}"));
    let coordinates = [
        "x", "y", "z", "roll", "pitch", "yaw", "a1_q1", "a1_q2", "a1_q3", "a1_q4", "a1_q5",
        "a1_q6", "a2_q1", "a2_q2", "a2_q3", "a2_q4", "a2_q5", "a2_q6",
    ];
    for name in coordinates {
        let rate = report.column(&format!("{name}_rate")).unwrap();
        let position = report.column(name).unwrap();
        let fastest = rate.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let drift = position
            .iter()
            .fold(0.0f64, |m, x| m.max((x - position[0]).abs()));
        assert!(
            fastest < 1e-9 && drift < 1e-10,
            "{name}: rate up to {fastest:e}, drift {drift:e}"
        );
    }
    // The object hangs between the hands: the weld carries its weight, no squeeze asked for.
    let lift = report.column("grip_fz").unwrap();
    assert!(lift.iter().all(|f| f.abs() > 1.0), "{lift:?}");
}

/// A carrying scenario of models/ cut to `duration` seconds, with `changes` made to its text.
fn shortened_carry(file: &str, duration: f64, changes: &[(&str, &str)]) -> Report {
    let root = verification::root();
    let mut text = std::fs::read_to_string(root.join("models").join(file)).unwrap();
    text = text.replace("duration = 12.5", &format!("duration = {duration}"));
    for (from, to) in changes {
        assert!(text.contains(from), "{file} has no `{from}`");
        text = text.replace(from, to);
    }
    let scenario = Scenario::parse(text, &format!("{file} (shortened)")).unwrap();
    simulation::run(&scenario, &root.join("models"), false).unwrap()
}

#[test]
fn constraint_mistakes_are_located() {
    let root = verification::root();
    let text = std::fs::read_to_string(root.join("models/two_puma6.carry.toml")).unwrap();
    let cases = [
        (
            text.replace("b = \"a2_tool\"", "b = \"a2_tol\""),
            "the model has no frame `a2_tol`; it has a1_tool, a2_tool, deck",
        ),
        (
            text.replace("kind = \"weld\"", "kind = \"hinge\""),
            "unknown constraint kind `hinge`, expected `weld` or `point`",
        ),
        (
            text.replace("b = \"a2_tool\"", "b = \"a1_tool\""),
            "a constraint joins two different frames",
        ),
        (
            {
                let start = text.find("[[constraint]]").unwrap();
                let end = text.find("[controller]").unwrap();
                format!("{}{}", &text[..start], &text[end..])
            },
            "the `carry` controller needs the [[constraint]]",
        ),
    ];
    for (broken, message) in cases {
        let scenario = Scenario::parse(broken, "carry.toml").unwrap();
        let err = simulation::run(&scenario, &root.join("models"), false)
            .expect_err(message)
            .downcast::<lab::scenario::ScenarioError>()
            .expect("a scenario error");
        let text = err.to_string();
        assert!(
            text.starts_with("carry.toml:") && text.contains(message),
            "{text}"
        );
    }
}

/// A short scenario of `model` with `extra` tables, explicit start at rest.
fn short_scenario(model: &str, integrator: &str, extra: &str) -> String {
    format!(
        "model = \"{model}\"\nduration = 10.0\noutput_interval = 0.01\n\n[integrator]\n{integrator}\n\n[initial]\nkind = \"explicit\"\n{extra}"
    )
}

fn scenario_error(text: String, path: &str) -> String {
    let root = verification::root();
    match Scenario::parse(text, path) {
        Err(e) => e.to_string(),
        Ok(s) => match simulation::run(&s, &root.join("models"), false) {
            Err(e) => format!("{e:#}"),
            Ok(_) => "accepted".to_string(),
        },
    }
}

#[test]
fn overrides_obey_the_rules_of_the_model_file() {
    let rk4 = "kind = \"rk4\"\nstep = 0.001";
    for (parameters, message) in [
        (
            "arm_q_friction = -1.0",
            "parameter `arm_q_friction` must not be negative, got -1",
        ),
        (
            "arm_q_armature = -0.5",
            "parameter `arm_q_armature` must not be negative, got -0.5",
        ),
        ("arm_q_mass = 1e300", "`1e300` is out of range"),
    ] {
        let text = short_scenario(
            "geared_pendulum",
            rk4,
            &format!("\n[parameters]\n{parameters}\n"),
        );
        let e = scenario_error(text, "pendulum.toml");
        assert!(
            e.starts_with("pendulum.toml:13:") && e.contains(message),
            "{e}"
        );
    }
    // An off-diagonal entry is any number alone, but with the diagonal it keeps it must leave
    // the inertia positive semi-definite.
    let text = short_scenario(
        "plain_names",
        rk4,
        "\n[parameters]\nplatform_inertia_xy = 5000.0\n",
    );
    let e = scenario_error(text, "plain.toml");
    assert!(
        e.starts_with("plain.toml:13:")
            && e.contains("with `platform_inertia_xy` = 5000, `platform_inertia`: the inertia matrix is not positive semi-definite"),
        "{e}"
    );
}

#[test]
fn a_run_too_stiff_to_finish_stops_early_and_names_the_likely_cause() {
    // A Coulomb friction of 1e9 N m over the model's friction_smoothing: a slope no explicit
    // integrator follows at a useful step. The run stops at its first check of progress.
    let adaptive = "kind = \"adaptive\"\ntolerance = 1e-9\nmax_step = 0.01";
    let text = short_scenario(
        "geared_pendulum",
        adaptive,
        "q = { arm_q = 0.5 }\n\n[parameters]\narm_q_friction = 1e9\n",
    );
    let e = scenario_error(text, "stiff.toml");
    assert!(
        e.contains("step attempts, more than it allows") && e.contains("friction_smoothing"),
        "{e}"
    );
}

#[test]
fn constraints_that_hold_nothing_new_are_refused_with_their_place() {
    let root = verification::root();
    let text = std::fs::read_to_string(root.join("models/two_puma6.carry.toml"))
        .unwrap()
        .replace("duration = 12.5", "duration = 0.05");
    let second = |kind: &str, a: &str, b: &str, extra: &str| {
        let at = text.find("[controller]").unwrap();
        format!(
            "{}[[constraint]]\nname = \"second\"\nkind = \"{kind}\"\na = \"{a}\"\nb = \"{b}\"\n{extra}\n{}",
            &text[..at],
            &text[at..]
        )
    };
    let cases = [
        (
            second("point", "a2_tool", "a1_tool", ""),
            "carry.toml:40:8: constraint `second` joins the frames that constraint `grip` (carry.toml:33:8) joins already",
        ),
        (
            second(
                "point",
                "deck",
                "a1_tool",
                "stabilization = { frequency = 5.0, damping_ratio = 1.0 }",
            ),
            "constraint `second` asks for another stabilization than constraint `grip` (carry.toml:33:8)",
        ),
        (
            text.replace(
                "stabilization = { frequency = 20.0,",
                "stabilization = { frequency = 1e200,",
            ),
            "`1e200` is out of range",
        ),
        (
            text.replace(
                "stabilization = { frequency = 20.0,",
                "stabilization = { frequency = 1e6,",
            ),
            "must be at most 1e4 rad/s",
        ),
    ];
    for (broken, message) in cases {
        let e = scenario_error(broken, "carry.toml");
        assert!(e.contains(message), "{e}");
    }
    // Three constraints each of which holds, but whose rows together hold one thing twice:
    // a1's hand welded to the platform and a2's hand pinned to it make a2's hand pinned to a1's.
    let mut redundant = text.clone();
    let at = redundant.find("[controller]").unwrap();
    redundant.truncate(at);
    let start = redundant.find("[[constraint]]").unwrap();
    redundant.truncate(start);
    redundant.push_str(
        "[[constraint]]\nname = \"weld_1\"\nkind = \"weld\"\na = \"deck\"\nb = \"a1_tool\"\n\n[[constraint]]\nname = \"pin_2\"\nkind = \"point\"\na = \"deck\"\nb = \"a2_tool\"\n\n[[constraint]]\nname = \"pin_12\"\nkind = \"point\"\na = \"a1_tool\"\nb = \"a2_tool\"\n",
    );
    let e = scenario_error(redundant, "carry.toml");
    assert!(
        e.contains("constraints `weld_1` (carry.toml:") && e.contains("hold the same motion twice"),
        "{e}"
    );
}

#[test]
fn two_frames_of_one_body_make_no_constraint() {
    let root = verification::root();
    let model_text = std::fs::read_to_string(root.join("models/two_puma6.toml")).unwrap()
        + "\n[[frame]]\nname = \"bumper\"\nbody = \"platform\"\nposition = [1.0, 0.0, 0.0]\n";
    let model =
        codegen::model::parse_in(&model_text, "two_puma6.toml", &root.join("models")).unwrap();
    let text = std::fs::read_to_string(root.join("models/two_puma6.carry.toml"))
        .unwrap()
        .replace(
            "a = \"a1_tool\"\nb = \"a2_tool\"",
            "a = \"deck\"\nb = \"bumper\"",
        );
    let scenario = Scenario::parse(text, "carry.toml").unwrap();
    let e = scenario.check_against(&model).unwrap_err().to_string();
    assert!(
        e.starts_with("carry.toml:33:8: constraint `grip` joins frames `deck` and `bumper`, which are both fixed to the platform"),
        "{e}"
    );
}

#[test]
fn initial_rates_that_break_a_constraint_are_changed_with_a_warning() {
    let root = verification::root();
    let text = std::fs::read_to_string(root.join("models/two_puma6.carry.toml"))
        .unwrap()
        .replace("duration = 12.5", "duration = 0.02")
        .replace("rates = { x = 1.5 }", "rates = { x = 1.5, a1_q1 = 0.3 }");
    let scenario = Scenario::parse(text, "carry.toml").unwrap();
    let report = simulation::run(&scenario, &root.join("models"), false).unwrap();
    let warning = report
        .warnings
        .iter()
        .find(|w| w.contains("the initial rates violate the constraints (grip)"))
        .unwrap_or_else(|| panic!("{:?}", report.warnings));
    // The nearest rates in the metric of H: every coordinate may change, a1's waist among them.
    assert!(warning.contains("a1_q1 0.3 -> "), "{warning}");
}

#[test]
fn csv_columns_are_named_once() {
    let columns = |names: &[&str]| names.iter().map(|n| n.to_string()).collect::<Vec<_>>();
    assert!(lab::run::unique_columns(&columns(&["t", "x", "x_rate", "tau_t0"])).is_ok());
    let e = lab::run::unique_columns(&columns(&["t", "tau_t0", "t0", "tau_t0"]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("two columns `tau_t0` (columns 2 and 4)"), "{e}");
}

/// The whole robots (trees) on the paper's scenario, shortened and on flat ground: at the start
/// the wheels carry the weight of the whole tree, Pinocchio's total mass of the same URDF parse
/// (tests/golden), and the run goes through with its prescribed joints on their trajectories.
#[test]
fn the_trees_stand_on_their_wheels_and_run_the_paper_scenario() {
    let root = verification::root();
    for model in ["torso_tree", "tiago_dual_platform", "pr2_platform"] {
        let path = format!("models/{model}.road.toml");
        let text = std::fs::read_to_string(root.join(&path)).unwrap();
        let flat: String = text
            .replace("duration = 5.0", "duration = 0.2")
            .lines()
            .filter(|l| !(l.starts_with("front_") || l.starts_with("rear_")))
            .collect::<Vec<_>>()
            .join("\n");
        let scenario = Scenario::parse(flat, &path).unwrap_or_else(|e| panic!("{e}"));
        let report = simulation::run(&scenario, &root.join("models"), false)
            .unwrap_or_else(|e| panic!("{path}: {e:#}"));
        let start: f64 = ["front_left", "front_right", "rear_left", "rear_right"]
            .iter()
            .map(|c| report.column(&format!("load_{c}")).unwrap()[0])
            .sum();
        let mass = verification::golden(model).states[0]
            .task_space
            .as_ref()
            .unwrap()
            .total_mass;
        let weight = mass * 9.81;
        assert!(
            (start - weight).abs() < 1e-6 * weight,
            "{model}: the wheels carry {start} N, the robot weighs {weight} N"
        );
        let time = report.column("t").unwrap();
        assert!((time[time.len() - 1] - 0.2).abs() < 1e-12, "{model}");
    }
}

/// The paper's scenario with unilateral wheels against tests/reference/simulate_unilateral.py
/// (Pinocchio's rigid-body terms, scipy's DOP853 with its own event location): the platform's
/// coordinates at every sample to 1e-8 and every lift-off and landing, in the same order, at the
/// same time to 1e-8 s.
#[test]
fn the_unilateral_paper_scenario_matches_the_pinocchio_scipy_reference() {
    let ours = run_file("models/two_puma.unilateral.toml");
    let root = verification::root();
    let table =
        simulation::Table::load(&root.join("tests/golden/two_puma_unilateral.csv")).unwrap();
    assert_eq!(ours.rows.len(), table.rows.len(), "same output times");
    let mut worst: f64 = 0.0;
    for name in &table.columns[1..] {
        let column = ours.column(name).unwrap();
        let reference = table.column(name).unwrap();
        let d = column
            .iter()
            .zip(&reference)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        println!("{name}: largest deviation {d:e}");
        worst = worst.max(d);
    }
    assert!(worst < 1e-8, "a platform coordinate deviates by {worst:e}");
    let text =
        std::fs::read_to_string(root.join("tests/golden/two_puma_unilateral_events.csv")).unwrap();
    let expected: Vec<(f64, String, String)> = text
        .lines()
        .skip(1)
        .map(|line| {
            let fields: Vec<&str> = line.split(',').collect();
            (
                fields[0].parse().unwrap(),
                fields[1].to_string(),
                fields[2].to_string(),
            )
        })
        .collect();
    assert_eq!(
        ours.events.len(),
        expected.len(),
        "as many lift-offs and landings"
    );
    let mut worst_time: f64 = 0.0;
    for (event, (t, corner, change)) in ours.events.iter().zip(&expected) {
        assert_eq!(two_puma::CORNER_NAMES[event.corner], corner, "at t = {t}");
        let ours_change = match event.change {
            generated::runtime::ContactChange::LiftOff => "lift_off",
            generated::runtime::ContactChange::TouchDown => "touch_down",
        };
        assert_eq!(ours_change, change, "at t = {t}");
        worst_time = worst_time.max((event.t - t).abs());
    }
    println!(
        "{} events, largest time difference {worst_time:e} s",
        expected.len()
    );
    assert!(worst_time < 1e-8, "an event is {worst_time:e} s off");
}

/// A measure asked of a model without a support polygon, and unilateral wheels in a run with
/// constraints (which has no event location yet), are refused at their line.
#[test]
fn stability_and_contact_mistakes_are_located() {
    let root = verification::root();
    let pendulum = "model = \"pendulum\"\nduration = 1.0\noutput_interval = 0.01\n\n[integrator]\nkind = \"rk4\"\nstep = 0.001\n\n[initial]\nkind = \"explicit\"\n\n[stability]\nthreshold = 1.0\n";
    let carry = std::fs::read_to_string(root.join("models/two_puma6.carry.toml"))
        .unwrap()
        .replace(
            "model = \"two_puma6\"",
            "model = \"two_puma6\"\ncontact = \"unilateral\"",
        );
    for (text, message, line) in [
        (
            pendulum.to_string(),
            "the model has 0 suspension corners: with fewer than three there is no support polygon",
            12,
        ),
        (
            carry,
            "unilateral corners in a run with constraints (`grip`",
            11,
        ),
    ] {
        let scenario = Scenario::parse(text, "case.toml").unwrap();
        let err = simulation::run(&scenario, &root.join("models"), false)
            .unwrap_err()
            .downcast::<lab::scenario::ScenarioError>()
            .expect("a scenario error");
        let shown = err.to_string();
        assert!(shown.contains(message), "{shown}");
        assert!(shown.starts_with(&format!("case.toml:{line}:")), "{shown}");
    }
}

/// The tip scenario tips: the two inner wheels leave the road in the turn, the margin falls to
/// zero as the second one goes (the supports' centre of pressure reaches the outer edge), and
/// the run stops once the platform has tilted past the limit. Its supervised twin does the
/// same task with every wheel on the road throughout and the swing completed.
#[test]
fn the_tip_scenario_tips_and_its_supervised_twin_keeps_every_wheel_down() {
    use generated::runtime::ContactChange;
    let tip = run_file("models/two_puma.tip.toml");
    let lifted: Vec<usize> = tip
        .events
        .iter()
        .filter(|e| e.change == ContactChange::LiftOff)
        .map(|e| e.corner)
        .collect();
    // front_left (0) and rear_left (2): the inside of a left turn.
    assert!(
        lifted.contains(&0) && lifted.contains(&2),
        "{:?}",
        tip.events
    );
    assert!(
        tip.notes.iter().any(|n| n.contains("tipped over")),
        "{:?}",
        tip.notes
    );
    let t = tip.column("t").unwrap();
    assert!(*t.last().unwrap() < 4.0, "the run stops once tipped");
    // Just before the second wheel leaves, the margin is close to zero.
    let second = tip
        .events
        .iter()
        .filter(|e| e.change == ContactChange::LiftOff)
        .nth(1)
        .unwrap()
        .t;
    let margin = tip.column("force_angle").unwrap();
    let before = t.iter().zip(&margin).rfind(|(t, _)| **t < second).unwrap();
    let weight = 1010.0 * 9.81;
    assert!(
        before.1.abs() < 0.05 * weight,
        "margin {} N rad at t = {}",
        before.1,
        before.0
    );

    let aware = run_file("models/two_puma.tip_aware.toml");
    assert!(aware.events.is_empty(), "{:?}", aware.events);
    assert!(aware.warnings.is_empty(), "{:?}", aware.warnings);
    let loads: Vec<Vec<f64>> = ["front_left", "front_right", "rear_left", "rear_right"]
        .iter()
        .map(|c| aware.column(&format!("load_{c}")).unwrap())
        .collect();
    assert!(loads.iter().flatten().all(|&l| l > 0.0));
    let swing = aware.column("a1_q1").unwrap();
    let end = *swing.last().unwrap();
    assert!(
        (end - (-75f64).to_radians()).abs() < 0.02,
        "the swing ends at {end} rad"
    );
}

/// The `turn` and `carry` controllers' settings that the run cannot take, found before it:
/// a heading that is not the platform's angle about the vertical, a swing of a platform
/// coordinate or of one coordinate twice, a turn on a model without a platform, a path too long
/// to tabulate, a controller rate whose ticks would outnumber what a run takes.
#[test]
fn controller_mistakes_are_located_before_the_run() {
    let root = verification::root();
    let tip = std::fs::read_to_string(root.join("models/two_puma.tip.toml")).unwrap();
    let two_puma = codegen::model::load(&root.join("models/two_puma.toml")).unwrap();
    let checked = |text: String, model: &codegen::Model| -> String {
        let scenario = match Scenario::parse(text, "case.toml") {
            Ok(s) => s,
            Err(e) => return e.to_string(),
        };
        if let Err(e) = scenario.check_against(model) {
            return e.to_string();
        }
        match simulation::run(&scenario, &root.join("models"), false) {
            Ok(_) => "accepted".to_string(),
            Err(e) => format!("{e:#}"),
        }
    };
    for (from, to, message) in [
        (
            "heading = \"yaw\"",
            "heading = \"a1_q1\"",
            "the turn's `heading = \"a1_q1\"` is not one of the platform's angles: the heading is the platform's angle about the vertical, `yaw`",
        ),
        (
            "heading = \"yaw\"",
            "heading = \"roll\"",
            "the turn's `heading = \"roll\"` is the platform's angle about x",
        ),
        (
            "coordinates = [\"a1_q1\"], to = [-1.3089969389957472]",
            "coordinates = [\"a1_q1\", \"a1_q1\"], to = [-1.3, 0.2]",
            "the swing's `coordinates` name `a1_q1` twice",
        ),
        (
            "coordinates = [\"a1_q1\"]",
            "coordinates = [\"yaw\"]",
            "the swing's `coordinates` name `yaw`, a platform coordinate",
        ),
        (
            "straight = 2.0 ",
            "straight = 1e7 ",
            "is 1.000e7 m to the end of the arc, longer than the 1000 m a turn takes",
        ),
    ] {
        assert!(tip.contains(from), "{from}");
        let shown = checked(tip.replace(from, to), &two_puma);
        assert!(shown.contains(message), "{to}: {shown}");
        assert!(shown.starts_with("case.toml:58:1:"), "{to}: {shown}");
    }
    // A turn on arms that stand on the ground.
    let pendulum = codegen::model::load(&root.join("models/double_pendulum.toml")).unwrap();
    let fixed = tip.replace("model = \"two_puma\"", "model = \"double_pendulum\"");
    let shown = checked(fixed, &pendulum);
    assert!(
        shown.contains("the `turn` controller drives a platform along a path, and model `double_pendulum` has none"),
        "{shown}"
    );
    // The carrying controller at a billion ticks a second.
    let carry = std::fs::read_to_string(root.join("models/two_puma6.carry.toml")).unwrap();
    let model = codegen::model::load(&root.join("models/two_puma6.toml")).unwrap();
    let fast = carry.replace("rate = 1000.0 ", "rate = 1e9 ");
    assert_ne!(fast, carry);
    let shown = checked(fast, &model);
    assert!(
        shown.contains("the controller's `rate` of 1000000000 Hz over")
            && shown.contains("ticks, more than a run takes (1e7)"),
        "{shown}"
    );
}

/// Corners the model file makes unilateral cannot run in a constrained run (no event location
/// there yet): refused as the scenario's own `contact = "unilateral"` is, at the first
/// constraint, and `contact = "linear"` in the scenario runs them as the paper's.
#[test]
fn unilateral_corners_of_the_model_file_are_refused_in_a_constrained_run() {
    use generated::models::two_puma6::{self, TwoPuma6};
    use generated::{Contact, Dynamics, Kinematics, Parameters};
    let root = verification::root();
    let carry = std::fs::read_to_string(root.join("models/two_puma6.carry.toml")).unwrap();
    let resolve = |text: String, contact: [Contact; 4]| {
        let scenario = Scenario::parse(text, "case.toml").unwrap();
        scenario
            .resolve(
                &TwoPuma6::COORDINATES,
                &TwoPuma6::CORNER_NAMES,
                &contact,
                two_puma6::Params::NAMES,
                &|name| two_puma6::Params::default().get(name),
                &TwoPuma6::FRAME_NAMES,
                &root.join("models"),
            )
            .map(|_| ())
    };
    let linear = [Contact::Linear; 4];
    let mut two_unilateral = linear;
    two_unilateral[1] = Contact::Unilateral;
    two_unilateral[3] = Contact::Unilateral;
    assert!(resolve(carry.clone(), linear).is_ok());
    let shown = resolve(carry.clone(), two_unilateral)
        .unwrap_err()
        .to_string();
    let constraint_line = carry
        .lines()
        .position(|l| l.starts_with("name = \"grip\""))
        .unwrap()
        + 1;
    assert!(
        shown.starts_with(&format!("case.toml:{constraint_line}:")),
        "{shown}"
    );
    assert!(
        shown.contains("the model file makes corners `front_right`, `rear_right` unilateral"),
        "{shown}"
    );
    let overridden = carry.replace(
        "model = \"two_puma6\"",
        "model = \"two_puma6\"\ncontact = \"linear\"",
    );
    assert!(resolve(overridden, two_unilateral).is_ok());
}

/// `cargo xtask sim SCENARIO`: the scenario names its model, read from beside it; a model file
/// alone is named as such, with the scenarios there are.
#[test]
fn a_scenario_alone_finds_its_model_and_a_model_alone_is_named() {
    let root = verification::root();
    let scenario = root.join("models/two_puma.unilateral.toml");
    assert_eq!(
        lab::scenario::files::model_beside(&scenario, "two_puma").unwrap(),
        root.join("models/two_puma.toml")
    );
    let elsewhere = scratch("scenario-alone").join("two_puma.unilateral.toml");
    let e = lab::scenario::files::model_beside(&elsewhere, "two_puma").unwrap_err();
    assert!(
        e.contains("its folder has no two_puma.toml: give the model file first"),
        "{e}"
    );
    let model = root.join("models/two_puma.toml");
    let text = std::fs::read_to_string(&model).unwrap();
    let e = lab::scenario::files::model_file_given_alone(&model, &text).unwrap();
    assert!(
        e.contains("is the model file of `two_puma`, not a scenario"),
        "{e}"
    );
    assert!(e.contains("models/two_puma.unilateral.toml"), "{e}");
    assert!(!e.contains("models/two_puma.toml,"), "{e}");
    let scenario_text = std::fs::read_to_string(&scenario).unwrap();
    assert_eq!(
        lab::scenario::files::model_file_given_alone(&scenario, &scenario_text),
        None
    );
}

/// Sample times are written as the grid is: `0.35`, not `0.35000000000000003`.
#[test]
fn sample_times_are_on_the_output_grid() {
    let report = run_file("models/two_puma.unilateral.toml");
    let t = report.column("t").unwrap();
    for (k, t) in t.iter().enumerate() {
        assert_eq!(t.to_string(), format!("{}", k as f64 / 100.0), "sample {k}");
    }
    for line in report.warnings.iter().chain(&report.notes) {
        assert!(!line.contains("0000000"), "{line}");
    }
}
