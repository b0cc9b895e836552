//! Arms from URDF: the serial chain between two links of a URDF file as our joints and links.
//!
//! Each moving joint (revolute, continuous, prismatic) becomes a [`Joint`] with its origin and
//! axis; the link it moves takes the child link's inertial (rotated into the link frame). Fixed
//! joints disappear: the links they attach merge into the moving link before them (masses, centres
//! of mass and inertias combined by the parallel-axis theorem), and their transforms fold into the
//! origin of the next moving joint.

use std::path::Path;

use crate::model::{IDENTITY, Joint, JointKind, Link, LinkPlacement, Mat3, Vec3};

/// What the URDF chain became, with notes on what was dropped.
pub struct Chain {
    /// The moving joints from the base outwards.
    pub joints: Vec<Joint>,
    /// Every link of the chain, base included, placed in the frame of the body it became part
    /// of.
    pub links: Vec<LinkPlacement>,
    /// What was ignored or changed, for the user.
    pub warnings: Vec<String>,
}

/// The chain of `file` from link `base` to link `tip`.
pub fn chain(file: &Path, base: &str, tip: &str) -> Result<Chain, String> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| format!("cannot read the URDF file {}: {e}", file.display()))?;
    let text =
        crate::urdf_text::dynamics_only(&text).map_err(|e| format!("{}:{e}", file.display()))?;
    let robot = urdf_rs::read_from_string(&text)
        .map_err(|e| format!("{} is not a valid URDF file: {e}", file.display()))?;
    check_tree(&robot)?;
    let path = joints_between(&robot, base, tip)?;
    let mut warnings = Vec::new();
    let base_link = link(&robot, base)?;
    if base_link.inertial.mass.value > 0.0 {
        warnings.push(format!("the mass of the URDF base link `{base}` is ignored: it is part of what the arm is mounted on"));
    }
    let mut joints: Vec<Joint> = Vec::new();
    let mut links = vec![LinkPlacement {
        name: base.to_string(),
        joint: None,
        position: [0.0; 3],
        rotation: IDENTITY,
    }];
    // The transform from the frame of the last moving link (or the mount) to the current link.
    let mut pending = (IDENTITY, [0.0; 3]);
    for &joint in &path {
        finite(&joint.origin.xyz.0, || {
            format!("the origin xyz of joint `{}`", joint.name)
        })?;
        finite(&joint.origin.rpy.0, || {
            format!("the origin rpy of joint `{}`", joint.name)
        })?;
        pending = compose(&pending, &(rpy(&joint.origin.rpy.0), joint.origin.xyz.0));
        let child = link(&robot, &joint.child.link)?;
        check_inertial(child)?;
        let (mass, com, inertia) = inertial(child);
        let kind = match &joint.joint_type {
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => JointKind::Revolute,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            urdf_rs::JointType::Fixed => {
                links.push(LinkPlacement {
                    name: child.name.clone(),
                    joint: joints.len().checked_sub(1),
                    position: pending.1,
                    rotation: pending.0,
                });
                match joints.last_mut() {
                    Some(last) => merge(&mut last.link, &pending, mass, com, inertia),
                    None if mass > 0.0 => warnings.push(format!(
                        "the mass of link `{}`, fixed to the URDF base, is ignored: it is part of what the arm is mounted on",
                        child.name
                    )),
                    None => {}
                }
                continue;
            }
            other => {
                return Err(format!(
                    "joint `{}` is {other:?}; only revolute, continuous, prismatic and fixed joints are supported",
                    joint.name
                ));
            }
        };
        // A massless link (a "virtual" link between the joints of a spherical hip) is fine when
        // the links beyond it carry inertia; a joint that moves none at all is found by the check
        // of the mass matrix at generation (codegen::check), at the line of the arm.
        joints.push(Joint {
            name: joint.name.clone(),
            kind,
            axis: normalized(joint)?,
            origin: pending.1,
            origin_rotation: pending.0,
            link: Link { mass, com, inertia },
        });
        pending = (IDENTITY, [0.0; 3]);
        links.push(LinkPlacement {
            name: child.name.clone(),
            joint: Some(joints.len() - 1),
            position: [0.0; 3],
            rotation: IDENTITY,
        });
    }
    if joints.is_empty() {
        return Err(format!(
            "the chain from `{base}` to `{tip}` has no moving joint"
        ));
    }
    let with_friction: Vec<&str> = path
        .iter()
        .filter(|j| {
            j.dynamics
                .as_ref()
                .is_some_and(|d| d.damping != 0.0 || d.friction != 0.0)
        })
        .map(|j| j.name.as_str())
        .collect();
    if !with_friction.is_empty() {
        warnings.push(format!(
            "the damping and friction of joints `{}` (<dynamics> in the URDF file) are ignored: the generated dynamics have no joint friction yet",
            with_friction.join("`, `")
        ));
    }
    Ok(Chain {
        joints,
        links,
        warnings,
    })
}

