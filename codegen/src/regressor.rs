//! The inverse dynamics regressor: `tau = Y(q, qd, qdd, road, road_rate) π`, exactly.
//!
//! The inverse dynamics is linear in each body's standard inertial parameters (mass `m`, first
//! moment `h = m c` and inertia `J` about the body frame's origin, in the body frame: 10 per
//! body), in each corner's stiffness `K`, `K l0` and damping `C`, and in each joint's armature,
//! viscous damping and Coulomb friction. The Newton–Euler recursion is run once with those as
//! placeholder symbols, and every column of `Y` is the derivative of the inverse dynamics in its
//! parameter (exact, and free of the placeholders, since the dependence is linear). `π` itself is
//! written as expressions of the model's `Params` (`J = I_c + m (|c|² E - c cᵀ)`).

use crate::diff::gradient;
use crate::expr::{Arena, Id, Symbol};
use crate::kinematics::Kinematics;
use crate::model::Model;
use crate::newton_euler::StandardInertia;
use crate::params::Parameters;
use crate::vector;

/// Placeholder parameter symbols start here: far beyond any model's parameter table, and gone
/// from `Y` (checked) because the inverse dynamics is linear in them.
const PLACEHOLDER: usize = 1 << 40;

/// The suffixes of a body's ten standard parameters.
const BODY_PARAMETERS: [&str; 10] = [
    "m", "mx", "my", "mz", "ixx", "ixy", "ixz", "iyy", "iyz", "izz",
];

/// The regressor and the parameter vector it multiplies.
pub struct Regressor {
    /// Name of each standard parameter, in column order (`<body>_m`, ..., `<corner>_k`, ...,
    /// `<arm>_<joint>_armature`, ...).
    pub names: Vec<String>,
    /// What each parameter is, for the documentation.
    pub docs: Vec<String>,
    /// `Y`, N rows of P columns, in the coordinates, speeds, accelerations and road inputs.
    pub columns: Vec<Vec<Id>>,
    /// `π`, P expressions of the model's parameters.
    pub standard: Vec<Id>,
    /// The identifiable combinations of `π` at the model's geometry.
    pub base: crate::base_parameters::BaseParameters,
    /// `β`, one expression of the model's parameters per base parameter.
    pub base_values: Vec<Id>,
    /// `Y_base`: the kept columns of `Y`, N rows, with the geometry baked in: every parameter
    /// they depend on (joint origins, mounts, corner points, gravity) at the model file's
    /// value, the geometry the coefficients of `β` were found at. Evaluated with another
    /// geometry, `Y_base β` would not be `Y π` (off by up to a fifth on two_puma).
    pub base_columns: Vec<Vec<Id>>,
    /// The names of the `Params` fields baked into `Y_base`, in field order.
    pub geometry: Vec<String>,
}

impl Regressor {
    /// `β_b` written out: `a1_q2_izz + a1_q3_iyy + 0.25 a1_q3_m`.
    pub fn combination_text(&self, b: usize) -> String {
        let mut out = String::new();
        for (i, &(k, c)) in self.base.combinations[b].iter().enumerate() {
            let name = &self.names[k];
            let (negative, size) = (c < 0.0, c.abs());
            if i == 0 {
                if negative {
                    out.push('-');
                }
            } else {
                out.push_str(if negative { " - " } else { " + " });
            }
            if size != 1.0 {
                out.push_str(&format!("{size:?} "));
            }
            out.push_str(name);
        }
        out
    }
}

