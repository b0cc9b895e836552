//! The values of a model file, each checked where it is written: names, numbers of a physical
//! size, vectors, inertias, Euler orders and rotations.

use super::*;
use crate::naming::RUST_KEYWORDS;

pub(super) fn identifier(value: &Spanned<String>, what: &str) -> Result<String, Located> {
    check_identifier(value.get_ref(), value.span(), what)?;
    Ok(value.get_ref().clone())
}

pub(super) fn check_identifier(name: &str, span: Range<usize>, what: &str) -> Result<(), Located> {
    if !is_snake_case(name) {
        return fail(
            span,
            format!(
                "{what} `{name}` must be snake_case: lower-case letters and digits in words joined by single underscores, starting with a letter (like `front_left`)"
            ),
        );
    }
    if RUST_KEYWORDS.contains(&name) {
        return fail(
            span,
            format!("{what} `{name}` is a Rust keyword; choose another name"),
        );
    }
    Ok(())
}

/// The model name names a module of the generated crate and, in CamelCase, the model's type
/// in that module, which must not be a type the module also uses.
pub(super) fn check_model_name(value: &Spanned<String>) -> Result<String, Located> {
    let name = identifier(value, "model name")?;
    if RESERVED_MODEL_NAMES.contains(&name.as_str()) {
        let type_name = crate::naming::camel_case(&name);
        return fail(
            value.span(),
            format!(
                "model name `{name}` would name the model's type `{type_name}`, which the generated code already uses; choose another name"
            ),
        );
    }
    Ok(name)
}

/// Model names whose CamelCase is a type or trait the generated code names (`Params`, the
/// derives, `Option`, the traits a crate of its own re-exports beside the model's items), or
/// whose module would hide a crate of the standard library.
pub(super) const RESERVED_MODEL_NAMES: &[&str] = &[
    "params",
    // The traits a crate of its own re-exports at its root beside the model's items.
    "dynamics",
    "kinematics",
    "linearization",
    "parameters",
    "model_visitor",
    "default",
    "clone",
    "copy",
    "debug",
    "partial_eq",
    "eq",
    "option",
    "some",
    "none",
    "std",
    "core",
    "alloc",
];

pub(super) fn finite(value: &Spanned<f64>, what: &str) -> Result<f64, Located> {
    let v = *value.get_ref();
    if !v.is_finite() {
        return fail(
            value.span(),
            format!("{what} must be a finite number, got {v}"),
        );
    }
    Ok(v)
}

pub(super) fn positive(value: &Spanned<f64>, what: &str) -> Result<f64, Located> {
    let v = finite(value, what)?;
    if v <= 0.0 {
        return fail(value.span(), format!("{what} must be positive, got {v}"));
    }
    Ok(v)
}

/// The smallest `friction_smoothing`, rad/s or m/s: the slope of `f tanh(qd / v_s)` at rest is
/// `f / v_s`, and below this the friction is a step that no integrator resolves and whose
/// derivatives overflow.
pub const MIN_FRICTION_SMOOTHING: f64 = 1e-6;

pub(super) fn friction_smoothing(value: &Spanned<f64>) -> Result<f64, Located> {
    let v = positive(value, "friction_smoothing")?;
    if v < MIN_FRICTION_SMOOTHING {
        return fail(
            value.span(),
            format!(
                "friction_smoothing must be at least {MIN_FRICTION_SMOOTHING:e} rad/s (or m/s), got {v:e}: below it the friction's slope f / v_s is too steep to integrate or differentiate"
            ),
        );
    }
    Ok(v)
}

pub(super) fn non_negative(value: &Spanned<f64>, what: &str) -> Result<f64, Located> {
    let v = finite(value, what)?;
    if v < 0.0 {
        return fail(
            value.span(),
            format!("{what} must not be negative, got {v}"),
        );
    }
    Ok(v)
}

/// Three finite components, as a vector of the model must have.
pub(super) fn finite_vec(value: &RawVec3, what: &str) -> Result<Vec3, Located> {
    let components = value.get_ref();
    let Ok(v) = <Vec3>::try_from(components.as_slice()) else {
        return fail(
            value.span(),
            format!(
                "the {what} must have 3 components (x, y, z), got {}",
                components.len()
            ),
        );
    };
    if v.iter().any(|c| !c.is_finite()) {
        return fail(
            value.span(),
            format!("every component of the {what} must be a finite number"),
        );
    }
    Ok(v)
}

/// A 3 x 3 matrix, row by row.
pub(super) fn mat3(value: &RawMat3, what: &str) -> Result<Mat3, Located> {
    let rows = value.get_ref();
    let shape_error = || {
        let shape: Vec<String> = rows.iter().map(|r| r.len().to_string()).collect();
        fail(
            value.span(),
            format!(
                "the {what} must be a 3 x 3 matrix (three rows of three numbers), got {} rows of [{}] numbers",
                rows.len(),
                shape.join(", ")
            ),
        )
    };
    if rows.len() != 3 || rows.iter().any(|r| r.len() != 3) {
        return shape_error();
    }
    Ok(std::array::from_fn(|i| std::array::from_fn(|j| rows[i][j])))
}

/// An inertia of the model file: finite, symmetric, positive semi-definite. One whose principal
/// moments break the triangle inequality (a lumped value, such as a published arm's link that
/// gives only the moment about its axis) is taken with a warning: no rigid body has it, but the
/// equations are as well defined as with any other.
pub(super) fn inertia(value: &RawMat3, warnings: &mut Vec<Located>) -> Result<Mat3, Located> {
    let m = mat3(value, "inertia")?;
    match inertia_problem(&m) {
        Some(problem @ InertiaProblem::Triangle(_)) => warnings.push(Located {
            span: value.span(),
            message: format!("{problem}; used as given"),
        }),
        Some(problem) => return fail(value.span(), problem.to_string()),
        None => {}
    }
    Ok(m)
}

pub(super) fn euler_order(value: &Spanned<String>) -> Result<EulerOrder, Located> {
    let text = value.get_ref();
    let axes: Option<Vec<Axis>> = text
        .chars()
        .map(|c| match c {
            'x' => Some(Axis::X),
            'y' => Some(Axis::Y),
            'z' => Some(Axis::Z),
            _ => None,
        })
        .collect();
    match axes.as_deref() {
        Some(&[a, b, c]) if a != b && b != c => Ok(EulerOrder([a, b, c])),
        _ => fail(
            value.span(),
            format!(
                "unsupported Euler order `{text}`: expected three of x, y, z with no axis twice in a row, such as \"zxy\""
            ),
        ),
    }
}

/// The rotation `Rz(yaw) Ry(pitch) Rx(roll)` of URDF's roll-pitch-yaw ([`crate::rigid::rpy`]),
/// identity when absent.
pub(super) fn rotation(rpy: Option<&RawVec3>) -> Result<Mat3, Located> {
    let Some(rpy) = rpy else { return Ok(IDENTITY) };
    let [r, p, y] = finite_vec(rpy, "roll-pitch-yaw")?;
    if let Some(a) = [r, p, y].into_iter().find(|a| a.abs() > MAX_ANGLE) {
        return fail(
            rpy.span(),
            format!(
                "the roll-pitch-yaw angle {a} rad is out of range: angles must lie within ±{MAX_ANGLE:.4} rad (±4π)"
            ),
        );
    }
    Ok(crate::rigid::rpy(&[r, p, y]))
}