fn link<'a>(robot: &'a urdf_rs::Robot, name: &str) -> Result<&'a urdf_rs::Link, String> {
    robot
        .links
        .iter()
        .find(|l| l.name == name)
        .ok_or_else(|| format!("the URDF file has no link `{name}`"))
}

/// The joints from `base` to `tip`, in order, found by walking up from the tip.
fn joints_between<'a>(
    robot: &'a urdf_rs::Robot,
    base: &str,
    tip: &str,
) -> Result<Vec<&'a urdf_rs::Joint>, String> {
    link(robot, base)?;
    link(robot, tip)?;
    let mut path = Vec::new();
    let mut current = tip;
    while current != base {
        let joint = robot
            .joints
            .iter()
            .find(|j| j.child.link == current)
            .ok_or_else(|| format!("link `{tip}` is not below link `{base}` in the URDF tree"))?;
        if path.len() > robot.joints.len() {
            return Err("the URDF joints form a loop".into());
        }
        path.push(joint);
        current = &joint.parent.link;
    }
    path.reverse();
    Ok(path)
}

/// Mass, centre of mass and inertia about it, in the link's frame.
fn inertial(link: &urdf_rs::Link) -> (f64, Vec3, Mat3) {
    let i = &link.inertial;
    let m = &i.inertia;
    let principal = [
        [m.ixx, m.ixy, m.ixz],
        [m.ixy, m.iyy, m.iyz],
        [m.ixz, m.iyz, m.izz],
    ];
    let r = rpy(&i.origin.rpy.0);
    (i.mass.value, i.origin.xyz.0, rotate_inertia(&r, &principal))
}

/// Adds a body of `mass` at `com` with `inertia` (both in the frame `pending` maps into the
/// link's frame) to `link`.
fn merge(link: &mut Link, pending: &(Mat3, Vec3), mass: f64, com: Vec3, inertia: Mat3) {
    if mass == 0.0 {
        return;
    }
    let (r, p) = pending;
    let c2 = add(p, &mul(r, &com));
    let i2 = rotate_inertia(r, &inertia);
    let total = link.mass + mass;
    let c: Vec3 = std::array::from_fn(|k| (link.mass * link.com[k] + mass * c2[k]) / total);
    let shift = |m: f64, d: Vec3| -> Mat3 {
        let dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        std::array::from_fn(|i| {
            std::array::from_fn(|j| m * (if i == j { dd } else { 0.0 } - d[i] * d[j]))
        })
    };
    let d1 = std::array::from_fn(|k| link.com[k] - c[k]);
    let d2 = std::array::from_fn(|k| c2[k] - c[k]);
    let (s1, s2) = (shift(link.mass, d1), shift(mass, d2));
    link.inertia = std::array::from_fn(|i| {
        std::array::from_fn(|j| link.inertia[i][j] + s1[i][j] + i2[i][j] + s2[i][j])
    });
    link.mass = total;
    link.com = c;
}

