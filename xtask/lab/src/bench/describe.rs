//! The model as pinocchio_bench.cpp reads it, one record per line.

use std::fmt::Write as _;

use codegen::model::{FrameBody, JointKind, Model};

/// The model as the C++ side reads it: one record per line (see pinocchio_bench.cpp), every
/// joint with the index among the joint records of the joint it hangs from (-1: its arm's
/// mount), every arm with that of the link it is mounted on (-1: the platform), so that trees
/// are described as they are. The benchmarked models have no mimic joints and no base bodies.
pub fn describe(model: &Model) -> String {
    let mut out = String::new();
    let numbers = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let _ = writeln!(out, "gravity {}", numbers(&model.gravity));
    if let Some(p) = &model.platform {
        let order: String = p
            .euler_order
            .0
            .iter()
            .map(|a| format!("{a:?}").to_lowercase())
            .collect();
        let _ = writeln!(
            out,
            "platform {:?} {} {order}",
            p.mass,
            numbers(p.inertia.as_flattened())
        );
    }
    // The index of each arm's first joint record.
    let first: Vec<usize> = model
        .arms
        .iter()
        .scan(0, |next, arm| {
            let here = *next;
            *next += arm.joints.len();
            Some(here)
        })
        .collect();
    for (a, arm) in model.arms.iter().enumerate() {
        let carrier = arm.carrier.map_or(-1, |c| (first[c.arm] + c.joint) as i64);
        let _ = writeln!(
            out,
            "arm {} {} {carrier}",
            numbers(&arm.mount),
            numbers(arm.mount_rotation.as_flattened())
        );
        for j in &arm.joints {
            // A helical joint carries its pitch in its kind's token (`helical:0.001`).
            let kind = match j.kind {
                JointKind::Helical { pitch } => format!("helical:{pitch:?}"),
                other => other.name().to_string(),
            };
            let parent = j.parent.map_or(-1, |p| (first[a] + p) as i64);
            let _ = writeln!(
                out,
                "joint {parent} {kind} {} {} {} {:?} {} {}",
                numbers(&j.axis),
                numbers(&j.origin),
                numbers(j.origin_rotation.as_flattened()),
                j.link.mass,
                numbers(&j.link.com),
                numbers(j.link.inertia.as_flattened())
            );
        }
    }
    // Frames: on the k-th joint record's link, or (k = -1) on the platform (or the inertial
    // frame of a fixed base), a mount's placement folded in.
    for f in &model.frames {
        let (k, position, rotation) = match f.body {
            FrameBody::Link { arm, joint } => {
                let before: usize = model.arms[..arm].iter().map(|a| a.joints.len()).sum();
                ((before + joint) as i64, f.position, f.rotation)
            }
            FrameBody::Platform => (-1, f.position, f.rotation),
            FrameBody::Mount(a) => {
                let arm = &model.arms[a];
                let r = arm.mount_rotation;
                let moved: [f64; 3] = std::array::from_fn(|i| {
                    arm.mount[i] + (0..3).map(|k| r[i][k] * f.position[k]).sum::<f64>()
                });
                let turned: [[f64; 3]; 3] = std::array::from_fn(|i| {
                    std::array::from_fn(|j| (0..3).map(|k| r[i][k] * f.rotation[k][j]).sum())
                });
                let on = arm.carrier.map_or(-1, |c| (first[c.arm] + c.joint) as i64);
                (on, moved, turned)
            }
        };
        let _ = writeln!(
            out,
            "frame {k} {} {}",
            numbers(&position),
            numbers(rotation.as_flattened())
        );
    }
    for payload in &model.payloads {
        let link = &payload.link;
        let _ = writeln!(
            out,
            "payload {} {:?} {} {}",
            payload.frame,
            link.mass,
            numbers(&link.com),
            numbers(link.inertia.as_flattened())
        );
    }
    out
}
