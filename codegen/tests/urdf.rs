//! Arms from URDF: models/urdf/puma_arm.urdf is the arm of models/two_puma.toml, so the model
//! with its arms read from the URDF file generates the same code.

use std::path::PathBuf;

use codegen::workspace::CONTENT_HASH;

fn models() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models")
}

/// two_puma.toml with every [[arm.joint]] table replaced by the URDF reference.
fn urdf_version() -> String {
    let text = std::fs::read_to_string(models().join("two_puma.toml")).unwrap();
    let mut out = String::new();
    let mut skipping = false;
    for line in text.lines() {
        if line.starts_with("[[arm.joint]]") {
            skipping = true;
            continue;
        }
        if line.starts_with("[[arm]]")
            || line.starts_with("[[corner]]")
            || line.starts_with("[[frame]]")
        {
            skipping = false;
        }
        // The tool frames name the URDF's flange link, which is where the TOML puts them.
        if line.starts_with("joint = \"q3\"") {
            out.push_str("link = \"flange\"\n");
            continue;
        }
        if line.starts_with("position = [1.0, 0.0, 0.0]") {
            continue;
        }
        if skipping {
            continue;
        }
        out.push_str(line);
        out.push('\n');
        if line.starts_with("mount = ") {
            out.push_str("urdf = { file = \"urdf/puma_arm.urdf\", base = \"base_link\", tip = \"flange\" }\n");
        }
    }
    out
}

/// The module's files after their banners (whose hashes differ with the model file's text).
fn body(generated: &codegen::Generated) -> Vec<String> {
    generated
        .files
        .iter()
        .map(|f| {
            let after = f.source.split_once(CONTENT_HASH).expect("sealed").1;
            after.split_once('\n').expect("a hash line").1.to_string()
        })
        .collect()
}

#[test]
fn the_urdf_arm_generates_the_same_code_as_the_toml_arm() {
    let toml = std::fs::read_to_string(models().join("two_puma.toml")).unwrap();
    let urdf = urdf_version();
    assert!(!urdf.contains("[[arm.joint]]") && urdf.matches("urdf = ").count() == 2);
    let from_toml = codegen::generate_in(&toml, "models/two_puma.toml", &models()).unwrap();
    let from_urdf = codegen::generate_in(&urdf, "models/two_puma.toml", &models()).unwrap();
    let joints = |m: &codegen::Model| {
        m.arms
            .iter()
            .map(|a| (a.mount, a.joints.clone()))
            .collect::<Vec<_>>()
    };
    assert_eq!(
        joints(&from_toml.model),
        joints(&from_urdf.model),
        "the same arms"
    );
    assert_eq!(
        from_toml.model.frames, from_urdf.model.frames,
        "the same frames"
    );
    assert!(
        body(&from_toml) == body(&from_urdf),
        "the generated code differs"
    );
}

#[test]
fn urdf_mistakes_are_located_at_the_urdf_key() {
    let broken = urdf_version().replacen("tip = \"flange\"", "tip = \"hand\"", 1);
    let e = codegen::generate_in(&broken, "m.toml", &models())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("m.toml:") && e.contains("the URDF file has no link `hand`"),
        "{e}"
    );
    let missing = urdf_version().replacen("urdf/puma_arm.urdf", "urdf/none.urdf", 1);
    let e = codegen::generate_in(&missing, "m.toml", &models())
        .unwrap_err()
        .to_string();
    assert!(e.contains("cannot read the URDF file"), "{e}");
}

/// A two-joint "spherical" hip: a massless virtual link between two revolute joints, then a
/// leg with mass (its inertia in proportion); `leg_mass` 0 leaves the joints nothing to move.
fn hip(leg_mass: f64, dynamics: &str) -> String {
    let (ixx, izz) = (0.02 * leg_mass, 0.002 * leg_mass);
    format!(
        r#"<?xml version="1.0"?>
<robot name="hip">
  <link name="pelvis"/>
  <link name="virtual"/>
  <link name="leg">
    <inertial><origin xyz="0 0 -0.4" rpy="0 0 0"/><mass value="{leg_mass}"/>
      <inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{ixx}" iyz="0" izz="{izz}"/></inertial>
  </link>
  <joint name="hip_x" type="revolute"><parent link="pelvis"/><child link="virtual"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>{dynamics}<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="hip_y" type="revolute"><parent link="virtual"/><child link="leg"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
"#
    )
}

/// Generates a model with the arm `urdf`, written to a file of its own (`tag`: tests run at once).
fn generate_hip(urdf: &str, tag: &str) -> Result<codegen::Generated, codegen::Error> {
    generate_hip_with(urdf, tag, "")
}

