//! Property: whatever names a model gives its coordinates, corners and arms, drawn from the
//! very patterns the generator uses for its own locals, every generated function binds each
//! local once per block and never one of its arguments or the functions it calls. That is all a
//! name collision could break (a second `let` of a name silently replaces the first), so this
//! checks the generated code for every such name, without compiling it; tests/names.rs compiles
//! one such model and compares its dynamics with the same model under plain names.

use std::collections::HashSet;

use proptest::prelude::*;

/// Names that spell the generator's locals, arguments and functions, or parts of them.
const POOL: &[&str] = &[
    "t0",
    "t1",
    "t12",
    "x_0",
    "x_1",
    "x_0_dot",
    "h_0_0",
    "h_1_0",
    "l_1_0",
    "inv_d_0",
    "s_yaw",
    "c_yaw",
    "yaw",
    "p",
    "q",
    "qd",
    "qdd",
    "tau",
    "road",
    "road_rate",
    "cos",
    "sin",
    "sincos",
    "w_platform_x",
    "v_platform_x",
    "z_front",
    "deflection_front",
    "front",
    "dot",
    "ddot",
    "h",
    "hd",
    "c",
    "g",
    "jb",
    "dtau_dq",
    "dqdd_dtau",
    "f64",
    "x",
    "rate",
    "platform_x",
    "h_2_1",
    "a1",
    "q1",
    "z",
    "s",
];

fn name() -> impl Strategy<Value = &'static str> {
    prop::sample::select(POOL)
}

fn model_text(platform: &[&str], corner: &str, arms: &[(&str, Vec<&str>)]) -> String {
    let coordinates: Vec<String> = platform.iter().map(|n| format!("\"{n}\"")).collect();
    let mut text = format!(
        "name = \"m\"\ngravity = [0.0, 0.0, -9.81]\nderivatives = true\n\n[platform]\nmass = 100.0\ninertia = [[10.0, 0.0, 0.0], [0.0, 20.0, 0.0], [0.0, 0.0, 25.0]]\neuler_order = \"zxy\"\ncoordinates = [{}]\n\n[[corner]]\nname = \"{corner}\"\npoint = [1.0, 0.5, -0.1]\nstiffness = 1e4\ndamping = 1e2\nfree_length = 0.5\n",
        coordinates.join(", ")
    );
    for (arm, joints) in arms {
        text.push_str(&format!(
            "\n[[arm]]\nname = \"{arm}\"\nmount = [0.2, 0.1, 0.1]\n"
        ));
        for (k, joint) in joints.iter().enumerate() {
            let axis = ["[0.0, 0.0, 1.0]", "[0.0, 1.0, 0.0]"][k % 2];
            text.push_str(&format!(
                "\n[[arm.joint]]\nname = \"{joint}\"\nkind = \"revolute\"\naxis = {axis}\norigin = [0.0, 0.0, 0.3]\nlink = {{ mass = 2.0, com = [0.2, 0.0, 0.0], inertia = [[0.1, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.2]] }}\n"
            ));
        }
    }
    text
}

/// Every `let` of `block` (and of the blocks inside it) binds a name its block has not bound
/// and that is none of `outer`; returns the offending name.
fn double_binding(block: &syn::Block, outer: &HashSet<String>) -> Option<String> {
    let mut bound: HashSet<String> = HashSet::new();
    for statement in &block.stmts {
        match statement {
            syn::Stmt::Local(local) => {
                if let Some(init) = &local.init
                    && let Some(name) = inner_blocks(&init.expr, outer)
                {
                    return Some(name);
                }
                for name in pattern_names(&local.pat) {
                    if outer.contains(&name) || !bound.insert(name.clone()) {
                        return Some(name);
                    }
                }
            }
            syn::Stmt::Expr(expr, _) => {
                if let Some(name) = inner_blocks(expr, outer) {
                    return Some(name);
                }
            }
            _ => {}
        }
    }
    None
}

fn inner_blocks(expr: &syn::Expr, outer: &HashSet<String>) -> Option<String> {
    match expr {
        syn::Expr::Block(b) => double_binding(&b.block, outer),
        _ => None,
    }
}

fn pattern_names(pat: &syn::Pat) -> Vec<String> {
    match pat {
        syn::Pat::Ident(i) => vec![i.ident.to_string()],
        syn::Pat::Tuple(t) => t.elems.iter().flat_map(pattern_names).collect(),
        syn::Pat::Type(t) => pattern_names(&t.pat),
        _ => Vec::new(),
    }
}

/// The first function of `source` that binds a name twice, with the name.
fn collision(source: &str) -> Option<(String, String)> {
    let file = syn::parse_file(source).expect("the generated module parses");
    for item in &file.items {
        let syn::Item::Fn(f) = item else { continue };
        let mut outer: HashSet<String> = ["sin", "cos", "sincos"].map(String::from).into();
        for input in &f.sig.inputs {
            if let syn::FnArg::Typed(t) = input {
                outer.extend(pattern_names(&t.pat));
            }
        }
        if let Some(name) = double_binding(&f.block, &outer) {
            return Some((f.sig.ident.to_string(), name));
        }
    }
    None
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn no_name_of_the_model_collides_with_a_generated_local(
        platform in prop::collection::vec(name(), 6),
        corner in name(),
        arms in prop::collection::vec((name(), prop::collection::vec(name(), 1..3)), 1..3),
    ) {
        let text = model_text(&platform, corner, &arms);
        // Names the validator rejects (used twice, a keyword) are another test's business.
        if codegen::model::parse(&text, "m.toml").is_err() {
            return Ok(());
        }
        let generated = codegen::generate(&text, "m.toml").expect("a valid model generates");
        for file in &generated.files {
            prop_assert_eq!(collision(&file.source), None, "{}: {}", file.path, text);
        }
    }
}

#[test]
fn the_check_finds_a_collision() {
    let source =
        "pub fn f(q: &[f64; 1]) -> f64 { let a = q[0]; let b = { let c = a; c }; let a = b; a }";
    assert_eq!(collision(source), Some(("f".into(), "a".into())));
    let shadowing_an_argument = "pub fn f(q: &[f64; 1]) -> f64 { let q = 1.0; q }";
    assert_eq!(
        collision(shadowing_an_argument),
        Some(("f".into(), "q".into()))
    );
}
