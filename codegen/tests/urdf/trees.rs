//! A URDF file read as a tree: by its tips, or as arms mounted on each other's links.

use std::path::PathBuf;

use super::mass_matrix_and_gravity;

/// tests/broken/urdf/tree.urdf: a base with a wheel, a column, a torso lift carrying two
/// 2-link arms and a head pan joint.
fn tree_model(arms: &str) -> Result<codegen::Model, codegen::ModelError> {
    let text = format!(
        "name = \"tree\"\ngravity = [0.0, 0.0, -9.81]\n\n[platform]\nurdf = {{ file = \"urdf/tree.urdf\", link = \"base\" }}\neuler_order = \"zxy\"\n{arms}"
    );
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tests/broken");
    codegen::model::parse_in(&text, "tree.toml", &dir)
}

#[test]
fn a_urdf_tree_by_its_tips_is_the_tree_of_arms_mounted_on_each_other() {
    let tips = tree_model(
        "[[arm]]\nname = \"upper\"\nurdf = { file = \"urdf/tree.urdf\", base = \"column\", tips = [\"left2\", \"right2\", \"pan\"] }\n",
    )
    .unwrap();
    // Depth first, children in the file's order: parents before children.
    assert_eq!(
        tips.coordinate_names()[6..],
        [
            "upper_lift",
            "upper_left_1",
            "upper_left_2",
            "upper_right_1",
            "upper_right_2",
            "upper_head_pan"
        ]
    );
    // The wheel is the platform's, held at zero: no coordinate, its mass on the platform.
    let urdf = tips.platform.as_ref().unwrap().urdf.as_ref().unwrap();
    assert_eq!(urdf.held, ["wheel_joint"]);
    assert_eq!(tips.platform.as_ref().unwrap().mass, 20.0 + 1.0 + 3.0);
    // The same robot as four arms, each mounted on the torso's link by `on`.
    let arm = |name: &str, base: &str, tip: &str, on: &str| {
        format!(
            "[[arm]]\nname = \"{name}\"\n{on}urdf = {{ file = \"urdf/tree.urdf\", base = \"{base}\", tip = \"{tip}\", base_mass = \"ignore\" }}\n"
        )
    };
    let on = "on = { arm = \"upper\", link = \"torso\" }\n";
    let arms = [
        "[[arm]]\nname = \"upper\"\nurdf = { file = \"urdf/tree.urdf\", base = \"column\", tip = \"torso\" }\n"
            .to_string(),
        arm("left", "torso", "left2", on),
        arm("right", "torso", "right2", on),
        arm("head", "torso", "pan", on),
    ];
    let mounted = tree_model(&arms.concat()).unwrap();
    assert_eq!(mounted.dof(), tips.dof());
    assert_eq!(
        mounted.arms[1].carrier,
        Some(codegen::model::Carrier { arm: 0, joint: 0 })
    );
    let d = codegen::derivation::derive(&tips);
    for k in 0..4 {
        let q: Vec<f64> = (0..12)
            .map(|i| 0.2 + 0.9 * ((k * 12 + i) as f64).sin())
            .collect();
        let (h_tips, g_tips) = mass_matrix_and_gravity(&tips, &q);
        let (h_mounted, g_mounted) = mass_matrix_and_gravity(&mounted, &q);
        for i in 0..12 {
            assert!((g_tips[i] - g_mounted[i]).abs() < 1e-9, "G[{i}]");
            for j in 0..12 {
                assert!(
                    (h_tips[i][j] - h_mounted[i][j]).abs() < 1e-12,
                    "H[{i}][{j}]"
                );
            }
        }
    }
    // The two arms couple only through their common ancestors: structural zeros of H.
    for i in 7..9 {
        for j in 9..12 {
            assert!(d.arena.is_zero(d.mass_matrix[i][j]), "H[{i}][{j}]");
        }
    }
}
