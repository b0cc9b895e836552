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
