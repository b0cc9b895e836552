//! The platform from URDF (`[platform] urdf = { file, link }`): the mass, centre of mass and
//! inertia of one link of a robot's file and of everything rigid to it, which is what the
//! robot's own file says of its base.
//!
//! The walk starts at the platform link and goes down the tree. Fixed joints attach their
//! links; so do the moving joints that no arm of the model moves (a mobile base's wheels,
//! casters and suspension joints, which are the road contact, never coordinates): each is held
//! at zero, or at the value an arm's `locked` gives it, and its link merges into the platform
//! as Pinocchio merges a fixed joint's. The walk stops at the joints an arm moves (a coordinate,
//! or a joint that follows one): what lies beyond them is that arm's.

use std::collections::{BTreeMap, HashSet};
use std::path::Path;

use crate::rigid::{IDENTITY, Link, Mat3, Vec3};
use crate::urdf::{self, Source};

/// The rigid body a URDF link and what is rigid to it make, in that link's frame.
#[derive(Clone, Debug, PartialEq)]
pub struct PlatformBody {
    /// Mass, centre of mass and inertia about it, in the platform link's frame.
    pub body: Link,
    /// Every link of the body, with its frame's placement (rotation, origin) in the platform
    /// link's frame: where a corner's upper point or an arm's base link is.
    pub links: Vec<(String, Mat3, Vec3)>,
    /// The moving joints the platform holds rigid (wheels, casters), by URDF name.
    pub held: Vec<String>,
    /// What the user should know of the links (as for arms: inertias that break the triangle
    /// inequality).
    pub warnings: Vec<String>,
}

impl PlatformBody {
    /// The placement of link `name` in the platform link's frame, if it is part of the body.
    pub fn placement(&self, name: &str) -> Option<(Mat3, Vec3)> {
        self.links
            .iter()
            .find(|(n, _, _)| n == name)
            .map(|(_, r, p)| (*r, *p))
    }
}

/// The body of link `link` of `file` (`display` as the model file names it) and everything rigid
/// to it; `moved` names the URDF joints that arms move, where the walk stops, and `locked` the
/// values arms hold joints at.
pub fn body(
    file: &Path,
    display: &str,
    link: &str,
    moved: &HashSet<String>,
    locked: &BTreeMap<String, f64>,
) -> Result<PlatformBody, String> {
    let (text, robot) = urdf::read(file, display)?;
    let source = Source {
        file: display,
        text: &text,
    };
    urdf::link(&robot, link)?;
    check_not_moved(&robot, link, &source)?;
    let mut out = PlatformBody {
        body: Link {
            mass: 0.0,
            com: [0.0; 3],
            inertia: [[0.0; 3]; 3],
        },
        links: Vec::new(),
        held: Vec::new(),
        warnings: Vec::new(),
    };
    let mut stack: Vec<(&str, (Mat3, Vec3))> = vec![(link, (IDENTITY, [0.0; 3]))];
    while let Some((name, at)) = stack.pop() {
        if out.links.len() > robot.links.len() {
            return Err(format!("{display}: the URDF joints form a loop"));
        }
        let here = urdf::link(&robot, name)?;
        urdf::check_inertial(here, &source, urdf::Merged::Yes, &mut out.warnings)?;
        let (mass, com, inertia) = urdf::inertial(here);
        urdf::merge(&mut out.body, &at, mass, com, inertia);
        out.links.push((name.to_string(), at.0, at.1));
        // Children in reverse so that they are taken in the file's order.
        for joint in robot.joints.iter().rev().filter(|j| j.parent.link == name) {
            if moved.contains(&joint.name) {
                continue;
            }
            let value = match joint.joint_type {
                urdf_rs::JointType::Fixed => 0.0,
                _ if urdf::is_moving(joint) => {
                    out.held.push(joint.name.clone());
                    locked.get(&joint.name).copied().unwrap_or(0.0)
                }
                ref other => {
                    return Err(format!(
                        "{}: joint `{}` below the platform link `{link}` is {}: the platform is one rigid body, whose moving joints (wheels, casters) are held at zero; only revolute, continuous, prismatic and fixed joints can be",
                        source.at("joint", &joint.name),
                        joint.name,
                        format!("{other:?}").to_lowercase()
                    ));
                }
            };
            urdf::finite(&joint.origin.xyz.0, || {
                format!("the origin xyz of joint `{}`", joint.name)
            })?;
            urdf::angles(&joint.origin.rpy.0, || {
                format!("the origin rpy of joint `{}`", joint.name)
            })?;
            let placed = urdf::compose(&at, &(urdf::rpy(&joint.origin.rpy.0), joint.origin.xyz.0));
            let moved_by = urdf::motion(joint, value)?;
            stack.push((&joint.child.link, urdf::compose(&placed, &moved_by)));
        }
    }
    out.held.sort();
    if out.body.mass <= 0.0 {
        return Err(format!(
            "the platform link `{link}` of {display} and the links rigid to it have no mass: a platform needs one"
        ));
    }
    urdf::check_body(
        &out.body,
        &format!("the platform link `{link}` of {display} with the links rigid to it"),
    )?;
    Ok(out)
}

/// The platform link hangs from the file's root by fixed joints only: a link that a joint moves
/// is part of something that moves on the platform, not the platform.
fn check_not_moved(robot: &urdf_rs::Robot, link: &str, source: &Source) -> Result<(), String> {
    let mut current = link;
    for _ in 0..=robot.joints.len() {
        let Some(joint) = robot.joints.iter().find(|j| j.child.link == current) else {
            return Ok(());
        };
        if joint.joint_type != urdf_rs::JointType::Fixed {
            return Err(format!(
                "{}: the platform link `{link}` is moved by joint `{}` ({}): the platform is the rigid body a robot's tree starts from; name the link above that joint",
                source.at("joint", &joint.name),
                joint.name,
                format!("{:?}", joint.joint_type).to_lowercase()
            ));
        }
        current = &joint.parent.link;
    }
    Err("the URDF joints form a loop".into())
}
