//! What a run writes: its samples, its streamed output, its reports and warnings.

use super::*;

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

#[test]
fn a_controller_with_a_rate_ticks_on_its_clock_and_its_forces_hold_between_ticks() {
    use std::cell::Cell;
    use std::ops::ControlFlow;

    // Ticks every 0.03 s, samples every 0.05 s: they meet at 0.15 s, 0.3 s and 0.45 s.
    let (period, interval, duration) = (0.03, 0.05, 0.5);
    let last_tick = Cell::new(f64::NAN);
    let outside = Cell::new(0usize);
    let mut sim = Simulator::<TwoPuma, _, 12, 4>::new(
        two_puma::Params::default(),
        std::array::from_fn(|_| None),
        std::array::from_fn(|_| Road::Flat),
        |t: f64, _: &State<12>| {
            // Every evaluation lies between the last tick and the next one.
            let since = t - last_tick.get();
            if !(since >= -1e-12 && since <= period + 1e-12) {
                outside.set(outside.get() + 1);
            }
            Applied::NONE
        },
    );
    let mut ticks = Vec::new();
    let mut seen_at_samples = Vec::new();
    let clock = generated::runtime::Ticks {
        period,
        on_tick: |t: f64, _: &State<12>| {
            last_tick.set(t);
            ticks.push(t);
        },
    };
    sim.run_with_ticks(
        Integrator::Adaptive {
            tolerance: 1e-8,
            max_step: 0.01,
        },
        0.0,
        lively_start(),
        duration,
        interval,
        clock,
        |sample| {
            seen_at_samples.push((sample.t, last_tick.get()));
            ControlFlow::Continue(())
        },
        |_| {},
    )
    .unwrap();
    assert_eq!(
        outside.get(),
        0,
        "evaluations outside their tick's interval"
    );
    let expected: Vec<f64> = (0..=16).map(|k| k as f64 * period).collect();
    assert_eq!(ticks.len(), expected.len(), "{ticks:?}");
    for (tick, want) in ticks.iter().zip(&expected) {
        assert!((tick - want).abs() < 1e-12, "{ticks:?}");
    }
    // A tick at a sample's time comes before the sample.
    for (t, tick) in seen_at_samples {
        assert!(tick <= t + 1e-12 && t - tick < period - 1e-9, "{t} {tick}");
    }
}