/// The regressor of `model` on its kinematics `kin`.
pub fn build(
    model: &Model,
    kin: &Kinematics,
    arena: &mut Arena,
    params: &mut Parameters,
    dof: usize,
) -> Regressor {
    let mut names = Vec::new();
    let mut docs = Vec::new();
    let mut standard = Vec::new();
    let mut placeholders = Vec::new();
    let mut next = PLACEHOLDER;
    let mut fresh = |arena: &mut Arena, placeholders: &mut Vec<Symbol>| {
        let s = Symbol::Param(next);
        next += 1;
        placeholders.push(s);
        arena.symbol(s)
    };
    // The bodies' standard parameters.
    let mut inertias: Vec<StandardInertia> = Vec::with_capacity(kin.bodies.len());
    for body in &kin.bodies {
        let symbols: StandardInertia = std::array::from_fn(|_| fresh(arena, &mut placeholders));
        inertias.push(symbols);
        standard.extend(standard_inertia(arena, body.mass, &body.com, &body.inertia));
        for (k, suffix) in BODY_PARAMETERS.iter().enumerate() {
            names.push(format!("{}_{suffix}", body.name));
            docs.push(body_doc(&body.name, k));
        }
    }
    let rigid = crate::newton_euler::inverse_dynamics_standard(arena, kin, dof, &inertias);
    let mut columns: Vec<Vec<Id>> = rigid
        .iter()
        .map(|&tau| gradient(arena, tau, &placeholders))
        .collect();
    suspension_columns(
        model,
        kin,
        arena,
        params,
        dof,
        &mut columns,
        &mut names,
        &mut docs,
        &mut standard,
    );
    drive_columns(
        model,
        kin,
        arena,
        &mut columns,
        &mut names,
        &mut docs,
        &mut standard,
    );
    debug_assert!(
        columns
            .iter()
            .flatten()
            .all(|&y| !mentions_placeholder(arena, y))
    );
    let values: Vec<f64> = params.list().iter().map(|p| p.value).collect();
    let base = crate::base_parameters::find(arena, &columns, &values, dof, model.corners.len());
    let base_values = crate::base_parameters::expressions(arena, &base, &standard);
    let kept: Vec<Id> = columns
        .iter()
        .flat_map(|row| base.kept.iter().map(|&k| row[k]))
        .collect();
    let geometry = params_in(arena, &kept)
        .into_iter()
        .filter_map(|i| params.list().get(i).map(|p| p.name.clone()))
        .collect();
    let baked = arena.substitute(&kept, &|s| match s {
        Symbol::Param(i) => values.get(i).copied(),
        _ => None,
    });
    let base_columns = if base.kept.is_empty() {
        vec![Vec::new(); columns.len()]
    } else {
        baked.chunks(base.kept.len()).map(<[Id]>::to_vec).collect()
    };
    Regressor {
        names,
        docs,
        columns,
        standard,
        base,
        base_values,
        base_columns,
        geometry,
    }
}

/// The indices of the parameters that `roots` mention, in order.
fn params_in(arena: &Arena, roots: &[Id]) -> std::collections::BTreeSet<usize> {
    let mut found = std::collections::BTreeSet::new();
    let mut seen = std::collections::HashSet::new();
    let mut stack = roots.to_vec();
    while let Some(x) = stack.pop() {
        if !seen.insert(x) {
            continue;
        }
        if let crate::expr::Node::Symbol(Symbol::Param(i)) = arena.node(x) {
            found.insert(*i);
        }
        arena.for_each_operand(x, |o| stack.push(o));
    }
    found
}

/// `[m, m c, I_c + m (|c|² E - c cᵀ)]` of a body (the parallel-axis theorem to its frame's
/// origin).
fn standard_inertia(
    arena: &mut Arena,
    m: Id,
    c: &vector::Vector,
    inertia: &vector::Matrix,
) -> [Id; 10] {
    let h = vector::scale(arena, m, c);
    let c2 = vector::dot(arena, c, c);
    let entry = |arena: &mut Arena, i: usize, j: usize| {
        let cc = arena.mul(c[i], c[j]);
        let mut terms = vec![(inertia[i][j], 1.0), (arena.mul(m, cc), -1.0)];
        if i == j {
            terms.push((arena.mul(m, c2), 1.0));
        }
        arena.linear_combination(&terms)
    };
    let pairs = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];
    let j = pairs.map(|(a, b)| entry(arena, a, b));
    [m, h[0], h[1], h[2], j[0], j[1], j[2], j[3], j[4], j[5]]
}

fn body_doc(body: &str, k: usize) -> String {
    let what = match k {
        0 => "mass, kg".to_string(),
        1..=3 => format!("first moment m c_{}, kg m", ["x", "y", "z"][k - 1]),
        _ => format!(
            "inertia J_{} about the body frame's origin, kg m^2",
            ["xx", "xy", "xz", "yy", "yz", "zz"][k - 4]
        ),
    };
    format!("body `{body}`: {what}")
}

