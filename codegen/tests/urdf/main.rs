//! Arms from URDF: models/urdf/puma_arm.urdf is the arm of models/two_puma.toml, so the model
//! with its arms read from the URDF file generates the same code.

use std::path::PathBuf;

use codegen::workspace::CONTENT_HASH;

mod trees;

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
            .map(|a| {
                // The URDF's names are kept beside the joints; the joints are the same.
                let joints: Vec<_> = a
                    .joints
                    .iter()
                    .cloned()
                    .map(|j| codegen::model::Joint {
                        urdf_name: None,
                        ..j
                    })
                    .collect();
                (a.mount, joints)
            })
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
fn joint_damping_and_friction_come_from_the_urdf_dynamics() {
    let generated = generate_hip(
        &hip(5.0, r#"<dynamics damping="0.5" friction="0.1"/>"#),
        "friction",
    )
    .unwrap();
    let train = generated.model.arms[0].joints[0].drive_train;
    assert_eq!(
        (train.damping, train.friction, train.armature),
        (0.5, 0.1, 0.0)
    );
    assert!(
        generated.model.warnings.is_empty(),
        "{:?}",
        generated.model.warnings
    );
    let source = generated.source();
    assert!(
        source.contains("pub leg_hip_x_damping: f64"),
        "a Params field"
    );
    assert!(source.contains("tanh("), "the smooth Coulomb friction");
    let e = generate_hip(
        &hip(5.0, r#"<dynamics damping="-0.5"/>"#),
        "negative-friction",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("the <dynamics> damping and friction of joint `hip_x` must not be negative"),
        "{e}"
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
    assert_eq!(g.model.coordinate_names(), ["leg_hip_x_joint", "leg_j2"]);
    let warnings = g.model.warnings.join("\n");
    assert!(
        warnings.contains("`HipX_joint` as `hip_x_joint`, `J2` as `j2`"),
        "{warnings}"
    );
    let renamed =
        generate_hip_with(&vendor, "renamed", ", rename = { \"J2\" = \"pitch\" }").unwrap();
    assert_eq!(
        renamed.model.coordinate_names(),
        ["leg_hip_x_joint", "leg_pitch"]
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

/// A Panda on a fixed base from its vendor file (models/urdf/panda/), to the link `tip`, with
/// `extra` lines in its `[arm.urdf]` table.
fn panda(tip: &str, extra: &str) -> Result<codegen::Model, codegen::ModelError> {
    let text = format!(
        "name = \"panda\"\ngravity = [0.0, 0.0, -9.81]\n\n[[arm]]\nname = \"arm\"\nmount = [0.0, 0.0, 0.0]\n\n[arm.urdf]\nfile = \"urdf/panda/panda.urdf\"\nbase = \"panda_link0\"\ntip = \"{tip}\"\nbase_mass = \"ignore\"\n{extra}"
    );
    codegen::model::parse_in(&text, "panda.toml", &models())
}

/// `H` and `G` of a model at `q` (coordinates beyond `q` at `rest`), with its file's values.
fn mass_matrix_and_gravity(model: &codegen::Model, q: &[f64]) -> (Vec<Vec<f64>>, Vec<f64>) {
    use codegen::expr::Symbol;
    let d = codegen::derivation::derive(model);
    let params = d.params.list();
    let value = |s: Symbol| match s {
        Symbol::Coordinate(i) => q[i],
        Symbol::Param(i) => params[i].value,
        _ => 0.0,
    };
    let h = d
        .mass_matrix
        .iter()
        .map(|row| row.iter().map(|&e| d.arena.eval(e, &value)).collect())
        .collect();
    let g = d
        .gravity_terms
        .iter()
        .map(|&e| d.arena.eval(e, &value))
        .collect();
    (h, g)
}

#[test]
fn a_moving_joint_beside_the_chain_is_left_out_with_a_warning_or_locked_at_a_value() {
    let hand = panda("panda_hand", "").unwrap();
    assert_eq!(hand.dof(), 7);
    let warnings = hand.warnings.join("\n");
    assert!(
        warnings.contains("moving joints `panda_finger_joint1`, `panda_finger_joint2` are not on the paths from `panda_link0` to `panda_hand`: they and the links beyond them are left out (hold one at a value with `locked = { panda_finger_joint1 = 0.0 }`"),
        "{warnings}"
    );
    // Locked half open, the fingers (and the right one, which follows the left) are rigid parts
    // of the hand: the arm's H and G are those of the model where the finger is a coordinate,
    // at that finger opening.
    let locked = panda("panda_hand", "locked = { panda_finger_joint1 = 0.03 }").unwrap();
    assert_eq!(locked.dof(), 7);
    assert!(!locked.warnings.join("\n").contains("left out"));
    let free = panda("panda_leftfinger", "").unwrap();
    assert_eq!(free.dof(), 8);
    for k in 0..3 {
        let q: Vec<f64> = (0..7)
            .map(|i| 0.3 + 0.7 * ((k * 7 + i) as f64).sin())
            .collect();
        let (h_locked, g_locked) = mass_matrix_and_gravity(&locked, &q);
        let with_finger: Vec<f64> = q.iter().copied().chain([0.03]).collect();
        let (h_free, g_free) = mass_matrix_and_gravity(&free, &with_finger);
        let (h_dropped, _) = mass_matrix_and_gravity(&hand, &q);
        for i in 0..7 {
            assert!((g_locked[i] - g_free[i]).abs() < 1e-12, "G[{i}]");
            for j in 0..7 {
                assert!((h_locked[i][j] - h_free[i][j]).abs() < 1e-12, "H[{i}][{j}]");
            }
        }
        // Leaving the fingers out changes the wrist's inertia: the test above can tell.
        assert!((h_dropped[6][6] - h_locked[6][6]).abs() > 1e-6);
    }
}

#[test]
fn a_mimic_joint_follows_its_leader_and_adds_no_coordinate() {
    let free = panda("panda_leftfinger", "").unwrap();
    let joints = &free.arms[0].joints;
    let right = joints
        .iter()
        .find(|j| j.name == "panda_finger_joint2")
        .expect("the right finger is kept");
    let left = joints
        .iter()
        .position(|j| j.name == "panda_finger_joint1")
        .unwrap();
    assert_eq!(
        right.drive,
        codegen::model::Drive::Mimic {
            leader: left,
            multiplier: 1.0,
            offset: 0.0
        }
    );
    // Both fingers hang from the hand: a branch, not a chain.
    assert_eq!(right.parent, joints[left].parent);
    // One coordinate drives two equal fingers sliding apart: its diagonal entry is both
    // fingers' mass (0.015 kg each, plus nothing else moves with a finger).
    let q = [0.1, -0.4, 0.2, -1.8, 0.3, 1.2, 0.5, 0.02];
    let (h, _) = mass_matrix_and_gravity(&free, &q);
    assert!((h[7][7] - 0.03).abs() < 1e-12, "{}", h[7][7]);
}

#[test]
fn the_base_link_mass_is_carried_by_the_platform_or_ignored_as_the_model_says() {
    let text = |base_mass: &str| {
        format!(
            "name = \"p\"\ngravity = [0.0, 0.0, -9.81]\n\n[platform]\nmass = 100.0\ninertia = [[10.0, 0.0, 0.0], [0.0, 10.0, 0.0], [0.0, 0.0, 10.0]]\neuler_order = \"zyx\"\n\n[[arm]]\nname = \"arm\"\nmount = [0.3, 0.0, 0.2]\n\n[arm.urdf]\nfile = \"urdf/panda/panda.urdf\"\nbase = \"panda_link0\"\ntip = \"panda_link7\"\n{base_mass}"
        )
    };
    let parse = |extra: &str| codegen::model::parse_in(&text(extra), "p.toml", &models());
    let unstated = parse("").unwrap();
    assert!(
        unstated.warnings.join("\n").contains(
            "the mass of the URDF base link `panda_link0` and of the links fixed to it (0.629769 kg) is ignored"
        ),
        "{:?}",
        unstated.warnings
    );
    assert_eq!(unstated.arms[0].base_body, None);
    let ignored = parse("base_mass = \"ignore\"").unwrap();
    assert_eq!(ignored.arms[0].base_body, None);
    assert!(!ignored.warnings.join("\n").contains("base link"));
    let carried = parse("base_mass = \"platform\"").unwrap();
    let body = carried.arms[0].base_body.as_ref().expect("a base body");
    assert_eq!(body.mass, 0.629769);
    // The platform's translations see the base link's mass.
    let q = [0.0; 13];
    let (h_ignored, _) = mass_matrix_and_gravity(&ignored, &q);
    let (h_carried, _) = mass_matrix_and_gravity(&carried, &q);
    assert!((h_carried[0][0] - h_ignored[0][0] - 0.629769).abs() < 1e-12);
    let e = parse("base_mass = \"arm\"").unwrap_err().to_string();
    assert!(
        e.contains("unknown `base_mass` `arm`, expected \"platform\" or \"ignore\""),
        "{e}"
    );
    let fixed_base = text("base_mass = \"platform\"").replace("[platform]\nmass = 100.0\ninertia = [[10.0, 0.0, 0.0], [0.0, 10.0, 0.0], [0.0, 0.0, 10.0]]\neuler_order = \"zyx\"\n", "");
    let e = codegen::model::parse_in(&fixed_base, "p.toml", &models())
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("p.toml:13:13: `base_mass = \"platform\"` needs a [platform]"),
        "{e}"
    );
}

#[test]
fn mistakes_in_locked_joints_and_mimic_tags_are_errors_that_name_them() {
    let e = panda("panda_hand", "locked = { panda_finger_joint9 = 0.0 }")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`locked` names `panda_finger_joint9`, which the URDF file has no joint of"),
        "{e}"
    );
    let e = panda("panda_hand", "locked = { panda_hand_joint = 0.0 }")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`locked` names `panda_hand_joint`, which is not a revolute, continuous or prismatic joint"),
        "{e}"
    );
    let looped = hip(5.0, "")
        .replace(
            "<axis xyz=\"1 0 0\"/>",
            "<axis xyz=\"1 0 0\"/><mimic joint=\"hip_y\"/>",
        )
        .replace(
            "<axis xyz=\"0 1 0\"/>",
            "<axis xyz=\"0 1 0\"/><mimic joint=\"hip_x\"/>",
        );
    let e = generate_hip(&looped, "mimic-loop").unwrap_err().to_string();
    assert!(e.contains("the <mimic> tags from joint"), "{e}");
    assert!(e.contains("form a loop"), "{e}");
    let unknown = hip(5.0, "").replace(
        "<axis xyz=\"0 1 0\"/>",
        "<axis xyz=\"0 1 0\"/><mimic joint=\"knee\"/>",
    );
    let e = generate_hip(&unknown, "mimic-unknown")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(
            "joint `hip_y` follows joint `knee` (<mimic>), which the URDF file does not have"
        ),
        "{e}"
    );
}

#[test]
fn a_massless_link_fixed_beside_the_chain_still_adds_its_rotational_inertia() {
    // Bolt's feet: mass 0 and a small inertia, fixed to the lower leg; Pinocchio counts it.
    let with_foot = |izz: f64| {
        hip(5.0, "").replace(
            "</robot>",
            &format!(
                "  <link name=\"foot\"><inertial><mass value=\"0\"/><inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"{izz}\" iyz=\"0\" izz=\"0\"/></inertial></link>\n  <joint name=\"ankle\" type=\"fixed\"><parent link=\"leg\"/><child link=\"foot\"/><origin xyz=\"0 0 -0.8\" rpy=\"0 0 0\"/></joint>\n</robot>"
            ),
        )
    };
    let parse = |urdf: &str, tag: &str| {
        let dir = std::env::temp_dir().join(format!("urdf-foot-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("hip.urdf"), urdf).unwrap();
        let text = "name = \"m\"\ngravity = [0.0, 0.0, -9.81]\n\n[[arm]]\nname = \"leg\"\nmount = [0.0, 0.0, 1.0]\nurdf = { file = \"hip.urdf\", base = \"pelvis\", tip = \"leg\" }\n";
        codegen::model::parse_in(text, "m.toml", &dir).unwrap()
    };
    let q = [0.3, -0.7];
    let (bare, _) = mass_matrix_and_gravity(&parse(&with_foot(0.0), "bare"), &q);
    let (footed, _) = mass_matrix_and_gravity(&parse(&with_foot(0.25), "footed"), &q);
    // The foot's inertia about the hip_y axis (its y axis) adds to the hip_y entry alone.
    assert!((footed[1][1] - bare[1][1] - 0.25).abs() < 1e-12);
}

#[test]
fn a_urdf_inertia_no_rigid_body_has_is_used_with_a_warning() {
    let odd = hip(5.0, "").replace("izz=\"0.01\"", "izz=\"0.5\"");
    assert_ne!(odd, hip(5.0, ""), "the leg's izz is 0.002 * 5");
    let g = generate_hip(&odd, "triangle").unwrap();
    let warnings = g.model.warnings.join("\n");
    assert!(
        warnings.contains("link `leg`: the principal moments")
            && warnings.contains("break the triangle inequality")
            && warnings.contains("used as the URDF file gives it"),
        "{warnings}"
    );
}

#[test]
fn a_urdf_joint_takes_its_armature_from_the_urdf_table() {
    let g = generate_hip_with(&hip(5.0, ""), "armature", ", armature = { hip_y = 0.25 }").unwrap();
    let joints = &g.model.arms[0].joints;
    assert_eq!(joints[1].drive_train.armature, 0.25);
    assert_eq!(joints[0].drive_train.armature, 0.0);
    let (bare, _) = mass_matrix_and_gravity(
        &generate_hip(&hip(5.0, ""), "bare-armature").unwrap().model,
        &[0.3, -0.2],
    );
    let (geared, _) = mass_matrix_and_gravity(&g.model, &[0.3, -0.2]);
    assert!((geared[1][1] - bare[1][1] - 0.25).abs() < 1e-12);
    let e = generate_hip_with(
        &hip(5.0, ""),
        "armature-unknown",
        ", armature = { knee = 0.1 }",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("`armature` names `knee`, which is not a moving joint"),
        "{e}"
    );
}

#[test]
fn a_broken_mimic_tag_outside_the_chain_s_subtree_is_not_its_concern() {
    // A second branch from another root link, with a <mimic> of a joint the file does not
    // have: Pinocchio reads the file, and a chain that never reaches the branch imports.
    let broken_elsewhere = hip(5.0, "").replace(
        "</robot>",
        "  <link name=\"stand\"/>\n  <link name=\"flag\"/>\n  <joint name=\"flag_joint\" type=\"revolute\"><parent link=\"stand\"/><child link=\"flag\"/><axis xyz=\"0 0 1\"/><mimic joint=\"nowhere\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n</robot>",
    );
    let g = generate_hip(&broken_elsewhere, "mimic-elsewhere").unwrap();
    assert_eq!(g.model.coordinate_names(), ["leg_hip_x", "leg_hip_y"]);
    assert_eq!(
        body(&g),
        body(&generate_hip(&hip(5.0, ""), "mimic-plain").unwrap()),
        "the branch has no say in the dynamics"
    );
}

#[test]
fn a_mimic_of_a_fixed_joint_is_refused_at_its_line_in_the_urdf_file() {
    let urdf = hip(5.0, "")
        .replace(
            "<axis xyz=\"0 1 0\"/>",
            "<axis xyz=\"0 1 0\"/><mimic joint=\"sensor_joint\"/>",
        )
        .replace(
            "</robot>",
            "  <link name=\"sensor\"/>\n  <joint name=\"sensor_joint\" type=\"fixed\"><parent link=\"pelvis\"/><child link=\"sensor\"/></joint>\n</robot>",
        );
    let e = generate_hip(&urdf, "mimic-fixed").unwrap_err().to_string();
    assert!(
        e.contains(
            "hip.urdf:11:3: joint `hip_y` follows joint `sensor_joint` (<mimic>), which is fixed"
        ),
        "{e}"
    );
}

#[test]
fn a_negative_principal_inertia_in_a_urdf_is_an_error_at_the_link() {
    let negative = hip(5.0, "").replace("ixx=\"0.1\"", "ixx=\"-1\"");
    assert_ne!(negative, hip(5.0, ""), "the leg's ixx is 0.02 * 5");
    let e = generate_hip(&negative, "negative").unwrap_err().to_string();
    assert!(
        e.contains("hip.urdf:5:3: link `leg`: the inertia matrix is not positive semi-definite"),
        "{e}"
    );
    let negative_mass = hip(-5.0, "");
    let e = generate_hip(&negative_mass, "negative-mass")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("hip.urdf:5:3: the mass of link `leg` is negative"),
        "{e}"
    );
}

#[test]
fn a_rename_asked_for_gets_no_warning_and_locked_joints_are_in_the_banner() {
    let vendor = hip(5.0, "").replace("\"hip_y\"", "\"J2\"");
    let renamed = generate_hip_with(
        &vendor,
        "renamed-quiet",
        ", rename = { \"J2\" = \"pitch\" }",
    )
    .unwrap();
    assert!(
        renamed.model.warnings.iter().all(|w| !w.contains("rename")),
        "{:?}",
        renamed.model.warnings
    );
    let locked = generate_hip_with(
        &hip(5.0, ""),
        "locked-banner",
        ", locked = { hip_x = 0.25 }",
    )
    .unwrap();
    assert_eq!(locked.model.coordinate_names(), ["leg_hip_y"]);
    let module = &locked
        .files
        .iter()
        .find(|f| f.path.ends_with("mod.rs"))
        .unwrap()
        .source;
    assert!(
        module.contains(
            "joint `hip_x` of arm `leg` is not a coordinate: it is locked at 0.25 (`locked`)"
        ),
        "{}",
        &module[..module.len().min(1500)]
    );
}

#[test]
fn others_locked_holds_every_joint_beside_the_paths_at_zero() {
    let explicit = panda("panda_hand", "locked = { panda_finger_joint1 = 0.0 }").unwrap();
    let others = panda("panda_hand", "others = \"locked\"").unwrap();
    assert_eq!(others.dof(), 7);
    assert!(!others.warnings.join("\n").contains("left out"));
    assert_eq!(
        others.arms[0].held,
        [
            ("panda_finger_joint1".to_string(), 0.0),
            ("panda_finger_joint2".to_string(), 0.0)
        ]
    );
    let q = [0.3, -0.2, 0.5, -1.0, 0.4, 1.1, -0.6];
    assert_eq!(
        mass_matrix_and_gravity(&explicit, &q),
        mass_matrix_and_gravity(&others, &q)
    );
}

/// The float literals of a generated file's code (its comments and docs aside).
fn literals(source: &str) -> Vec<f64> {
    let mut out = Vec::new();
    for line in source.lines() {
        let code = line.split("//").next().unwrap_or_default();
        let bytes = code.as_bytes();
        let mut i = 0;
        while i < bytes.len() {
            let starts = bytes[i].is_ascii_digit()
                && (i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_'));
            if !starts {
                i += 1;
                continue;
            }
            let end = (i..bytes.len())
                .find(|&j| !(bytes[j].is_ascii_digit() || matches!(bytes[j], b'.' | b'e' | b'-')))
                .unwrap_or(bytes.len());
            if let Ok(x) = code[i..end].parse::<f64>() {
                out.push(x);
            }
            i = end;
        }
    }
    out
}

#[test]
fn quarter_turns_written_to_full_precision_fold_out_of_the_code() {
    // TIAGo++'s and the Panda's files write their quarter turns as 1.5707963267948966, whose
    // cosine in f64 is 6.1e-17: the import takes it as the exact 0, so no such noise reaches
    // the generated code (before, TIAGo++'s dynamics.rs held 2667 of them).
    let generated = models().join("../generated/src/models");
    for model in ["tiago_dual_platform", "panda_platform"] {
        for file in ["dynamics.rs", "kinematics.rs"] {
            let path = generated.join(model).join(file);
            let source = std::fs::read_to_string(&path).unwrap();
            let all = literals(&source);
            assert!(
                all.len() > 1000,
                "{}: {} literals",
                path.display(),
                all.len()
            );
            let noise: Vec<&f64> = all
                .iter()
                .filter(|x| **x != 0.0 && x.abs() < 1e-12)
                .collect();
            assert!(noise.is_empty(), "{}: {noise:?}", path.display());
        }
    }
    // The scan sees such a literal where there is one, and not names or comments.
    assert_eq!(
        literals("let t1 = 0.00000000000000006123233995736766 * t0 + 2.5e-3; // 1e-30"),
        [0.00000000000000006123233995736766, 2.5e-3]
    );
}
