//! Every URDF link of a model belongs to exactly one body: the platform, the link of an arm's
//! joint (with what is merged into it), or an arm's base carried by its mount. Expected masses
//! are the sums of the `<mass>` elements of the URDF files themselves, read here as text.

use std::path::{Path, PathBuf};

fn broken_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tests/broken")
}

fn models() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models")
}

/// A model of `tests/broken/urdf/tree.urdf` (a base with a wheel, a column, a torso lift
/// carrying two 2-link arms and a head pan joint) with its platform at link `platform_link`.
fn tree_model(platform_link: &str, arms: &str) -> Result<codegen::Model, codegen::ModelError> {
    let text = format!(
        "name = \"tree\"\ngravity = [0.0, 0.0, -9.81]\n\n[platform]\nurdf = {{ file = \"urdf/tree.urdf\", link = \"{platform_link}\" }}\neuler_order = \"zxy\"\n{arms}"
    );
    codegen::model::parse_in(&text, "tree.toml", &broken_dir())
}

/// Every `<mass value="...">` of a URDF file, by the link it is in, read as plain text.
fn urdf_masses(path: &Path) -> Vec<(String, f64)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut out = Vec::new();
    for piece in text.split("<link ").skip(1) {
        let name = piece.split('"').nth(1).unwrap().to_string();
        let body = piece.split("</link>").next().unwrap();
        if let Some(after) = body.split("<mass").nth(1) {
            let value = after.split('"').nth(1).unwrap().parse::<f64>().unwrap();
            out.push((name, value));
        }
    }
    out
}

/// The mass of every body of the model: the platform, each arm's links and carried bases, and
/// the payloads.
fn model_mass(model: &codegen::Model) -> f64 {
    let platform = model.platform.as_ref().map_or(0.0, |p| p.mass);
    let arms: f64 = model
        .arms
        .iter()
        .map(|a| {
            a.joints.iter().map(|j| j.link.mass).sum::<f64>()
                + a.base_body.as_ref().map_or(0.0, |b| b.mass)
        })
        .sum();
    let payloads: f64 = model.payloads.iter().map(|p| p.link.mass).sum();
    platform + arms + payloads
}

fn four_arms(head: bool, left_base_mass: &str) -> String {
    let arm = |name: &str, tip: &str, base_mass: &str| {
        format!(
            "[[arm]]\nname = \"{name}\"\non = {{ arm = \"upper\", link = \"torso\" }}\nurdf = {{ file = \"urdf/tree.urdf\", base = \"torso\", tip = \"{tip}\"{base_mass} }}\n"
        )
    };
    let mut arms = String::from(
        "[[arm]]\nname = \"upper\"\nurdf = { file = \"urdf/tree.urdf\", base = \"column\", tip = \"torso\" }\n",
    );
    arms += &arm("left", "left2", left_base_mass);
    arms += &arm("right", "right2", ", base_mass = \"ignore\"");
    if head {
        arms += &arm("head", "pan", ", base_mass = \"ignore\"");
    }
    arms
}

#[test]
fn several_arms_of_one_file_warn_only_about_the_links_no_body_holds() {
    // The torso arm leaves the arms' and the head's joints out, and the other arms hold them:
    // nothing is lost, nothing to warn about. The left arm's base (the torso's link, which the
    // torso arm holds) says nothing of its mass: still nothing to warn about.
    let whole = tree_model("base", &four_arms(true, "")).unwrap();
    assert_eq!(whole.warnings, Vec::<String>::new());
    let total: f64 = urdf_masses(&broken_dir().join("urdf/tree.urdf"))
        .iter()
        .map(|(_, m)| m)
        .sum();
    assert!((model_mass(&whole) - total).abs() < 1e-12);
    // Without the head's arm, its joint and link are lost, and that is the one warning.
    let headless = tree_model("base", &four_arms(false, ", base_mass = \"ignore\"")).unwrap();
    assert_eq!(headless.warnings.len(), 1, "{:?}", headless.warnings);
    assert!(
        headless.warnings[0]
            .contains("moving joints `head_pan` are not on the paths from `column` to `torso`"),
        "{}",
        headless.warnings[0]
    );
    assert!((model_mass(&headless) - (total - 0.5)).abs() < 1e-12);
}

