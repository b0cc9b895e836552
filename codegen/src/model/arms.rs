//! The `[[arm]]` tables: joints written in the model file, and what each arm's table says of
//! where it goes (placed by [`super::mounts`] once every arm is read).

use super::*;
use crate::joint::PitchError;

impl RawArm {
    /// The arm, with the source span that names each of its joints and what [`mounts`] needs to
    /// place it (its mount comes from the platform's URDF body or a carrying arm's link).
    /// `platform_file` is the platform's URDF file, when it is read from one.
    pub(super) fn validate(
        self,
        warnings: &mut Vec<Located>,
        dir: &Path,
        has_platform: bool,
        platform_file: Option<&Path>,
    ) -> Result<(Arm, Vec<Range<usize>>, mounts::ArmPlacement), Located> {
        let name = identifier(&self.name, "arm name")?;
        let mount = match &self.mount {
            Some(mount) => finite_vec(mount, "mount point")?,
            None => [0.0; 3],
        };
        // Neither a mount nor a carrier, and of the platform's own file: the base link is part
        // of the platform's URDF body. (Any other arm without a mount is an error once the
        // arms are placed, which says what to give.)
        let of_platform_file = match (&self.urdf, platform_file) {
            (Some(urdf), Some(file)) => mounts::same_file(&dir.join(&urdf.get_ref().file), file),
            _ => false,
        };
        let of_platform = self.mount.is_none() && self.on.is_none() && of_platform_file;
        if let (None, None, Some(rpy)) = (&self.mount, &self.on, &self.mount_rpy) {
            let why = if of_platform {
                "an arm mounted where the platform's URDF file places its base link takes that link's orientation"
            } else {
                "the rotation is that of the mount frame: give the `mount` point too"
            };
            return fail(rpy.span(), format!("`mount_rpy` without a `mount`: {why}"));
        }
        let mount_rotation = rotation(self.mount_rpy.as_ref())?;
        let mut placement = mounts::ArmPlacement {
            name_span: self.name.span(),
            mount_given: self.mount.is_some(),
            on: self.on,
            urdf: None,
        };
        let mut urdf_links = Vec::new();
        let mut base_body = None;
        let mut locked = Vec::new();
        let mut held = Vec::new();
        let (joints, spans) = match (self.joints, self.urdf) {
            (Some(joints), None) => toml_joints(&name, joints, warnings)?,
            (None, Some(urdf)) => {
                let span = urdf.span();
                let (file, base) = (urdf.get_ref().file.clone(), urdf.get_ref().base.clone());
                let chain = urdf_joints(urdf, dir, warnings, has_platform, of_platform)?;
                placement.urdf = Some(mounts::UrdfArm {
                    path: dir.join(&file),
                    display: file,
                    base,
                    span: span.clone(),
                    left_out: chain.left_out,
                    unstated_base_mass: chain.unstated_base_mass,
                });
                urdf_links = chain.links;
                locked = chain.locked;
                held = chain.held;
                base_body = chain.base_body;
                let coordinates = chain
                    .joints
                    .iter()
                    .filter(|j| j.drive == Drive::Coordinate)
                    .count();
                (chain.joints, vec![span; coordinates])
            }
            (Some(joints), Some(_)) => {
                return fail(
                    joints.span(),
                    format!(
                        "arm `{name}` has both [[arm.joint]] tables and a `urdf` key; give one"
                    ),
                );
            }
            (None, None) => {
                return fail(
                    self.name.span(),
                    format!("arm `{name}` has no joints: add [[arm.joint]] tables or a `urdf` key"),
                );
            }
        };
        let arm = Arm {
            name,
            mount,
            mount_rotation,
            joints,
            urdf_links,
            base_body,
            locked,
            held,
            carrier: None,
        };
        Ok((arm, spans, placement))
    }
}

/// The joints an arm lists in the model file, with the spans of their names.
pub(super) fn toml_joints(
    arm: &str,
    joints: Spanned<Vec<RawJoint>>,
    warnings: &mut Vec<Located>,
) -> Result<(Vec<Joint>, Vec<Range<usize>>), Located> {
    let span = joints.span();
    let raw_joints = joints.into_inner();
    if raw_joints.is_empty() {
        return fail(span, format!("arm `{arm}` has no joints"));
    }
    let mut out: Vec<Joint> = Vec::with_capacity(raw_joints.len());
    let mut spans = Vec::with_capacity(raw_joints.len());
    for raw in raw_joints {
        let span = raw.name.span();
        let mut joint = raw.validate(warnings)?;
        joint.parent = out.len().checked_sub(1);
        if out.iter().any(|j| j.name == joint.name) {
            return fail(
                span,
                format!("joint name `{}` is used twice in arm `{arm}`", joint.name),
            );
        }
        out.push(joint);
        spans.push(span);
    }
    Ok((out, spans))
}

impl RawJoint {
    pub(super) fn validate(self, warnings: &mut Vec<Located>) -> Result<Joint, Located> {
        let pitch = match &self.pitch {
            Some(p) => Some(finite(p, "a helical joint's pitch")?),
            None => None,
        };
        let name = self.kind.get_ref().as_str();
        let kind = match JointKind::from_name(name, pitch) {
            Some(Ok(kind)) => kind,
            Some(Err(PitchError::Missing)) => {
                return fail(
                    self.kind.span(),
                    "a helical joint needs `pitch`: how far it moves along its axis per radian it turns, m/rad (a lead of 5 mm per turn is 0.005 / (2 pi) = 0.000796)",
                );
            }
            Some(Err(PitchError::NotHelical)) => {
                let span = self.pitch.as_ref().map_or(self.kind.span(), |p| p.span());
                return fail(
                    span,
                    format!(
                        "`pitch` is for a helical joint; a {name} joint has none (write `kind = \"helical\"` for a lead screw)"
                    ),
                );
            }
            None => {
                return fail(
                    self.kind.span(),
                    format!(
                        "unknown joint kind `{name}`, expected {}",
                        JointKind::SPELLINGS
                    ),
                );
            }
        };
        let axis = finite_vec(&self.axis, "joint axis")?;
        let Some((unit, length)) = unit_vector(axis) else {
            return fail(
                self.axis.span(),
                "the joint axis must not be the zero vector",
            );
        };
        if (length - 1.0).abs() > 1e-12 {
            warnings.push(Located {
                span: self.axis.span(),
                message: format!(
                    "the joint axis {axis:?} is not of unit length; normalized to {unit:?}"
                ),
            });
        }
        Ok(Joint {
            name: identifier(&self.name, "joint name")?,
            kind,
            axis: unit,
            origin: finite_vec(&self.origin, "joint origin")?,
            origin_rotation: rotation(self.origin_rpy.as_ref())?,
            link: Link {
                mass: non_negative(&self.link.mass, "link mass")?,
                com: finite_vec(&self.link.com, "link centre of mass")?,
                inertia: inertia(&self.link.inertia, warnings)?,
            },
            parent: None,
            drive: Drive::Coordinate,
            urdf_name: None,
            drive_train: DriveTrain {
                armature: optional_non_negative(self.armature.as_ref(), "armature")?,
                damping: optional_non_negative(self.damping.as_ref(), "joint damping")?,
                friction: optional_non_negative(self.friction.as_ref(), "joint friction")?,
            },
        })
    }
}

/// An optional value of the model file that must not be negative; zero when absent.
pub(super) fn optional_non_negative(
    value: Option<&Spanned<f64>>,
    what: &str,
) -> Result<f64, Located> {
    value.map_or(Ok(0.0), |v| non_negative(v, what))
}
