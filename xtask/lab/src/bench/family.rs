//! The family of models of the scaling study: the paper's platform and suspension carrying
//! `arms` arms of `links` links each.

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