#[test]
fn a_platform_named_by_a_link_below_the_root_is_the_whole_rigid_body() {
    // `column` hangs from the root `base` by a fixed joint 0.3 m up: naming either gives one
    // body, the same mass and inertia, with the frame of the link named.
    let arms = "[[arm]]\nname = \"upper\"\nurdf = { file = \"urdf/tree.urdf\", base = \"column\", tips = [\"left2\", \"right2\", \"pan\"] }\n";
    let by_root = tree_model("base", arms).unwrap();
    let by_child = tree_model("column", arms).unwrap();
    let (root, child) = (
        by_root.platform.as_ref().unwrap(),
        by_child.platform.as_ref().unwrap(),
    );
    // base 20 kg, wheel 1 kg (held), column 3 kg: the URDF file's own numbers.
    let masses = urdf_masses(&broken_dir().join("urdf/tree.urdf"));
    let of = |name: &str| masses.iter().find(|(n, _)| n == name).unwrap().1;
    let expected = of("base") + of("wheel") + of("column");
    assert!((root.mass - expected).abs() < 1e-12, "{}", root.mass);
    assert!((child.mass - expected).abs() < 1e-12, "{}", child.mass);
    for i in 0..3 {
        for j in 0..3 {
            assert!((root.inertia[i][j] - child.inertia[i][j]).abs() < 1e-12);
        }
    }
    // The link's origin relative to the CM: the column's is 0.3 m above the base's.
    let (o_root, o_child) = (
        root.urdf.as_ref().unwrap().origin,
        child.urdf.as_ref().unwrap().origin,
    );
    let shift = [0.0, 0.0, 0.3];
    for k in 0..3 {
        assert!(
            (o_child[k] - o_root[k] - shift[k]).abs() < 1e-12,
            "{o_root:?} {o_child:?}"
        );
    }
    assert_eq!(child.urdf.as_ref().unwrap().held, ["wheel_joint"]);
    // The arm stands where the file puts its base, whichever link names the platform.
    for k in 0..3 {
        assert!((by_root.arms[0].mount[k] - by_child.arms[0].mount[k]).abs() < 1e-12);
    }
}

#[test]
fn a_platform_below_a_floating_joint_is_the_body_that_joint_moves() {
    // world -> floating -> base_link (30 kg) -> fixed -> base_footprint (1e-4 kg), and a revolute
    // joint to link1: naming base_footprint or base_link gives base_link with its footprint.
    let model = |link: &str| {
        let text = format!(
            "name = \"floating\"\ngravity = [0.0, 0.0, -9.81]\n\n[platform]\nurdf = {{ file = \"urdf/floating.urdf\", link = \"{link}\" }}\neuler_order = \"zxy\"\n\n[[arm]]\nname = \"arm\"\nurdf = {{ file = \"urdf/floating.urdf\", base = \"base_link\", tip = \"link1\" }}\n"
        );
        codegen::model::parse_in(&text, "floating.toml", &broken_dir())
    };
    for link in ["base_link", "base_footprint"] {
        let m = model(link).unwrap();
        let mass = m.platform.as_ref().unwrap().mass;
        assert!((mass - 30.0001).abs() < 1e-12, "{link}: {mass}");
        assert_eq!(m.warnings, Vec::<String>::new());
    }
}

#[test]
fn every_link_of_a_whole_robot_is_counted_once() {
    // TIAGo++ and the PR2 as one tree on a platform of their own file, the hands and the laser
    // held: every link's mass is in exactly one body, so the model weighs what the file does.
    for name in ["tiago_dual_platform", "pr2_platform"] {
        let model = codegen::model::load(&models().join(format!("{name}.toml"))).unwrap();
        let file = &model.platform.as_ref().unwrap().urdf.as_ref().unwrap().file;
        let total: f64 = urdf_masses(&models().join(file))
            .iter()
            .map(|(_, m)| m)
            .sum();
        let ours = model_mass(&model);
        assert!(
            (ours - total).abs() < 1e-9 * total,
            "{name}: {ours} kg against the file's {total} kg"
        );
    }
}

#[test]
fn two_arms_of_one_file_each_on_a_mount_of_its_own_are_two_copies() {
    // The same chain of tree.urdf twice on a TOML platform, at two mounts: two robots, each link
    // once in each copy, no error; mounted on each other, the second arm is the first one's copy
    // and holds links of it again: an error that names the link and both arms.
    let platform = "name = \"copies\"\ngravity = [0.0, 0.0, -9.81]\n\n[platform]\nmass = 10.0\ninertia = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\neuler_order = \"zxy\"\n";
    let arm = |name: &str, place: &str| {
        format!(
            "[[arm]]\nname = \"{name}\"\n{place}\nurdf = {{ file = \"urdf/tree.urdf\", base = \"torso\", tip = \"left2\", base_mass = \"ignore\" }}\n"
        )
    };
    let two = format!(
        "{platform}{}{}",
        arm("first", "mount = [0.2, 0.0, 0.1]"),
        arm("second", "mount = [-0.2, 0.0, 0.1]")
    );
    let model = codegen::model::parse_in(&two, "copies.toml", &broken_dir()).unwrap();
    assert!((model_mass(&model) - (10.0 + 2.0 * 2.0)).abs() < 1e-12);
    let nested = format!(
        "{platform}{}{}",
        arm("first", "mount = [0.2, 0.0, 0.1]"),
        arm("second", "on = { arm = \"first\", link = \"torso\" }")
    );
    let e = codegen::model::parse_in(&nested, "copies.toml", &broken_dir())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("link `left1` of urdf/tree.urdf is part of two bodies, the link of joint `left_1` of arm `first`"),
        "{e}"
    );
}
