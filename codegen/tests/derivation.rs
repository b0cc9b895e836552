//! Properties of the derivation itself, before any code is emitted.

use codegen::derivation::{Derivation, derive, lagrangian};
use codegen::expr::Symbol;
use codegen::model::{self, Model};

fn two_puma() -> Model {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/two_puma.toml");
    model::load(std::path::Path::new(path)).expect("the bundled model is valid")
}

/// The Panda from its URDF file: a mimic finger on a branch beside the chain, so the recursions
/// project the full tree (`Sᵀ H S`) while the Lagrangian differentiates the reduced kinetic
/// energy directly.
fn panda() -> Model {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/panda_platform.toml");
    model::load(std::path::Path::new(path)).expect("the bundled model is valid")
}

/// Evaluates an expression of `d` at a state, with the parameters at their model values.
fn eval(d: &Derivation, id: codegen::expr::Id, q: &[f64], qd: &[f64]) -> f64 {
    let params = d.params.list();
    d.arena.eval(id, &|s| match s {
        Symbol::Coordinate(i) => q[i],
        Symbol::Speed(i) => qd[i],
        Symbol::Road(i) => 0.01 * i as f64,
        Symbol::RoadRate(i) => -0.2 * i as f64,
        Symbol::Param(i) => params[i].value,
        Symbol::Acceleration(i) => 0.1 * i as f64,
        Symbol::Force(i) => 10.0 - i as f64,
    })
}

#[test]
fn the_two_arms_never_couple_through_the_mass_matrix() {
    let d = derive(&two_puma());
    for i in 6..9 {
        for j in 9..12 {
            assert!(
                d.arena.is_zero(d.mass_matrix[i][j]),
                "H[{i}][{j}] is not a structural zero"
            );
        }
    }
}

#[test]
fn baking_the_parameters_changes_no_value() {
    let runtime = derive(&two_puma());
    let baked = derive(&Model {
        bake_parameters: true,
        ..two_puma()
    });
    assert!(baked.params.list().is_empty());
    assert!(!runtime.params.list().is_empty());
    let q: Vec<f64> = (0..12).map(|i| 0.3 * (i as f64).sin()).collect();
    let qd: Vec<f64> = (0..12).map(|i| 0.7 * (i as f64).cos()).collect();
    for i in 0..12 {
        for j in 0..12 {
            let a = eval(&runtime, runtime.mass_matrix[i][j], &q, &qd);
            let b = eval(&baked, baked.mass_matrix[i][j], &q, &qd);
            assert!(
                (a - b).abs() <= 1e-12 * (1.0 + a.abs()),
                "H[{i}][{j}]: {a} vs {b}"
            );
        }
        for (what, x, y) in [
            ("C", runtime.velocity_terms[i], baked.velocity_terms[i]),
            ("G", runtime.gravity_terms[i], baked.gravity_terms[i]),
        ] {
            let (a, b) = (eval(&runtime, x, &q, &qd), eval(&baked, y, &q, &qd));
            assert!(
                (a - b).abs() <= 1e-12 * (1.0 + a.abs()),
                "{what}[{i}]: {a} vs {b}"
            );
        }
    }
}

#[test]
fn baked_code_reads_no_parameter() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/two_puma.toml"
    ))
    .unwrap();
    let text = text.replacen(
        "name = \"two_puma\"",
        "name = \"two_puma\"\nbake_parameters = true",
        1,
    );
    let generated = codegen::generate(&text, "models/two_puma.toml").unwrap();
    assert!(
        !generated.source().contains("p."),
        "baked code still reads a parameter"
    );
    assert!(
        generated.source().contains("pub struct Params {}"),
        "baked Params has fields"
    );
    let runtime = codegen::generate(
        &text.replace("bake_parameters = true", ""),
        "models/two_puma.toml",
    )
    .unwrap();
    let ops = |g: &codegen::Generated| {
        g.functions
            .iter()
            .map(|f| f.ops.arithmetic())
            .sum::<usize>()
    };
    assert!(
        ops(&generated) <= ops(&runtime),
        "baking must not add operations"
    );
}