fn normalized(joint: &urdf_rs::Joint) -> Result<Vec3, String> {
    let axis = joint.axis.xyz.0;
    finite(&axis, || format!("the axis of joint `{}`", joint.name))?;
    crate::model::unit_vector(axis)
        .map(|(unit, _)| unit)
        .ok_or_else(|| format!("the axis of joint `{}` is the zero vector", joint.name))
}

/// Every number of `values` finite; `what` names them for the error.
fn finite(values: &[f64], what: impl Fn() -> String) -> Result<(), String> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(v) => Err(format!("{} must be finite, got {v}", what())),
        None => Ok(()),
    }
}

/// The inertial element of `link` holds finite numbers and a mass that is not negative.
fn check_inertial(link: &urdf_rs::Link) -> Result<(), String> {
    let i = &link.inertial;
    let m = &i.inertia;
    let name = &link.name;
    finite(&[i.mass.value], || format!("the mass of link `{name}`"))?;
    if i.mass.value < 0.0 {
        return Err(format!(
            "the mass of link `{name}` is negative ({})",
            i.mass.value
        ));
    }
    finite(&i.origin.xyz.0, || {
        format!("the inertial origin xyz of link `{name}`")
    })?;
    finite(&i.origin.rpy.0, || {
        format!("the inertial origin rpy of link `{name}`")
    })?;
    finite(&[m.ixx, m.ixy, m.ixz, m.iyy, m.iyz, m.izz], || {
        format!("the inertia of link `{name}`")
    })
}

/// Each link is the child of at most one joint: a URDF file is a tree.
fn check_tree(robot: &urdf_rs::Robot) -> Result<(), String> {
    for link in &robot.links {
        let parents: Vec<&str> = robot
            .joints
            .iter()
            .filter(|j| j.child.link == link.name)
            .map(|j| j.name.as_str())
            .collect();
        if parents.len() > 1 {
            return Err(format!(
                "link `{}` is the child of {} joints (`{}`); in a URDF tree every link has one parent joint",
                link.name,
                parents.len(),
                parents.join("`, `")
            ));
        }
    }
    Ok(())
}

/// URDF's roll-pitch-yaw: `Rz(yaw) Ry(pitch) Rx(roll)`; exactly the identity for zero angles.
fn rpy(a: &[f64; 3]) -> Mat3 {
    if *a == [0.0; 3] {
        return IDENTITY;
    }
    let (sr, cr, sp, cp, sy, cy) = (
        a[0].sin(),
        a[0].cos(),
        a[1].sin(),
        a[1].cos(),
        a[2].sin(),
        a[2].cos(),
    );
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

fn mul(r: &Mat3, v: &Vec3) -> Vec3 {
    std::array::from_fn(|i| r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2])
}

fn add(a: &Vec3, b: &Vec3) -> Vec3 {
    std::array::from_fn(|i| a[i] + b[i])
}

/// `(R1, p1) ∘ (R2, p2) = (R1 R2, p1 + R1 p2)`, exact when either rotation is the identity.
fn compose(a: &(Mat3, Vec3), b: &(Mat3, Vec3)) -> (Mat3, Vec3) {
    let r = if a.0 == IDENTITY {
        b.0
    } else if b.0 == IDENTITY {
        a.0
    } else {
        std::array::from_fn(|i| {
            std::array::from_fn(|j| (0..3).map(|k| a.0[i][k] * b.0[k][j]).sum())
        })
    };
    let p = if a.0 == IDENTITY {
        add(&a.1, &b.1)
    } else {
        add(&a.1, &mul(&a.0, &b.1))
    };
    (r, p)
}

/// `R I Rᵀ`, exactly `I` for the identity.
fn rotate_inertia(r: &Mat3, i: &Mat3) -> Mat3 {
    if *r == IDENTITY {
        return *i;
    }
    std::array::from_fn(|a| {
        std::array::from_fn(|b| {
            (0..3)
                .map(|k| (0..3).map(|l| r[a][k] * i[k][l] * r[b][l]).sum::<f64>())
                .sum()
        })
    })
}
