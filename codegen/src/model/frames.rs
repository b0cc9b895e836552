//! The `[[frame]]` and `[[payload]]` tables: each on a body the model has, names unique; and
//! `closed_chains`, which loops between frames.

use super::*;

/// `closed_chains = true` (a loop closes between frames) needs two frames at least.
pub(super) fn closed_chains(
    key: Option<&Spanned<bool>>,
    frames: &[FrameSpec],
) -> Result<bool, Located> {
    match key {
        Some(key) if *key.get_ref() && frames.len() < 2 => fail(
            key.span(),
            format!(
                "`closed_chains = true` needs at least two [[frame]] tables, the frames a loop closes between; this model has {}",
                frames.len()
            ),
        ),
        Some(key) => Ok(*key.get_ref()),
        None => Ok(false),
    }
}

/// The `[[frame]]` tables, each on a body the model has, names unique.
pub(super) fn validate_frames(
    raw: Vec<RawFrame>,
    has_platform: bool,
    arms: &[Arm],
) -> Result<Vec<FrameSpec>, Located> {
    let mut frames: Vec<FrameSpec> = Vec::with_capacity(raw.len());
    for f in raw {
        let name = identifier(&f.name, "frame name")?;
        if frames.iter().any(|g| g.name == name) {
            return fail(f.name.span(), format!("frame name `{name}` is used twice"));
        }
        let (body, placement) = frame_body(&f, has_platform, arms)?;
        let position = match &f.position {
            Some(p) => finite_vec(p, "frame position")?,
            None => [0.0; 3],
        };
        let rotation = rotation(f.rpy.as_ref())?;
        // The placement given is relative to the named link, itself placed in its body.
        let (link_rotation, link_position) = placement;
        let moved = mat_vec(&link_rotation, &position);
        frames.push(FrameSpec {
            name,
            body,
            position: std::array::from_fn(|i| link_position[i] + moved[i]),
            rotation: mat_mul(&link_rotation, &rotation),
        });
    }
    Ok(frames)
}

/// The `[[payload]]` tables, each on a frame the model has, names unique and apart from the
/// names whose parameters theirs would share (`platform`, an arm's `<arm>_<joint>` and
/// `<arm>_base`).
pub(super) fn validate_payloads(
    raw: Vec<RawPayload>,
    frames: &[FrameSpec],
    arms: &[Arm],
    warnings: &mut Vec<Located>,
) -> Result<Vec<Payload>, Located> {
    let mut payloads: Vec<Payload> = Vec::with_capacity(raw.len());
    for p in raw {
        let name = identifier(&p.name, "payload name")?;
        if payloads.iter().any(|q| q.name == name) {
            return fail(
                p.name.span(),
                format!("payload name `{name}` is used twice"),
            );
        }
        let taken = name == "platform"
            || arms.iter().any(|a| {
                name == format!("{}_base", a.name)
                    || a.joints
                        .iter()
                        .any(|j| name == format!("{}_{}", a.name, j.name))
            });
        if taken {
            return fail(
                p.name.span(),
                format!(
                    "payload name `{name}` would share its parameters (`{name}_mass`, ...) with a body of the model; choose another"
                ),
            );
        }
        let Some(frame) = frames.iter().position(|f| &f.name == p.frame.get_ref()) else {
            let known: Vec<&str> = frames.iter().map(|f| f.name.as_str()).collect();
            return fail(
                p.frame.span(),
                format!(
                    "payload `{name}` names the frame `{}`, and the model has no such [[frame]]{}",
                    p.frame.get_ref(),
                    if known.is_empty() {
                        String::new()
                    } else {
                        format!("; it has {}", known.join(", "))
                    }
                ),
            );
        };
        let com = match &p.com {
            Some(c) => finite_vec(c, "payload centre of mass")?,
            None => [0.0; 3],
        };
        payloads.push(Payload {
            name,
            frame,
            link: Link {
                mass: positive(&p.mass, "payload mass")?,
                com,
                inertia: inertia(&p.inertia, warnings)?,
            },
        });
    }
    Ok(payloads)
}

/// The body a `[[frame]]` names, and the placement in it of the URDF link it names (identity
/// when it names none).
pub(super) fn frame_body(
    f: &RawFrame,
    has_platform: bool,
    arms: &[Arm],
) -> Result<(FrameBody, (Mat3, Vec3)), Located> {
    let here = (IDENTITY, [0.0; 3]);
    match (&f.body, &f.arm) {
        (Some(body), None)
            if body.get_ref() == "platform" && f.joint.is_none() && f.link.is_none() =>
        {
            if !has_platform {
                return fail(body.span(), "the model has no platform to fix the frame to");
            }
            Ok((FrameBody::Platform, here))
        }
        (Some(body), None) => fail(
            body.span(),
            format!(
                "unknown frame body `{}`: a frame is on `body = \"platform\"`, or on `arm = ...` with `joint = ...` or `link = ...`",
                body.get_ref()
            ),
        ),
        (None, Some(arm_name)) => {
            let Some(index) = arms.iter().position(|a| &a.name == arm_name.get_ref()) else {
                let known: Vec<&str> = arms.iter().map(|a| a.name.as_str()).collect();
                return fail(
                    arm_name.span(),
                    format!(
                        "the model has no arm `{}`; it has {}",
                        arm_name.get_ref(),
                        known.join(", ")
                    ),
                );
            };
            let arm = &arms[index];
            match (&f.joint, &f.link) {
                (None, None) => Ok((FrameBody::Mount(index), here)),
                (Some(joint), None) => {
                    let Some(j) = arm.joints.iter().position(|j| &j.name == joint.get_ref()) else {
                        let known: Vec<&str> = arm.joints.iter().map(|j| j.name.as_str()).collect();
                        return fail(
                            joint.span(),
                            format!(
                                "arm `{}` has no joint `{}`; it has {}",
                                arm.name,
                                joint.get_ref(),
                                known.join(", ")
                            ),
                        );
                    };
                    Ok((
                        FrameBody::Link {
                            arm: index,
                            joint: j,
                        },
                        here,
                    ))
                }
                (None, Some(link)) => {
                    let Some(placement) = arm.urdf_links.iter().find(|l| &l.name == link.get_ref())
                    else {
                        let message = if arm.urdf_links.is_empty() {
                            format!(
                                "arm `{}` is not from a URDF file, so it has no link `{}`: name a `joint`",
                                arm.name,
                                link.get_ref()
                            )
                        } else {
                            let known: Vec<&str> =
                                arm.urdf_links.iter().map(|l| l.name.as_str()).collect();
                            format!(
                                "the URDF chain of arm `{}` has no link `{}`; it has {}",
                                arm.name,
                                link.get_ref(),
                                known.join(", ")
                            )
                        };
                        return fail(link.span(), message);
                    };
                    let body = match placement.joint {
                        None => FrameBody::Mount(index),
                        Some(j) => FrameBody::Link {
                            arm: index,
                            joint: j,
                        },
                    };
                    Ok((body, (placement.rotation, placement.position)))
                }
                (Some(joint), Some(_)) => fail(
                    joint.span(),
                    "a frame names a `joint` or a `link`, not both",
                ),
            }
        }
        (Some(body), Some(_)) => fail(
            body.span(),
            "a frame is on `body = \"platform\"` or on an `arm`, not both",
        ),
        (None, None) => fail(
            f.name.span(),
            "a frame needs the body it is fixed to: `body = \"platform\"`, or `arm = ...` (with `joint = ...` or `link = ...`)",
        ),
    }
}