#[test]
fn the_newton_euler_velocity_terms_equal_the_differentiated_lagrangian() {
    for model in [
        two_puma(),
        Model {
            platform: None,
            corners: Vec::new(),
            ..two_puma()
        },
        panda(),
    ] {
        let mut d = derive(&model);
        let (_, lagrangian_velocity_terms) = lagrangian(&mut d, &model);
        let n = d.dof;
        for k in 0..5 {
            let q: Vec<f64> = (0..n).map(|i| 0.4 * ((k * n + i) as f64).sin()).collect();
            let qd: Vec<f64> = (0..n).map(|i| 1.3 * ((k + 2 * i) as f64).cos()).collect();
            let pairs = d.velocity_terms.iter().zip(&lagrangian_velocity_terms);
            for (i, (&recursion, &lagrange)) in pairs.enumerate() {
                let a = eval(&d, recursion, &q, &qd);
                let b = eval(&d, lagrange, &q, &qd);
                assert!(
                    (a - b).abs() <= 1e-9 * (1.0 + a.abs()),
                    "C[{i}]: recursion {a}, Lagrangian {b}"
                );
            }
        }
    }
}

#[test]
fn the_composite_body_mass_matrix_equals_the_hessian_of_the_kinetic_energy() {
    for model in [
        two_puma(),
        Model {
            platform: None,
            corners: Vec::new(),
            ..two_puma()
        },
        panda(),
    ] {
        let mut d = derive(&model);
        let (lagrangian_mass_matrix, _) = lagrangian(&mut d, &model);
        let n = d.dof;
        for k in 0..5 {
            let q: Vec<f64> = (0..n)
                .map(|i| 0.7 * ((3 * k * n + i) as f64).cos())
                .collect();
            let rows = d.mass_matrix.iter().zip(&lagrangian_mass_matrix);
            for (i, (composite, lagrange)) in rows.enumerate() {
                for (j, (&x, &y)) in composite.iter().zip(lagrange).enumerate() {
                    let a = eval(&d, x, &q, &q);
                    let b = eval(&d, y, &q, &q);
                    assert!(
                        (a - b).abs() <= 1e-9 * (1.0 + a.abs()),
                        "H[{i}][{j}]: composite {a}, Lagrangian {b}"
                    );
                }
            }
        }
    }
}

#[test]
fn the_composite_gravity_terms_equal_the_gradient_of_the_potential() {
    use codegen::diff::gradient;
    for model in [
        two_puma(),
        Model {
            platform: None,
            corners: Vec::new(),
            ..two_puma()
        },
        panda(),
    ] {
        let mut d = derive(&model);
        let n = d.dof;
        let wrt: Vec<Symbol> = (0..n).map(Symbol::Coordinate).collect();
        let from_energy = gradient(&mut d.arena, d.potential_energy, &wrt);
        for k in 0..5 {
            let q: Vec<f64> = (0..n)
                .map(|i| 0.9 * ((5 * k + 3 * i) as f64).sin())
                .collect();
            for (i, &expected) in from_energy.iter().enumerate() {
                let a = eval(&d, d.gravity_terms[i], &q, &q);
                let b = eval(&d, expected, &q, &q);
                assert!(
                    (a - b).abs() <= 1e-9 * (1.0 + a.abs()),
                    "G[{i}]: composite {a}, dU/dq {b}"
                );
            }
        }
    }
}

#[test]
fn every_angle_gets_one_sincos_and_derivatives_only_on_request() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/two_puma.toml"
    ))
    .unwrap();
    let generated = codegen::generate(&text, "models/two_puma.toml").unwrap();
    let source = &generated.source();
    // Each of the nine angles: its sine and cosine from one call in the fused function.
    let fused = &source[source.find("pub fn dynamics_terms(").unwrap()..];
    let fused = &fused[..fused.find("\n}\n").unwrap()];
    for angle in [
        "yaw", "roll", "pitch", "a1_q1", "a1_q2", "a1_q3", "a2_q1", "a2_q2", "a2_q3",
    ] {
        let call = format!("let (s_{angle}, c_{angle}) = sincos({angle});");
        assert_eq!(fused.matches(&call).count(), 1, "{angle}");
        assert!(!fused.contains(&format!(" sin({angle})")), "{angle}");
        assert!(!fused.contains(&format!(" cos({angle})")), "{angle}");
    }
    assert!(source.contains("pub fn forward_dynamics_derivatives("));
    let without = codegen::generate(
        &text.replace("derivatives = true", "derivatives = false"),
        "models/two_puma.toml",
    )
    .unwrap();
    assert!(!without.source().contains("derivatives("));
    assert!(!without.source().contains("impl_linearization!"));
}

