//! An animated GIF of a run: the model's skeleton (codegen::skeleton) from the side and from
//! above, a frame every [`FRAME_INTERVAL`] seconds, the views following the platform, with the
//! road each wheel travels under it.

use std::path::Path;

use anyhow::{Result, anyhow};
use codegen::model::Vec3;
use codegen::skeleton::{self, Skeleton};
use generated::runtime::Road;
use plotters::prelude::*;

use crate::pictures::glyphs::Glyphs;
use crate::pictures::plot::register_font;
use crate::pictures::view::{Scene, View, Window, draw_panel};
use crate::run::{Report, progress_bar};

/// Time between two frames of the animation, s (25 frames per second of simulated time).
pub const FRAME_INTERVAL: f64 = 0.04;

/// The most frames an animation has (30 s of a run at [`FRAME_INTERVAL`]): a longer run is shown
/// with frames further apart, so that the work and the file stay bounded.
pub const MAX_FRAMES: usize = 750;

/// The most points of each wheel's road that are drawn (every frame draws them all).
const MAX_TRACK_POINTS: usize = 2000;

/// What [`animation`] wrote.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Animation {
    /// Frames written.
    pub frames: usize,
    /// Simulated time between two frames, s: [`FRAME_INTERVAL`], or more for a run longer than
    /// [`MAX_FRAMES`] of them.
    pub interval: f64,
}

/// The two views of each frame, side by side.
const VIEWS: [View; 2] = [View::Side, View::Top];
const PANEL: (u32, u32) = (560, 420);