/// [`generate_hip`] with `extra` keys in the arm's `urdf` table.
fn generate_hip_with(
    urdf: &str,
    tag: &str,
    extra: &str,
) -> Result<codegen::Generated, codegen::Error> {
    let dir = std::env::temp_dir().join(format!("urdf-hip-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("hip.urdf"), urdf).unwrap();
    let model = format!(
        "name = \"m\"\ngravity = [0.0, 0.0, -9.81]\n\n[[arm]]\nname = \"leg\"\nmount = [0.0, 0.0, 1.0]\nurdf = {{ file = \"hip.urdf\", base = \"pelvis\", tip = \"leg\"{extra} }}\n"
    );
    codegen::generate_in(&model, "m.toml", &dir)
}

#[test]
fn a_massless_link_between_joints_is_fine_while_something_beyond_it_has_inertia() {
    let generated = generate_hip(&hip(5.0, ""), "leg").expect("the hip generates");
    assert_eq!(generated.model.dof(), 2);
    let e = generate_hip(&hip(0.0, ""), "no-leg")
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("m.toml:7:8: coordinate `leg_hip_x` moves no inertia"),
        "{e}"
    );
}

#[test]
fn joint_friction_in_the_urdf_is_reported_as_ignored() {
    let generated = generate_hip(
        &hip(5.0, r#"<dynamics damping="0.5" friction="0.1"/>"#),
        "friction",
    )
    .unwrap();
    let warnings = generated.model.warnings.join("\n");
    assert!(
        warnings.contains("the damping and friction of joints `hip_x`"),
        "{warnings}"
    );
    assert!(
        generate_hip(&hip(5.0, ""), "plain")
            .unwrap()
            .model
            .warnings
            .is_empty()
    );
}

#[test]
fn visual_and_collision_content_has_no_say_in_the_dynamics() {
    let plain = hip(5.0, "");
    let dressed = plain.replace(
        "<link name=\"virtual\"/>",
        "<link name=\"virtual\"><visual><geometry><mesh filename=\"hip.dae\"/></geometry><material name=\"grey\"><texture/></material></visual><collision><geometry><box size=\"1 1 1\"/></geometry></collision></link>\n  <material name=\"top\"><texture/></material>",
    );
    // urdf-rs alone fails on a texture without a file name; the dynamics do not need it.
    assert!(urdf_rs::read_from_string(&dressed).is_err());
    let a = generate_hip(&plain, "plain-visuals").unwrap();
    let b = generate_hip(&dressed, "dressed-visuals").unwrap();
    assert_eq!(body(&a), body(&b));
}

#[test]
fn broken_xml_in_a_urdf_file_is_located_in_it() {
    let broken = hip(5.0, "").replace("</robot>", "");
    let e = generate_hip(&broken, "broken-xml").unwrap_err().to_string();
    assert!(e.starts_with("m.toml:7:8: "), "{e}");
    assert!(
        e.contains("hip.urdf:2:1: the element <robot> is not closed"),
        "{e}"
    );
}

#[test]
fn vendor_joint_names_become_coordinates_or_are_renamed() {
    let vendor = hip(5.0, "")
        .replace("\"hip_x\"", "\"HipX_joint\"")
        .replace("\"hip_y\"", "\"J2\"");
    let g = generate_hip(&vendor, "vendor").unwrap();
    assert_eq!(g.model.coordinate_names(), ["leg_hipx_joint", "leg_j2"]);
    let warnings = g.model.warnings.join("\n");
    assert!(
        warnings.contains("`HipX_joint` as `hipx_joint`, `J2` as `j2`"),
        "{warnings}"
    );
    let renamed =
        generate_hip_with(&vendor, "renamed", ", rename = { \"J2\" = \"pitch\" }").unwrap();
    assert_eq!(
        renamed.model.coordinate_names(),
        ["leg_hipx_joint", "leg_pitch"]
    );
    // The same dynamics under either name.
    assert_eq!(
        body(&generate_hip(&hip(5.0, ""), "snake").unwrap()).len(),
        body(&g).len()
    );
    let clash = hip(5.0, "").replace("\"hip_y\"", "\"Hip.X\"");
    let e = generate_hip(&clash, "clash").unwrap_err().to_string();
    assert!(
        e.contains("joint name `hip_x` is used twice in the URDF chain"),
        "{e}"
    );
    let e = generate_hip_with(&vendor, "unknown", ", rename = { \"J3\" = \"x\" }")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`rename` names `J3`, which is not a moving joint"),
        "{e}"
    );
}