/// `models/screw_lift.toml` with every helical joint's kind and pitch replaced by `kind`.
fn screw_lift_as(kind: &str) -> Model {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/screw_lift.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let lines: Vec<&str> = text
        .lines()
        .filter(|l| !l.starts_with("pitch = "))
        .collect();
    let text = lines.join("\n").replace("kind = \"helical\"", kind);
    model::parse(&text, "screw_lift.toml").expect("the model stays valid")
}

#[test]
fn a_helical_joint_of_zero_pitch_is_the_revolute_joint() {
    let screw = derive(&screw_lift_as("kind = \"helical\"\npitch = 0.0"));
    let hinge = derive(&screw_lift_as("kind = \"revolute\""));
    let n = screw.dof;
    assert_eq!(n, hinge.dof);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + a.abs());
    for k in 0..5 {
        let q: Vec<f64> = (0..n).map(|i| (0.7 * (i + 3 * k) as f64).sin()).collect();
        let qd: Vec<f64> = (0..n).map(|i| (1.3 * (i + k) as f64).cos()).collect();
        for i in 0..n {
            for j in 0..n {
                let (a, b) = (
                    eval(&screw, screw.mass_matrix[i][j], &q, &qd),
                    eval(&hinge, hinge.mass_matrix[i][j], &q, &qd),
                );
                assert!(close(a, b), "H[{i}][{j}]: {a} vs {b}");
            }
            for (what, x, y) in [
                ("C", screw.velocity_terms[i], hinge.velocity_terms[i]),
                ("G", screw.gravity_terms[i], hinge.gravity_terms[i]),
            ] {
                let (a, b) = (eval(&screw, x, &q, &qd), eval(&hinge, y, &q, &qd));
                assert!(close(a, b), "{what}[{i}]: {a} vs {b}");
            }
        }
    }
}

/// A body on a vertical lead screw, its centre of mass `r` off the axis: it turns by q and rises
/// by `p q`, so `T = (I_zz + m r² + m p²) qd² / 2` and `V = m g p q`: `H = I_zz + m r² + m p²`,
/// `C = 0`, `G = m g p`, at every angle and rate.
#[test]
fn a_body_on_a_vertical_screw_has_its_closed_form() {
    let (m, r, izz, p, g) = (3.0, 0.2, 0.05, 0.004, 9.81);
    let text = format!(
        "name = \"nut\"\ngravity = [0.0, 0.0, -{g:?}]\n\n[[arm]]\nname = \"arm\"\nmount = [0.0, 0.0, 0.0]\n\n[[arm.joint]]\nname = \"q\"\nkind = \"helical\"\npitch = {p:?}\naxis = [0.0, 0.0, 1.0]\norigin = [0.0, 0.0, 0.0]\nlink = {{ mass = {m:?}, com = [{r:?}, 0.0, 0.0], inertia = [[0.02, 0.0, 0.0], [0.0, 0.03, 0.0], [0.0, 0.0, {izz:?}]] }}\n"
    );
    let d = derive(&model::parse(&text, "nut.toml").unwrap());
    for (q, qd) in [(0.0, 0.0), (1.2, -3.0), (-7.5, 11.0)] {
        let h = eval(&d, d.mass_matrix[0][0], &[q], &[qd]);
        let c = eval(&d, d.velocity_terms[0], &[q], &[qd]);
        let grav = eval(&d, d.gravity_terms[0], &[q], &[qd]);
        let expected_h = izz + m * r * r + m * p * p;
        assert!((h - expected_h).abs() < 1e-14, "H: {h} vs {expected_h}");
        assert!(c.abs() < 1e-14, "C: {c}");
        assert!(
            (grav - m * g * p).abs() < 1e-14,
            "G: {grav} vs {}",
            m * g * p
        );
    }
}
