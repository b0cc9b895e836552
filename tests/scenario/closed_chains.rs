//! Closed chains: carrying an object with two arms, prescribed coordinates, equilibrium.

use super::*;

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