/// Per corner, the columns of `K`, `K l0` and `C`: the spring-damper's generalized force is
/// `-(K δ + C δ̇) ∂z/∂q` with `δ = l0 - (z - h)` (paper eqs 15-18), that is
/// `K (z - h) g - (K l0) g + C (ż - ḣ) g` for `g = ∂z/∂q`.
#[allow(clippy::too_many_arguments)]
fn suspension_columns(
    model: &Model,
    kin: &Kinematics,
    arena: &mut Arena,
    params: &mut Parameters,
    dof: usize,
    columns: &mut [Vec<Id>],
    names: &mut Vec<String>,
    docs: &mut Vec<String>,
    standard: &mut Vec<Id>,
) {
    let coordinates: Vec<Symbol> = (0..dof).map(Symbol::Coordinate).collect();
    for (i, (corner, &z)) in model.corners.iter().zip(&kin.corner_heights).enumerate() {
        let g = gradient(arena, z, &coordinates);
        let road = arena.symbol(Symbol::Road(i));
        let road_rate = arena.symbol(Symbol::RoadRate(i));
        let rates: Vec<Id> = (0..dof)
            .map(|j| {
                let qd = arena.symbol(Symbol::Speed(j));
                arena.mul(g[j], qd)
            })
            .collect();
        let z_rate = arena.sum(&rates);
        let compression = arena.sub(z, road);
        let closing = arena.sub(z_rate, road_rate);
        for (row, &gj) in columns.iter_mut().zip(&g) {
            let spring = arena.mul(compression, gj);
            let length = arena.neg(gj);
            let damper = arena.mul(closing, gj);
            row.extend([spring, length, damper]);
        }
        let name = &corner.name;
        let k = params.scalar(arena, &format!("{name}_stiffness"), corner.stiffness, "");
        let l0 = params.scalar(
            arena,
            &format!("{name}_free_length"),
            corner.free_length,
            "",
        );
        let c = params.scalar(arena, &format!("{name}_damping"), corner.damping, "");
        standard.extend([k, arena.mul(k, l0), c]);
        for (suffix, what) in [
            ("k", "stiffness K, N/m"),
            ("k_l0", "stiffness times free length K l0, N"),
            ("c", "damping C, N s/m"),
        ] {
            names.push(format!("{name}_{suffix}"));
            docs.push(format!("corner `{name}`: {what}"));
        }
    }
}

/// Per arm joint, the columns of its armature, viscous damping and Coulomb friction:
/// `multiplier² qdd`, `multiplier² qd` and `multiplier tanh(multiplier qd / v_s)` on its
/// coordinate's row.
fn drive_columns(
    model: &Model,
    kin: &Kinematics,
    arena: &mut Arena,
    columns: &mut [Vec<Id>],
    names: &mut Vec<String>,
    docs: &mut Vec<String>,
    standard: &mut Vec<Id>,
) {
    let zero = arena.zero();
    for (a, arm) in model.arms.iter().enumerate() {
        for (j, joint) in arm.joints.iter().enumerate() {
            let Some(tree_joint) = kin.tree[kin.joint_frames[a][j]].joint.as_ref() else {
                continue;
            };
            let m = tree_joint.multiplier;
            let c = tree_joint.coordinate;
            let qdd = arena.symbol(Symbol::Acceleration(c));
            let scaled = arena.scale(tree_joint.rate, 1.0 / model.friction_smoothing);
            let sign = arena.tanh(scaled);
            let entries = [
                arena.scale(qdd, m * m),
                arena.scale(tree_joint.rate, m),
                arena.scale(sign, m),
            ];
            for (row_index, row) in columns.iter_mut().enumerate() {
                row.extend(entries.map(|e| if row_index == c { e } else { zero }));
            }
            standard.extend(tree_joint.drive_train);
            let name = format!("{}_{}", arm.name, joint.name);
            for (suffix, what) in [
                ("armature", "armature, kg m^2 or kg"),
                ("damping", "viscous damping, N m s/rad or N s/m"),
                ("friction", "Coulomb friction, N m or N"),
            ] {
                names.push(format!("{name}_{suffix}"));
                docs.push(format!("joint `{name}`: {what}"));
            }
        }
    }
}

/// Whether `id` depends on a placeholder symbol.
fn mentions_placeholder(arena: &Arena, id: Id) -> bool {
    let mut stack = vec![id];
    let mut seen = std::collections::HashSet::new();
    while let Some(x) = stack.pop() {
        if !seen.insert(x) {
            continue;
        }
        if let crate::expr::Node::Symbol(Symbol::Param(i)) = arena.node(x)
            && *i >= PLACEHOLDER
        {
            return true;
        }
        arena.for_each_operand(x, |o| stack.push(o));
    }
    false
}
