//! Arms read from URDF files: the `urdf` table of an arm, its options, and the joints the
//! import gives, validated and named as the model file's own.

use super::*;
use crate::naming::RUST_KEYWORDS;

/// The URDF chain an arm names, its joints validated like the model file's own.
pub(super) fn urdf_joints(
    urdf: Spanned<RawUrdf>,
    dir: &Path,
    warnings: &mut Vec<Located>,
    has_platform: bool,
    of_platform: bool,
) -> Result<crate::urdf::Chain, Located> {
    let span = urdf.span();
    let RawUrdf {
        file,
        base,
        tip,
        tips,
        others,
        rename,
        locked,
        armature,
        base_mass,
    } = urdf.into_inner();
    let base_mass = match (of_platform, &base_mass) {
        (true, Some(value)) => {
            return fail(
                value.span(),
                "an arm without a `mount` stands on the platform's URDF body, which already holds its base link: `base_mass` has nothing to say (give a `mount` to place the arm yourself)",
            );
        }
        (true, None) => crate::urdf::BaseMass::OfPlatform,
        (false, _) => base_mass_of(base_mass.as_ref(), has_platform)?,
    };
    let tips = match (tip, tips) {
        (Some(tip), None) => vec![tip],
        (None, Some(tips)) if tips.is_empty() => {
            return fail(
                span,
                "`tips` is empty: name the links the tree reaches, or leave `tips` out for everything below `base`",
            );
        }
        (None, Some(tips)) => tips,
        (None, None) => Vec::new(),
        (Some(_), Some(_)) => {
            return fail(
                span,
                "a URDF arm names one `tip` or a list of `tips`, not both",
            );
        }
    };
    let others = match others.as_ref().map(|o| (o.get_ref().as_str(), o.span())) {
        None | Some(("left_out", _)) => crate::urdf::Others::LeftOut,
        Some(("locked", _)) => crate::urdf::Others::Locked,
        Some((other, span)) => {
            return fail(
                span,
                format!("unknown `others` `{other}`, expected \"left_out\" or \"locked\""),
            );
        }
    };
    let options = crate::urdf::Options {
        locked: &locked,
        base_mass,
        others,
    };
    let mut chain = crate::urdf::chain(&dir.join(&file), &file, &base, &tips, &options)
        .or_else(|message| fail(span.clone(), message))?;
    warnings.extend(chain.warnings.drain(..).map(|message| Located {
        span: span.clone(),
        message,
    }));
    for (joint, value) in &armature {
        let Some(j) = chain.joints.iter_mut().find(|j| &j.name == joint) else {
            return fail(
                span,
                format!(
                    "`armature` names `{joint}`, which is not a moving joint of the URDF chain"
                ),
            );
        };
        if !(value.is_finite() && *value >= 0.0) {
            return fail(
                span,
                format!(
                    "the armature of joint `{joint}` must be finite and not negative, got {value}"
                ),
            );
        }
        j.drive_train.armature = *value;
    }
    for (from, to) in &rename {
        if !chain.joints.iter().any(|j| &j.name == from) {
            return fail(
                span,
                format!("`rename` names `{from}`, which is not a moving joint of the URDF chain"),
            );
        }
        check_identifier(to, span.clone(), "renamed URDF joint")?;
    }
    // Vendors name joints as they like (`FR_hip_joint`, `J1`, `joint_8.0`): a name that is not
    // snake_case becomes one, unless the model file renames it.
    // Only the names the tool chose are worth a warning: a `rename` is the user's own choice.
    let mut mapped = Vec::new();
    for joint in &mut chain.joints {
        let name = match rename.get(&joint.name) {
            Some(to) => to.clone(),
            None if is_snake_case(&joint.name) && !RUST_KEYWORDS.contains(&joint.name.as_str()) => {
                continue;
            }
            None => {
                let name = snake_case_of(&joint.name);
                mapped.push(format!("`{}` as `{name}`", joint.name));
                name
            }
        };
        joint.name = name;
    }
    if !mapped.is_empty() {
        warnings.push(Located {
            span: span.clone(),
            message: format!(
                "URDF joints named as coordinates: {} (choose other names with `rename = {{ \"URDF name\" = \"name\" }}`)",
                mapped.join(", ")
            ),
        });
    }
    let mut names: Vec<&str> = Vec::new();
    for joint in &chain.joints {
        check_identifier(&joint.name, span.clone(), "URDF joint name")?;
        if names.contains(&joint.name.as_str()) {
            return fail(
                span,
                format!(
                    "joint name `{}` is used twice in the URDF chain (two URDF names map to it: give one another with `rename`)",
                    joint.name
                ),
            );
        }
        // The base body's parameters are `<arm>_base_mass`, ...: a joint of that name would
        // share them.
        if chain.base_body.is_some() && joint.name == "base" {
            return fail(
                span,
                "a joint named `base` would share its parameters with the base link that `base_mass = \"platform\"` adds: give it another name with `rename`",
            );
        }
        names.push(&joint.name);
    }
    // Each URDF link's inertia was checked on import (codegen::urdf), where the link can be
    // named; what merging them gives is the inertia of bodies that have them.
    Ok(chain)
}

/// The `base_mass` of a URDF arm; `"platform"` needs a platform to carry it.
pub(super) fn base_mass_of(
    value: Option<&Spanned<String>>,
    has_platform: bool,
) -> Result<crate::urdf::BaseMass, Located> {
    use crate::urdf::BaseMass;
    let Some(value) = value else {
        return Ok(BaseMass::Unstated);
    };
    match value.get_ref().as_str() {
        "platform" if has_platform => Ok(BaseMass::Platform),
        "platform" => fail(
            value.span(),
            "`base_mass = \"platform\"` needs a [platform] to carry the base link; on a fixed base the base link does not move (say `\"ignore\"`)",
        ),
        "ignore" => Ok(BaseMass::Ignore),
        other => fail(
            value.span(),
            format!("unknown `base_mass` `{other}`, expected \"platform\" or \"ignore\""),
        ),
    }
}
