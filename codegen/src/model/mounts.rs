//! Where each arm is mounted, once every arm and the platform are read: on the platform at its
//! `mount`, on the link of an earlier arm (`on = { arm, joint }`, which makes the model a
//! kinematic tree), or, with no `mount` at all, where the platform's URDF file places the arm's
//! base link. Also the platform read from a URDF file, which needs the arms to know where the
//! platform's body ends.

use std::collections::{BTreeMap, HashSet};
use std::ops::Range;
use std::path::{Path, PathBuf};

use toml::Spanned;

use super::{
    Arm, Carrier, Located, RawCarrier, RawPlatformUrdf, UrdfBase, Vec3, fail, mat_mul, mat_vec,
};
use crate::urdf_platform::PlatformBody;

/// What an arm's table says of where it goes, kept until every arm is read.
pub(super) struct ArmPlacement {
    /// The arm's name in the model file, where errors about its mount point.
    pub name_span: Range<usize>,
    /// Whether the table gives a `mount`.
    pub mount_given: bool,
    /// The carrying arm's link, as written.
    pub on: Option<Spanned<RawCarrier>>,
    /// The URDF file and base link of an arm read from one.
    pub urdf: Option<UrdfArm>,
}

/// The URDF source of an arm.
pub(super) struct UrdfArm {
    /// The file, joined to the model file's folder.
    pub path: PathBuf,
    /// The file as the model file names it.
    pub display: String,
    /// The base link.
    pub base: String,
    /// The `urdf` table, where errors about it point.
    pub span: Range<usize>,
    /// The moving joints the import left out, warned about once the whole model is read.
    pub left_out: crate::urdf::LeftOut,
    /// The mass of the base link, when the model file does not say what becomes of it.
    pub unstated_base_mass: Option<f64>,
}

/// A platform read from a URDF link: its body, its file and where the link's frame is.
pub(super) struct UrdfPlatform {
    /// The body, in the platform link's frame.
    pub body: PlatformBody,
    /// The file, joined to the model file's folder.
    pub path: PathBuf,
    /// What the model keeps of it.
    pub base: UrdfBase,
    /// The platform's `urdf` key, where errors about it point.
    pub span: Range<usize>,
}

impl UrdfPlatform {
    /// The placement of a link of the body in the platform frame (at the CM).
    pub(super) fn placement(&self, link: &str) -> Option<(super::Mat3, Vec3)> {
        let (rotation, position) = self.body.placement(link)?;
        let origin = self.base.origin;
        Some((rotation, std::array::from_fn(|i| position[i] + origin[i])))
    }
}

/// The platform's body from `raw`, which stops at the joints the arms read from the same file
/// move (that no link is in two bodies is checked for the whole model by
/// [`super::ownership::check`]).
pub(super) fn urdf_platform(
    raw: Spanned<RawPlatformUrdf>,
    dir: &Path,
    arms: &[Arm],
    placements: &[ArmPlacement],
    warnings: &mut Vec<Located>,
) -> Result<UrdfPlatform, Located> {
    let span = raw.span();
    let RawPlatformUrdf { file, link } = raw.into_inner();
    let path = dir.join(&file);
    let mut moved: HashSet<String> = HashSet::new();
    let mut locked = BTreeMap::new();
    for (arm, placement) in arms.iter().zip(placements) {
        if !placement
            .urdf
            .as_ref()
            .is_some_and(|u| same_file(&u.path, &path))
        {
            continue;
        }
        for joint in &arm.joints {
            moved.insert(
                joint
                    .urdf_name
                    .clone()
                    .unwrap_or_else(|| joint.name.clone()),
            );
        }
        locked.extend(arm.locked.iter().cloned());
    }
    let body = crate::urdf_platform::body(&path, &file, &link, &moved, &locked)
        .or_else(|message| fail(span.clone(), message))?;
    warnings.extend(body.warnings.iter().map(|message| Located {
        span: span.clone(),
        message: message.clone(),
    }));
    let origin = body.body.com.map(|c| -c);
    let base = UrdfBase {
        file,
        link,
        origin,
        held: body.held.clone(),
    };
    Ok(UrdfPlatform {
        body,
        path,
        base,
        span,
    })
}

/// Every arm's mount: the carrier link of `on`, or the platform's URDF body for an arm that
/// gives no `mount`.
pub(super) fn place_arms(
    arms: &mut [Arm],
    placements: Vec<ArmPlacement>,
    platform: Option<&UrdfPlatform>,
    has_platform: bool,
) -> Result<(), Located> {
    for (index, placement) in placements.into_iter().enumerate() {
        match (&placement.on, placement.mount_given) {
            (Some(on), _) => carry(arms, index, on)?,
            (None, true) => {}
            (None, false) => on_platform(&mut arms[index], &placement, platform, has_platform)?,
        }
    }
    Ok(())
}

