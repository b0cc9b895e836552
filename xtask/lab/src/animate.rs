//! An animated GIF of a run: the model's skeleton (codegen::skeleton) from the side and from
//! above, a frame every [`FRAME_INTERVAL`] seconds, the views following the platform, with the
//! road each wheel travels under it.

use std::path::Path;

use anyhow::{Result, anyhow};
use codegen::model::Vec3;
use codegen::skeleton::{self, Skeleton};
use generated::runtime::Road;
use plotters::prelude::*;

use crate::glyphs::Glyphs;
use crate::plot::register_font;
use crate::run::{Report, progress_bar};
use crate::view::{Scene, View, Window, draw_panel};

/// Time between two frames of the animation, s (25 frames per second of simulated time).
pub const FRAME_INTERVAL: f64 = 0.04;

/// The two views of each frame, side by side.
const VIEWS: [View; 2] = [View::Side, View::Top];
const PANEL: (u32, u32) = (560, 420);

/// Writes the animation of `report` (a run of `model` with `roads` under its corners) to `path`;
/// a progress bar on the terminal when `progress`. Returns the number of frames written.
pub fn animation(
    path: &Path,
    model: &codegen::Model,
    report: &Report,
    roads: &[Road],
    progress: bool,
) -> Result<usize> {
    register_font();
    let (frames, tracks) = skeletons(model, report, roads)?;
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
    Ok(frames.len())
}

/// One frame of the animation.
struct Frame {
    time: f64,
    /// The report's row it shows.
    row: usize,
    skeleton: Skeleton,
}

/// The skeleton at every frame time, from the report's coordinates and the roads, and for each
/// corner the road point under it at every row of the report: the road its wheel travels.
fn skeletons(
    model: &codegen::Model,
    report: &Report,
    roads: &[Road],
) -> Result<(Vec<Frame>, Vec<Vec<Vec3>>)> {
    let t = report.column("t")?;
    let columns: Vec<Vec<f64>> = model
        .coordinate_names()
        .iter()
        .map(|name| report.column(name))
        .collect::<Result<_>>()?;
    let mut frames = Vec::new();
    let mut tracks = vec![Vec::with_capacity(t.len()); model.corners.len()];
    let mut next = t.first().copied().unwrap_or(0.0);
    for (row, &time) in t.iter().enumerate() {
        let q: Vec<f64> = columns.iter().map(|c| c[row]).collect();
        let road: Vec<f64> = roads.iter().map(|r| r.height_and_rate(time).0).collect();
        let skeleton = skeleton::at(model, &q, &road);
        for (track, spring) in tracks.iter_mut().zip(&skeleton.springs) {
            track.push(spring.bottom);
        }
        if time + 1e-9 >= next {
            next = time + FRAME_INTERVAL;
            frames.push(Frame {
                time,
                row,
                skeleton,
            });
        }
    }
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
