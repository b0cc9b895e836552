//! The families of models of the scaling study: the paper's platform and suspension carrying
//! `arms` arms of `links` links each, and fixed-base binary trees of three-joint arms.

use std::fmt::Write as _;

/// The model file text of the family member with `arms` arms of `links` links.
pub fn model_text(arms: usize, links: usize) -> String {
    let mut out = String::new();
    let _ = write!(
        out,
        r#"name = "family_{arms}x{links}"
gravity = [0.0, 0.0, -9.81]

[platform]
mass = 3000.0
inertia = [[270.0, 0.0, 0.0], [0.0, 1050.0, 0.0], [0.0, 0.0, 1300.0]]
euler_order = "zxy"
"#
    );
    for (name, x, y) in [
        ("front_left", 1.0, 0.5),
        ("front_right", 1.0, -0.5),
        ("rear_left", -1.0, 0.5),
        ("rear_right", -1.0, -0.5),
    ] {
        let _ = write!(
            out,
            "\n[[corner]]\nname = \"{name}\"\npoint = [{x:?}, {y:?}, -0.1]\nstiffness = 180e3\ndamping = 9e3\nfree_length = 0.5\n"
        );
    }
    // Waist about z, then shoulder and elbow about y, then a wrist that alternates x and y.
    let axes = [
        "[0.0, 0.0, 1.0]",
        "[0.0, 1.0, 0.0]",
        "[0.0, 1.0, 0.0]",
        "[1.0, 0.0, 0.0]",
        "[0.0, 1.0, 0.0]",
        "[1.0, 0.0, 0.0]",
    ];
    for a in 0..arms {
        let y = -0.3 + 0.6 * a as f64 / (arms.max(2) - 1) as f64;
        let _ = write!(
            out,
            "\n[[arm]]\nname = \"a{}\"\nmount = [0.5, {y:?}, 0.1]\n",
            a + 1
        );
        for l in 0..links {
            let origin = if l == 0 {
                "[0.0, 0.0, 0.0]"
            } else if l == 1 {
                "[0.0, 0.0, 0.6]"
            } else {
                "[0.5, 0.0, 0.0]"
            };
            let (com, inertia) = if l == 0 {
                (
                    "[0.0, 0.0, 0.3]",
                    "[[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 0.5]]",
                )
            } else {
                (
                    "[0.25, 0.0, 0.0]",
                    "[[0.2, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]",
                )
            };
            let _ = write!(
                out,
                "\n[[arm.joint]]\nname = \"q{}\"\nkind = \"revolute\"\naxis = {}\norigin = {origin}\nlink = {{ mass = {:?}, com = {com}, inertia = {inertia} }}\n",
                l + 1,
                axes[l % axes.len()],
                20.0 / (l + 1) as f64,
            );
        }
    }
    out
}

/// The model file text of a fixed-base binary tree of `arms` arms of three revolute joints each
/// (axes z, y, x; joint origins 0.1 m apart): arm `k > 0` is mounted on the last link of arm
/// `(k - 1) / 2`, to its left or right, so the tree is about `log2(arms)` arms deep. Links weigh
/// 0.5 to 1.5 kg, their centres of mass off the joint axes.
pub fn binary_tree_text(arms: usize) -> String {
    let mut out = format!("name = \"tree_{arms}\"\ngravity = [0.0, 0.0, -9.81]\n");
    let axes = ["[0.0, 0.0, 1.0]", "[0.0, 1.0, 0.0]", "[1.0, 0.0, 0.0]"];
    for k in 0..arms {
        let _ = write!(out, "\n[[arm]]\nname = \"b{k}\"\n");
        if k == 0 {
            out.push_str("mount = [0.0, 0.0, 0.0]\n");
        } else {
            let side = if k % 2 == 1 { 0.1 } else { -0.1 };
            let _ = write!(
                out,
                "on = {{ arm = \"b{}\", joint = \"q3\" }}\nmount = [0.0, {side:?}, 0.1]\n",
                (k - 1) / 2
            );
        }
        for (j, axis) in axes.iter().enumerate() {
            let mass = 0.5 + ((k * 3 + j) % 11) as f64 / 10.0;
            let origin = if j == 0 {
                "[0.0, 0.0, 0.0]"
            } else {
                "[0.0, 0.0, 0.1]"
            };
            let _ = write!(
                out,
                "\n[[arm.joint]]\nname = \"q{}\"\nkind = \"revolute\"\naxis = {axis}\norigin = {origin}\nlink = {{ mass = {mass:?}, com = [0.0, 0.02, 0.05], inertia = [[0.01, 0.0, 0.0], [0.0, 0.012, 0.0], [0.0, 0.0, 0.008]] }}\n",
                j + 1
            );
        }
    }
    out
}