/// Writes the animation of `report` (a run of `model` with `roads` under its corners) to `path`;
/// a progress bar on the terminal when `progress`. Returns how many frames it wrote, how far
/// apart.
pub fn animation(
    path: &Path,
    model: &codegen::Model,
    report: &Report,
    roads: &[Road],
    progress: bool,
) -> Result<Animation> {
    register_font();
    let t = report.column("t")?;
    let plan = frame_plan(&t);
    let (frames, tracks) = skeletons(model, report, roads, &plan)?;
    if frames.is_empty() {
        return Err(anyhow!("the run has no samples to animate"));
    }
    let windows = windows(&frames);
    let delay = (FRAME_INTERVAL * 1000.0).round() as u32;
    let backend = BitMapBackend::gif(path, (2 * PANEL.0, PANEL.1), delay)
        .map_err(|e| anyhow!("creating {}: {e:?}", path.display()))?;
    let root = Glyphs::new(backend).into_drawing_area();
    let draw = |e: DrawingAreaErrorKind<_>| anyhow!("drawing {}: {e:?}", path.display());
    let bar = progress_bar(
        progress,
        frames.len() as u64,
        "{spinner} animating [{bar:40}] {pos}/{len} frames ({eta} left)",
    );
    for frame in &frames {
        let skeleton = &frame.skeleton;
        root.fill(&WHITE).map_err(draw)?;
        let scene = Scene {
            tracks: &tracks,
            now: frame.row,
            time: Some(frame.time),
        };
        for (area, (view, follow)) in root
            .split_evenly((1, 2))
            .iter()
            .zip(VIEWS.iter().zip(&windows))
        {
            draw_panel(area, *view, follow.at(*view, skeleton), skeleton, &scene).map_err(draw)?;
        }
        root.present().map_err(draw)?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(Animation {
        frames: frames.len(),
        interval: plan.interval,
    })
}

/// Which rows of a run become frames, and which rows' road points are drawn.
#[derive(Clone, Debug, PartialEq)]
struct FramePlan {
    /// The rows shown, in order: the first, then one every `interval` (at most [`MAX_FRAMES`]).
    rows: Vec<usize>,
    /// Simulated time between frames, s.
    interval: f64,
    /// Every `track_stride`-th row gives a point of each wheel's road.
    track_stride: usize,
}

/// The frames of a run sampled at the times `t`: one every [`FRAME_INTERVAL`], or further
/// apart so that there are at most [`MAX_FRAMES`].
fn frame_plan(t: &[f64]) -> FramePlan {
    let (first, last) = (
        t.first().copied().unwrap_or(0.0),
        t.last().copied().unwrap_or(0.0),
    );
    let interval = FRAME_INTERVAL.max((last - first) / (MAX_FRAMES - 1) as f64);
    let mut rows = Vec::new();
    let mut next = first;
    for (row, &time) in t.iter().enumerate() {
        if time + 1e-9 >= next && rows.len() < MAX_FRAMES {
            next = time + interval;
            rows.push(row);
        }
    }
    FramePlan {
        rows,
        interval,
        track_stride: t.len().div_ceil(MAX_TRACK_POINTS).max(1),
    }
}

/// One frame of the animation.
struct Frame {
    time: f64,
    /// How far along the wheels' tracks it is (the index of its point).
    row: usize,
    skeleton: Skeleton,
}

/// The skeleton at every frame of `plan`, from the report's coordinates and the roads, and for
/// each corner the road point under it at every `plan.track_stride`-th row: the road its wheel
/// travels.
fn skeletons(
    model: &codegen::Model,
    report: &Report,
    roads: &[Road],
    plan: &FramePlan,
) -> Result<(Vec<Frame>, Vec<Vec<Vec3>>)> {
    let t = report.column("t")?;
    let columns: Vec<Vec<f64>> = model
        .coordinate_names()
        .iter()
        .map(|name| report.column(name))
        .collect::<Result<_>>()?;
    let at = |row: usize| {
        let q: Vec<f64> = columns.iter().map(|c| c[row]).collect();
        let road: Vec<f64> = roads.iter().map(|r| r.height_and_rate(t[row]).0).collect();
        skeleton::at(model, &q, &road)
    };
    let mut tracks = vec![Vec::new(); model.corners.len()];
    for row in (0..t.len()).step_by(plan.track_stride) {
        for (track, spring) in tracks.iter_mut().zip(&at(row).springs) {
            track.push(spring.bottom);
        }
    }
    let frames = plan
        .rows
        .iter()
        .map(|&row| Frame {
            time: t[row],
            row: row / plan.track_stride,
            skeleton: at(row),
        })
        .collect();
    Ok((frames, tracks))
}

/// How a view follows the model: a window that moves with the platform (or stays put on a
/// fixed base) and holds every frame's skeleton at one scale.
struct Follow {
    /// The window's centre less the platform's position on the picture.
    offset: (f64, f64),
    scale: f64,
}

impl Follow {
    fn at(&self, view: View, skeleton: &Skeleton) -> Window {
        let (u, v) = view.project(anchor(skeleton));
        Window {
            center: (u + self.offset.0, v + self.offset.1),
            scale: self.scale,
        }
    }
}

/// The point a view follows: the platform's CM (its height held, so that the ground stays put),
/// or the origin on a fixed base.
fn anchor(skeleton: &Skeleton) -> Vec3 {
    skeleton
        .platform
        .map_or([0.0; 3], |p| [p.origin[0], p.origin[1], 0.0])
}

/// One window per view holding every frame's points relative to the anchor, at one scale for
/// both views.
fn windows(frames: &[Frame]) -> Vec<Follow> {
    let relative: Vec<Vec3> = frames
        .iter()
        .map(|f| &f.skeleton)
        .flat_map(|s| {
            let a = anchor(s);
            s.points()
                .into_iter()
                .map(move |p| [p[0] - a[0], p[1] - a[1], p[2] - a[2]])
        })
        .collect();
    let fits: Vec<Window> = VIEWS
        .iter()
        .map(|&v| Window::fitting(v, &relative, PANEL, None))
        .collect();
    let scale = fits.iter().map(|w| w.scale).fold(f64::MAX, f64::min);
    fits.into_iter()
        .map(|w| Follow {
            offset: w.center,
            scale,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frame_every_forty_milliseconds_and_never_more_than_the_most() {
        let times = |n: usize, dt: f64| (0..n).map(|k| k as f64 * dt).collect::<Vec<f64>>();
        let short = frame_plan(&times(501, 0.01));
        assert_eq!(short.rows.len(), 126);
        assert_eq!(short.interval, FRAME_INTERVAL);
        assert_eq!(short.rows[1], 4);
        // 200 s at 0.01 s: 5001 frames at 25 per second; at most MAX_FRAMES, evenly apart.
        let long = frame_plan(&times(20_001, 0.01));
        assert!(long.rows.len() <= MAX_FRAMES && long.rows.len() > MAX_FRAMES - 10);
        assert!((long.interval - 200.0 / (MAX_FRAMES - 1) as f64).abs() < 1e-12);
        assert_eq!(long.track_stride, 11);
        assert!(frame_plan(&[]).rows.is_empty());
    }
}
