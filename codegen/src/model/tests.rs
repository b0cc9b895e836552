//! Unit tests of the model file's validation.

use super::*;

const PENDULUM: &str = r#"
name = "pendulum"
gravity = [0.0, 0.0, -9.81]

[[arm]]
name = "arm"
mount = [0.0, 0.0, 0.0]

[[arm.joint]]
name = "q"
kind = "revolute"
axis = [0.0, 1.0, 0.0]
origin = [0.0, 0.0, 0.0]
link = { mass = 2.0, com = [0.5, 0.0, 0.0], inertia = [[0.0, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.1]] }
"#;

fn error_of(text: &str) -> String {
    parse(text, "m.toml").unwrap_err().to_string()
}

#[test]
fn a_valid_model_parses() {
    let m = parse(PENDULUM, "m.toml").unwrap();
    assert_eq!(m.coordinate_names(), ["arm_q"]);
    assert!(m.platform.is_none());
    assert_eq!(m.arms[0].joints[0].kind, JointKind::Revolute);
}

#[test]
fn a_negative_mass_is_located() {
    let text = PENDULUM.replace("mass = 2.0", "mass = -2.0");
    let e = error_of(&text);
    assert!(e.starts_with("m.toml:14:17:"), "{e}");
    assert!(e.contains("link mass must not be negative"), "{e}");
}

#[test]
fn an_unknown_key_is_an_error() {
    let text = PENDULUM.replace("kind = \"revolute\"", "kind = \"revolute\"\ndampng = 1.0");
    let e = error_of(&text);
    assert!(e.starts_with("m.toml:12:1:"), "{e}");
    assert!(e.contains("unknown field `dampng`"), "{e}");
}

#[test]
fn a_bad_joint_kind_is_named() {
    let e = error_of(&PENDULUM.replace("\"revolute\"", "\"spherical\""));
    assert!(
        e.contains("m.toml:11:8: unknown joint kind `spherical`"),
        "{e}"
    );
}

#[test]
fn infinity_is_rejected() {
    let e = error_of(&PENDULUM.replace("-9.81", "-inf"));
    assert!(
        e.contains("m.toml:3:11: every component of the gravity"),
        "{e}"
    );
}

#[test]
fn a_huge_axis_keeps_its_direction() {
    for scale in [1e200, 1e-3, 1.0] {
        let (unit, _) = unit_vector([scale, scale, 0.0]).unwrap();
        let half = std::f64::consts::FRAC_1_SQRT_2;
        assert!(
            (unit[0] - half).abs() < 1e-15 && (unit[1] - half).abs() < 1e-15,
            "{unit:?}"
        );
    }
    assert!(unit_vector([0.0; 3]).is_none());
    let m = parse(
        &PENDULUM.replace("axis = [0.0, 1.0, 0.0]", "axis = [0.0, 1e11, 1e11]"),
        "m.toml",
    )
    .unwrap();
    assert!((m.arms[0].joints[0].axis[1] - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-15);
    // Beyond the range of every model value, an axis is refused like any other number.
    let e = error_of(&PENDULUM.replace("axis = [0.0, 1.0, 0.0]", "axis = [0.0, 1e200, 1e200]"));
    assert!(e.contains("`1e200` is out of range"), "{e}");
}

#[test]
fn vendor_joint_names_become_snake_case() {
    for (vendor, ours) in [
        ("FR_hip_joint", "fr_hip_joint"),
        ("J1", "j1"),
        ("jointGripper", "joint_gripper"),
        ("HTTPServer", "http_server"),
        ("leftArm2Joint", "left_arm2_joint"),
        ("RH_KFE", "rh_kfe"),
        ("joint_8.0", "joint_8_0"),
        ("a__b_", "a_b"),
        ("2nd", "j2nd"),
        ("fn", "fn_joint"),
        ("__", "joint"),
    ] {
        let name = snake_case_of(vendor);
        assert_eq!(name, ours);
        assert!(is_snake_case(&name), "{name}");
    }
}

#[test]
fn an_asymmetric_inertia_is_rejected() {
    let e = error_of(&PENDULUM.replace(
        "[0.0, 0.1, 0.0], [0.0, 0.0, 0.1]",
        "[0.0, 0.1, 0.3], [0.0, 0.0, 0.1]",
    ));
    assert!(e.contains("must be symmetric"), "{e}");
}

#[test]
fn every_euler_order_has_default_coordinate_names_that_do_not_collide() {
    let axes = ['x', 'y', 'z'];
    for a in axes {
        for b in axes.into_iter().filter(|&b| b != a) {
            for c in axes.into_iter().filter(|&c| c != b) {
                let order = format!("{a}{b}{c}");
                let text = format!(
                    "name = \"free\"\ngravity = [0.0, 0.0, -9.81]\n\n[platform]\nmass = 10.0\ninertia = [[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 3.0]]\neuler_order = \"{order}\"\n"
                );
                let model = parse(&text, "free.toml").unwrap_or_else(|e| panic!("{order}: {e}"));
                let names = model.coordinate_names();
                let expected: [&str; 3] = if a == c {
                    ["precession", "nutation", "spin"]
                } else {
                    [a, b, c].map(|axis| match axis {
                        'x' => "roll",
                        'y' => "pitch",
                        _ => "yaw",
                    })
                };
                assert_eq!(names[3..], expected, "{order}");
            }
        }
    }
}