/// Mounts arm `index` on the link `on` names, of an arm before it.
fn carry(arms: &mut [Arm], index: usize, on: &Spanned<RawCarrier>) -> Result<(), Located> {
    let span = on.span();
    let RawCarrier { arm, joint, link } = on.get_ref();
    let name = arms[index].name.clone();
    let Some(carrier) = arms.iter().position(|a| &a.name == arm) else {
        let known: Vec<&str> = arms.iter().map(|a| a.name.as_str()).collect();
        return fail(
            span,
            format!(
                "arm `{name}` is mounted on arm `{arm}`, and the model has no such arm; it has {}",
                known.join(", ")
            ),
        );
    };
    if carrier == index {
        return fail(span, format!("arm `{name}` is mounted on itself"));
    }
    if carrier > index {
        return fail(
            span,
            format!(
                "arm `{name}` is mounted on arm `{arm}`, which comes after it: list the carrying arm first (coordinates are numbered parents before children, and a loop of mounts is no tree)"
            ),
        );
    }
    let carrying = &arms[carrier];
    let (joint, placement) = match (joint, link) {
        (Some(joint), None) => {
            let Some(j) = carrying.joints.iter().position(|j| &j.name == joint) else {
                let known: Vec<&str> = carrying.joints.iter().map(|j| j.name.as_str()).collect();
                return fail(
                    span,
                    format!(
                        "arm `{arm}` has no joint `{joint}` to mount arm `{name}` on; it has {}",
                        known.join(", ")
                    ),
                );
            };
            (j, (super::IDENTITY, [0.0; 3]))
        }
        (None, Some(link)) => {
            let joints: Vec<&str> = carrying.joints.iter().map(|j| j.name.as_str()).collect();
            if carrying.urdf_links.is_empty() {
                let suggested = crate::diagnostic::nearest(link, joints.iter().copied())
                    .or(joints.last().copied())
                    .unwrap_or_default();
                return fail(
                    span,
                    format!(
                        "arm `{arm}` is written with [[arm.joint]] tables, not read from a URDF file, so it has no link `{link}`: name the link by the joint that moves it, as `on = {{ arm = \"{arm}\", joint = \"{suggested}\" }}` (its joints: {})",
                        joints.join(", ")
                    ),
                );
            }
            let Some(at) = carrying.urdf_links.iter().find(|l| &l.name == link) else {
                let nearest = crate::diagnostic::nearest(
                    link,
                    carrying.urdf_links.iter().map(|l| l.name.as_str()),
                )
                .map(|n| format!(" (did you mean `{n}`?)"))
                .unwrap_or_default();
                return fail(
                    span,
                    format!(
                        "the URDF tree of arm `{arm}` has no link `{link}` to mount arm `{name}` on{nearest}"
                    ),
                );
            };
            let Some(j) = at.joint else {
                return fail(
                    span,
                    format!(
                        "link `{link}` is fixed to the base of arm `{arm}`, which no joint moves: mount arm `{name}` where that base is instead"
                    ),
                );
            };
            (j, (at.rotation, at.position))
        }
        _ => {
            return fail(
                span,
                "`on` names the carrying link by the `joint` that moves it or by its URDF `link`: one of them",
            );
        }
    };
    let carried = &mut arms[index];
    let (rotation, position) = placement;
    let moved = mat_vec(&rotation, &carried.mount);
    carried.mount = std::array::from_fn(|i| position[i] + moved[i]);
    carried.mount_rotation = mat_mul(&rotation, &carried.mount_rotation);
    carried.carrier = Some(Carrier {
        arm: carrier,
        joint,
    });
    Ok(())
}

/// Mounts `arm`, which gives no `mount`, where the platform's URDF body has its base link.
fn on_platform(
    arm: &mut Arm,
    placement: &ArmPlacement,
    platform: Option<&UrdfPlatform>,
    has_platform: bool,
) -> Result<(), Located> {
    let missing = || {
        let on_what = match (platform, has_platform) {
            (Some(p), _) => format!(
                "on the platform; only an arm read from the platform's URDF file {} can leave it out, to stand where that file places its base link",
                p.base.file
            ),
            (None, true) => "on the platform (`mount = [x, y, z]`, m, in the platform's frame at its centre of mass)".to_string(),
            (None, false) => "on the ground (`mount = [x, y, z]`, m, in the inertial frame)".to_string(),
        };
        fail(
            placement.name_span.clone(),
            format!(
                "arm `{}` has no `mount`: give its mount point {on_what}, or `on = {{ arm, joint }}` for a link of another arm",
                arm.name
            ),
        )
    };
    let (Some(platform), Some(source)) = (platform, placement.urdf.as_ref()) else {
        return missing();
    };
    if !same_file(&source.path, &platform.path) {
        return missing();
    }
    let Some((rotation, position)) = platform.placement(&source.base) else {
        return fail(
            source.span.clone(),
            format!(
                "the base link `{}` of arm `{}` is not rigid to the platform link `{}`: an arm without a `mount` starts on the platform's body",
                source.base, arm.name, platform.base.link
            ),
        );
    };
    arm.mount = position;
    arm.mount_rotation = rotation;
    Ok(())
}

/// Whether two paths name one file (the same file under two spellings counts once).
pub(super) fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}
