//! The platform from URDF (`[platform] urdf = { file, link }`): the mass, centre of mass and
//! inertia of one link of a robot's file and of everything rigid to it, which is what the
//! robot's own file says of its base.
//!
//! The walk starts at the platform link and goes down the tree, then up through the fixed joints
//! it hangs from (a `base_footprint` below `base_link`: the body is the same whichever of its
//! links names it), and down again from each link above into its other branches. Fixed joints
//! attach their links; so do the moving joints that no arm of the model moves (a mobile base's
//! wheels, casters and suspension joints, which are the road contact, never coordinates): each is
//! held at zero, or at the value an arm's `locked` gives it, and its link merges into the
//! platform as Pinocchio merges a fixed joint's. The walk stops at the joints an arm moves (a
//! coordinate, or a joint that follows one): what lies beyond them is that arm's. Going up, it
//! stops at a floating joint (a `world` link's): that joint's motion is what the platform's six
//! coordinates are.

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
    /// The name of every link of the file, the body's or not, for errors that name a link.
    pub file_links: Vec<String>,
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
    let above = rigid_ancestors(&robot, link, &source)?;
    let mut out = PlatformBody {
        body: Link {
            mass: 0.0,
            com: [0.0; 3],
            inertia: [[0.0; 3]; 3],
        },
        links: Vec::new(),
        held: Vec::new(),
        file_links: robot.links.iter().map(|l| l.name.clone()).collect(),
        warnings: Vec::new(),
    };
    let walk = Walk {
        robot: &robot,
        source,
        platform_link: link,
        moved,
        locked,
    };
    // The named link's own subtree first, in its frame exactly; then each link above it, placed
    // through the inverse of the fixed joint below it, with its other branches.
    walk.down(&mut out, link, (IDENTITY, [0.0; 3]), None)?;
    let mut at = (IDENTITY, [0.0; 3]);
    for joint in above {
        let origin = (crate::rigid::rpy(&joint.origin.rpy.0), joint.origin.xyz.0);
        at = urdf::compose(&at, &inverse(&origin));
        walk.down(&mut out, &joint.parent.link, at, Some(&joint.name))?;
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

/// What the walk over the platform's body needs of the file and the model.
struct Walk<'a> {
    robot: &'a urdf_rs::Robot,
    source: Source<'a>,
    platform_link: &'a str,
    moved: &'a HashSet<String>,
    locked: &'a BTreeMap<String, f64>,
}

impl Walk<'_> {
    /// Merges link `from`, at `at` in the platform link's frame, and everything rigid to it
    /// below it, into `out`; `skip` is the joint the walk came up through, whose child is in
    /// already.
    fn down(
        &self,
        out: &mut PlatformBody,
        from: &str,
        at: (Mat3, Vec3),
        skip: Option<&str>,
    ) -> Result<(), String> {
        let (robot, source, link) = (self.robot, &self.source, self.platform_link);
        let mut stack: Vec<(&str, (Mat3, Vec3))> = vec![(from, at)];
        while let Some((name, at)) = stack.pop() {
            if out.links.len() > robot.links.len() {
                return Err(format!("{}: the URDF joints form a loop", source.file));
            }
            let here = urdf::link(robot, name)?;
            urdf::check_inertial(here, source, urdf::Merged::Yes, &mut out.warnings)?;
            let (mass, com, inertia) = urdf::inertial(here);
            urdf::merge(&mut out.body, &at, mass, com, inertia);
            out.links.push((name.to_string(), at.0, at.1));
            // Children in reverse so that they are taken in the file's order.
            for joint in robot.joints.iter().rev().filter(|j| j.parent.link == name) {
                if self.moved.contains(&joint.name) || skip == Some(joint.name.as_str()) {
                    continue;
                }
                let value = match joint.joint_type {
                    urdf_rs::JointType::Fixed => 0.0,
                    _ if urdf::is_moving(joint) => {
                        out.held.push(joint.name.clone());
                        self.locked.get(&joint.name).copied().unwrap_or(0.0)
                    }
                    urdf_rs::JointType::Floating => {
                        return Err(format!(
                            "{}: joint `{}` below the platform link `{link}` is floating: its motion is what the platform's six coordinates are, so the platform is the link below it: name `{}`",
                            source.at("joint", &joint.name),
                            joint.name,
                            joint.child.link
                        ));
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
                let placed = urdf::compose(&at, &urdf::joint_origin(joint)?);
                let moved_by = urdf::motion(joint, value)?;
                stack.push((&joint.child.link, urdf::compose(&placed, &moved_by)));
            }
        }
        Ok(())
    }
}

/// The fixed joints the platform link hangs from, nearest first, up to the file's root or to a
/// floating joint (whose motion the platform's coordinates are). A link that a joint moves is
/// part of something that moves on the platform, not the platform.
fn rigid_ancestors<'a>(
    robot: &'a urdf_rs::Robot,
    link: &str,
    source: &Source,
) -> Result<Vec<&'a urdf_rs::Joint>, String> {
    let mut above = Vec::new();
    let mut current = link;
    for _ in 0..=robot.joints.len() {
        let Some(joint) = robot.joints.iter().find(|j| j.child.link == current) else {
            return Ok(above);
        };
        match joint.joint_type {
            urdf_rs::JointType::Fixed => {}
            urdf_rs::JointType::Floating => return Ok(above),
            ref other => {
                return Err(format!(
                    "{}: the platform link `{link}` is moved by joint `{}` ({}): the platform is the rigid body a robot's tree starts from; name the link above that joint",
                    source.at("joint", &joint.name),
                    joint.name,
                    format!("{other:?}").to_lowercase()
                ));
            }
        }
        urdf::joint_origin(joint)?;
        above.push(joint);
        current = &joint.parent.link;
    }
    Err("the URDF joints form a loop".into())
}

/// The inverse of the placement `(R, p)`: `(Rᵀ, -Rᵀ p)`.
fn inverse((r, p): &(Mat3, Vec3)) -> (Mat3, Vec3) {
    let rt: Mat3 = std::array::from_fn(|i| std::array::from_fn(|j| r[j][i]));
    let back = std::array::from_fn(|i| -(rt[i][0] * p[0] + rt[i][1] * p[1] + rt[i][2] * p[2]));
    (rt, back)
}
