//! The paper's scenario and its variants against the Pinocchio + SciPy references.

use super::*;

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
