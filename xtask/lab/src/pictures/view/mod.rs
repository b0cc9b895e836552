//! Pictures of a model's skeleton (codegen::skeleton): the platform's box, the spring-dampers to
//! the road, every arm's links from joint to joint with the joints' axes, the centres of mass
//! and the named frames, in orthographic views on a metric grid. `cargo xtask view` draws the
//! four views of one configuration; `cargo xtask sim --animate` draws two views per frame of a
//! run.

use std::f64::consts::{FRAC_1_SQRT_2, SQRT_2};
use std::path::Path;

use anyhow::{Result, anyhow};
use codegen::model::Vec3;
use codegen::skeleton::{BOX_EDGES, Skeleton};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::pictures::glyphs::Glyphs;
use crate::pictures::plot::{COLORS, register_font};

mod grid;
use grid::*;

/// A direction to look at the model from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// From ahead (+x), left (+y) to the right of the picture.
    Front,
    /// From the right (−y), forward (+x) to the right.
    Side,
    /// From above (+z), forward (+x) to the right.
    Top,
    /// From ahead, right and above: along (1, −1, 1).
    Isometric,
}

impl View {
    /// The four views of [`picture`], in reading order.
    pub const ALL: [View; 4] = [View::Front, View::Side, View::Top, View::Isometric];

    /// The panel's title.
    pub fn title(self) -> &'static str {
        match self {
            View::Front => "front (from +x)",
            View::Side => "side (from −y)",
            View::Top => "top (from +z)",
            View::Isometric => "isometric (from +x −y +z)",
        }
    }

    /// A point (or a direction) on the picture's plane: `u` to the right, `v` up, m.
    pub fn project(self, p: Vec3) -> (f64, f64) {
        match self {
            View::Front => (p[1], p[2]),
            View::Side => (p[0], p[2]),
            View::Top => (p[0], p[1]),
            View::Isometric => (
                FRAC_1_SQRT_2 * (p[0] + p[1]),
                (-p[0] + p[1] + 2.0 * p[2]) / (SQRT_2 * 3f64.sqrt()),
            ),
        }
    }

    /// For an orthographic view along an axis: the world axis and sign that `u` and `v` are,
    /// for the grid's labels.
    fn grid_axes(self) -> Option<[(usize, f64, &'static str); 2]> {
        match self {
            View::Front => Some([(1, 1.0, "y"), (2, 1.0, "z")]),
            View::Side => Some([(0, 1.0, "x"), (2, 1.0, "z")]),
            View::Top => Some([(0, 1.0, "x"), (1, 1.0, "y")]),
            View::Isometric => None,
        }
    }
}

/// What part of the picture's plane a panel shows: the point at its centre and the scale.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Window {
    /// `(u, v)` at the panel's centre, m.
    pub center: (f64, f64),
    /// Pixels per metre.
    pub scale: f64,
}

impl Window {
    /// The window of `view` that holds every point of `points` in a panel of `size` pixels,
    /// with a margin, at no more than `scale` pixels per metre when one is given.
    pub fn fitting(view: View, points: &[Vec3], size: (u32, u32), scale: Option<f64>) -> Window {
        let (mut lo, mut hi) = ((f64::MAX, f64::MAX), (f64::MIN, f64::MIN));
        for p in points {
            let (u, v) = view.project(*p);
            lo = (lo.0.min(u), lo.1.min(v));
            hi = (hi.0.max(u), hi.1.max(v));
        }
        if lo.0 > hi.0 {
            (lo, hi) = ((-1.0, -1.0), (1.0, 1.0));
        }
        let (w, h) = ((hi.0 - lo.0).max(0.1), (hi.1 - lo.1).max(0.1));
        let fit = (f64::from(size.0) * 0.8 / w).min(f64::from(size.1) * 0.75 / h);
        Window {
            center: (0.5 * (lo.0 + hi.0), 0.5 * (lo.1 + hi.1)),
            scale: scale.map_or(fit, |s| s.min(fit)),
        }
    }
}

/// What is drawn under the skeleton of a run's frame: the road each wheel travels, and the time.
#[derive(Clone, Debug, Default)]
pub struct Scene<'a> {
    /// For each corner, the points of the road it touches over the run, in time order.
    pub tracks: &'a [Vec<Vec3>],
    /// How far along each track the run is (the index of the current point).
    pub now: usize,
    /// The time shown in the panel's title, s.
    pub time: Option<f64>,
}

/// Draws the four views of `skeleton` into a PNG at `path`, all at one scale, under `title`.
pub fn picture(path: &Path, skeleton: &Skeleton, title: &str) -> Result<()> {
    register_font();
    let (width, height, header) = (1600u32, 1270u32, 70u32);
    let panel = (width / 2, (height - header) / 2);
    let points = skeleton.points();
    let scale = View::ALL
        .iter()
        .map(|&v| Window::fitting(v, &points, panel, None).scale)
        .fold(f64::MAX, f64::min);
    let root = Glyphs::new(BitMapBackend::new(path, (width, height))).into_drawing_area();
    let draw = |e: DrawingAreaErrorKind<_>| anyhow!("drawing {}: {e:?}", path.display());
    root.fill(&WHITE).map_err(draw)?;
    let (top, body) = root.split_vertically(header);
    draw_header(&top, title).map_err(draw)?;
    for (area, view) in body.split_evenly((2, 2)).iter().zip(View::ALL) {
        let window = Window::fitting(view, &points, panel, Some(scale));
        draw_panel(area, view, window, skeleton, &Scene::default()).map_err(draw)?;
    }
    root.present().map_err(draw)?;
    Ok(())
}

/// The title and a key to the symbols.
fn draw_header<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    area.draw(&Text::new(title.to_string(), (14, 10), font(20, &BLACK)))?;
    let y = 50;
    let mut x = 24;
    area.draw(&Circle::new((x, y), 5, WHITE.filled()))?;
    area.draw(&Circle::new((x, y), 5, BLACK.stroke_width(2)))?;
    arrow(area, (x, y), (x + 28, y), JOINT_AXIS)?;
    area.draw(&Text::new(
        "joint and its axis",
        (x + 36, y - 8),
        font(15, &BLACK),
    ))?;
    x += 200;
    center_of_mass(area, (x, y))?;
    area.draw(&Text::new(
        "centre of mass",
        (x + 12, y - 8),
        font(15, &BLACK),
    ))?;
    x += 150;
    for (k, (color, name)) in [(RED, "x"), (GREEN_AXIS, "y"), (BLUE, "z")]
        .iter()
        .enumerate()
    {
        let at = x + 32 * k as i32;
        arrow(area, (at, y + 8), (at + 16, y - 8), *color)?;
        area.draw(&Text::new(*name, (at + 18, y - 14), font(13, color)))?;
    }
    area.draw(&Text::new(
        "named frame",
        (x + 100, y - 8),
        font(15, &BLACK),
    ))?;
    x += 220;
    spring(area, (x, y - 12), (x, y + 12))?;
    area.draw(&Text::new(
        "spring-damper to the road",
        (x + 12, y - 8),
        font(15, &BLACK),
    ))?;
    Ok(())
}

const JOINT_AXIS: RGBColor = RGBColor(40, 40, 160);
const SLIDER_AXIS: RGBColor = RGBColor(200, 110, 0);
const GREEN_AXIS: RGBColor = RGBColor(0, 150, 0);
const GRID: RGBColor = RGBColor(225, 225, 225);
const GROUND: RGBColor = RGBColor(120, 100, 80);
const PLATFORM: RGBColor = RGBColor(90, 90, 90);
/// Length of a drawn joint axis or frame axis seen side on, pixels.
const AXIS_PIXELS: f64 = 34.0;

fn font(size: u32, color: &RGBColor) -> TextStyle<'static> {
    ("sans-serif", size).into_font().color(color)
}

/// A panel: the pixels of the picture's plane.
struct Panel {
    view: View,
    window: Window,
    size: (i32, i32),
}

impl Panel {
    fn pixel_of(&self, (u, v): (f64, f64)) -> (i32, i32) {
        let x = f64::from(self.size.0) / 2.0 + (u - self.window.center.0) * self.window.scale;
        let y = f64::from(self.size.1) / 2.0 - (v - self.window.center.1) * self.window.scale;
        (x.round() as i32, y.round() as i32)
    }

    fn pixel(&self, p: Vec3) -> (i32, i32) {
        self.pixel_of(self.view.project(p))
    }

    /// The end of an arrow from `from` along the unit direction `d`, foreshortened as seen.
    fn along(&self, from: (i32, i32), d: Vec3, length: f64) -> (i32, i32) {
        let (u, v) = self.view.project(d);
        (
            from.0 + (length * u).round() as i32,
            from.1 - (length * v).round() as i32,
        )
    }

    /// The plane's `(u, v)` at pixel `(x, y)`.
    fn plane_of(&self, x: f64, y: f64) -> (f64, f64) {
        (
            self.window.center.0 + (x - f64::from(self.size.0) / 2.0) / self.window.scale,
            self.window.center.1 - (y - f64::from(self.size.1) / 2.0) / self.window.scale,
        )
    }
}

/// Draws one view of `skeleton` in `area`, over the road of `scene`.
pub fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    view: View,
    window: Window,
    skeleton: &Skeleton,
    scene: &Scene,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (w, h) = area.dim_in_pixel();
    let panel = Panel {
        view,
        window,
        size: (w as i32, h as i32),
    };
    let mut labels = Labels::default();
    draw_grid(area, &panel, skeleton)?;
    draw_road(area, &panel, scene)?;
    draw_platform(area, &panel, skeleton, &mut labels)?;
    draw_arms(area, &panel, skeleton, &mut labels)?;
    draw_frames(area, &panel, skeleton, &mut labels)?;
    labels.draw(area)?;
    let title = match scene.time {
        Some(t) => format!("{}, t = {t:.2} s", view.title()),
        None => view.title().to_string(),
    };
    area.draw(&Rectangle::new(
        [(0, 0), (w as i32 - 1, h as i32 - 1)],
        BLACK.stroke_width(1),
    ))?;
    area.draw(&Text::new(title, (10, 8), font(17, &BLACK)))?;
    Ok(())
}

/// The names of the things drawn, written last: names that would land on one spot (two joints
/// at one point, as a wrist's are; the front and rear corners seen from the side) are written
/// once, joined by commas.
#[derive(Default)]
struct Labels(Vec<((i32, i32), String, RGBColor, u32)>);

impl Labels {
    fn add(&mut self, at: (i32, i32), text: &str, color: RGBColor, size: u32) {
        let near = |p: &(i32, i32)| (p.0 - at.0).abs() <= 3 && (p.1 - at.1).abs() <= 3;
        match self.0.iter_mut().find(|l| near(&l.0) && l.3 == size) {
            Some(label) => {
                label.1.push_str(", ");
                label.1.push_str(text);
            }
            None => self.0.push((at, text.to_string(), color, size)),
        }
    }

    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        for (at, text, color, size) in &self.0 {
            area.draw(&Text::new(text.clone(), *at, font(*size, color)))?;
        }
        Ok(())
    }
}

/// The road each wheel travels over the run: already travelled dark, still ahead pale.
fn draw_road<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    scene: &Scene,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    for track in scene.tracks {
        let now = scene.now.min(track.len().saturating_sub(1));
        let pixels: Vec<(i32, i32)> = track.iter().map(|p| panel.pixel(*p)).collect();
        if pixels.len() < 2 {
            continue;
        }
        area.draw(&PathElement::new(
            pixels[now..].to_vec(),
            RGBColor(200, 190, 180),
        ))?;
        area.draw(&PathElement::new(
            pixels[..=now].to_vec(),
            GROUND.stroke_width(2),
        ))?;
    }
    Ok(())
}

/// The platform's box, its CM and the spring-dampers with the wheels' contact points.
fn draw_platform<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    skeleton: &Skeleton,
    labels: &mut Labels,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    for s in &skeleton.springs {
        let (top, bottom) = (panel.pixel(s.top), panel.pixel(s.bottom));
        spring(area, top, bottom)?;
        area.draw(&Circle::new(bottom, 4, GROUND.filled()))?;
        labels.add((top.0 + 6, top.1 + 4), &s.name, PLATFORM, 12);
    }
    let corners: Vec<(i32, i32)> = skeleton
        .platform_box
        .iter()
        .map(|p| panel.pixel(*p))
        .collect();
    for &(a, b) in BOX_EDGES.iter().filter(|_| corners.len() == 8) {
        area.draw(&PathElement::new(
            vec![corners[a], corners[b]],
            PLATFORM.stroke_width(2),
        ))?;
    }
    Ok(())
}

/// Every arm: mount, links from joint to joint, joints with their axes, centres of mass.
fn draw_arms<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    skeleton: &Skeleton,
    labels: &mut Labels,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let arm_of = |name: &str| {
        skeleton
            .mounts
            .iter()
            .position(|(arm, _)| name.starts_with(&format!("{arm}_")))
            .unwrap_or(0)
    };
    for (k, (name, mount)) in skeleton.mounts.iter().enumerate() {
        let color = COLORS[k % COLORS.len()];
        let at = panel.pixel(mount.origin);
        if let Some(carrier) = skeleton.mount_carriers[k] {
            // Joined to what carries it: the platform, or another arm's link.
            area.draw(&PathElement::new(
                vec![panel.pixel(carrier), at],
                PLATFORM.mix(0.5),
            ))?;
        }
        area.draw(&Rectangle::new(
            [(at.0 - 5, at.1 - 5), (at.0 + 5, at.1 + 5)],
            color.filled(),
        ))?;
        labels.add((at.0 - 10, at.1 + 8), name, color, 14);
    }
    for joint in &skeleton.joints {
        let color = COLORS[arm_of(&joint.name) % COLORS.len()];
        area.draw(&PathElement::new(
            vec![panel.pixel(joint.parent_origin), panel.pixel(joint.origin)],
            color.stroke_width(4),
        ))?;
    }
    for c in &skeleton.centers_of_mass {
        let at = panel.pixel(c.at);
        area.draw(&PathElement::new(
            vec![panel.pixel(c.body_origin), at],
            RGBColor(150, 150, 150),
        ))?;
        center_of_mass(area, at)?;
    }
    for joint in &skeleton.joints {
        let at = panel.pixel(joint.origin);
        // A joint that turns (revolute, helical) is drawn as a hinge's axis, one that only
        // slides as a slider's.
        let axis_color = if joint.kind.turns() {
            JOINT_AXIS
        } else {
            SLIDER_AXIS
        };
        let end = panel.along(at, joint.axis, AXIS_PIXELS);
        if (end.0 - at.0).abs() + (end.1 - at.1).abs() > 3 {
            arrow(area, at, end, axis_color)?;
        } else {
            // The axis points at the viewer (or away): a dot in a ring.
            area.draw(&Circle::new(at, 9, axis_color.stroke_width(2)))?;
        }
        let fill = if joint.mimic { GRID } else { WHITE };
        area.draw(&Circle::new(at, 5, fill.filled()))?;
        area.draw(&Circle::new(at, 5, BLACK.stroke_width(2)))?;
        labels.add((at.0 + 8, at.1 - 18), &joint.name, RGBColor(60, 60, 60), 12);
    }
    Ok(())
}

/// Each named frame: joined to its body's origin, its three axes and its name.
fn draw_frames<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    skeleton: &Skeleton,
    labels: &mut Labels,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    for frame in skeleton.frames.iter().chain(&skeleton.urdf_base) {
        let at = panel.pixel(frame.pose.origin);
        area.draw(&PathElement::new(
            vec![panel.pixel(frame.body_origin), at],
            RGBColor(130, 130, 130).stroke_width(2),
        ))?;
        for (k, color) in [RED, GREEN_AXIS, BLUE].into_iter().enumerate() {
            let axis = [0, 1, 2].map(|i| frame.pose.rotation[i][k]);
            let end = panel.along(at, axis, 0.7 * AXIS_PIXELS);
            if end != at {
                arrow(area, at, end, color)?;
            }
        }
        labels.add((at.0 + 8, at.1 + 6), &frame.name, RGBColor(150, 0, 90), 13);
    }
    Ok(())
}

/// A line with a head at `to`.
fn arrow<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    from: (i32, i32),
    to: (i32, i32),
    color: RGBColor,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    area.draw(&PathElement::new(vec![from, to], color.stroke_width(2)))?;
    let (dx, dy) = (f64::from(to.0 - from.0), f64::from(to.1 - from.1));
    let length = dx.hypot(dy);
    if length < 1.0 {
        return Ok(());
    }
    let (ux, uy) = (dx / length, dy / length);
    let head = 8.0f64.min(0.5 * length);
    for side in [-1.0, 1.0] {
        let (c, s) = (0.9f64.cos(), side * 0.45f64.sin());
        let (hx, hy) = (-(ux * c - uy * s), -(uy * c + ux * s));
        let tip = (
            to.0 + (head * hx).round() as i32,
            to.1 + (head * hy).round() as i32,
        );
        area.draw(&PathElement::new(vec![to, tip], color.stroke_width(2)))?;
    }
    Ok(())
}

/// The centre-of-mass symbol: a ring with a cross.
fn center_of_mass<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    at: (i32, i32),
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    area.draw(&Circle::new(at, 6, WHITE.filled()))?;
    area.draw(&Circle::new(at, 6, BLACK.stroke_width(1)))?;
    area.draw(&PathElement::new(
        vec![(at.0 - 6, at.1), (at.0 + 6, at.1)],
        BLACK,
    ))?;
    area.draw(&PathElement::new(
        vec![(at.0, at.1 - 6), (at.0, at.1 + 6)],
        BLACK,
    ))?;
    Ok(())
}

/// A spring-damper from `top` to `bottom` as a zigzag; a ring where it points at the viewer.
fn spring<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    top: (i32, i32),
    bottom: (i32, i32),
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (dx, dy) = (f64::from(bottom.0 - top.0), f64::from(bottom.1 - top.1));
    let length = dx.hypot(dy);
    if length < 6.0 {
        return area.draw(&Circle::new(top, 7, PLATFORM.stroke_width(2)));
    }
    let (ux, uy) = (dx / length, dy / length);
    let (nx, ny) = (-uy, ux);
    let turns = 8;
    let mut points = vec![top];
    for k in 0..=2 * turns {
        let along = 0.15 + 0.7 * k as f64 / (2 * turns) as f64;
        let side = if k == 0 || k == 2 * turns {
            0.0
        } else if k % 2 == 0 {
            -6.0
        } else {
            6.0
        };
        points.push((
            (f64::from(top.0) + along * dx + side * nx).round() as i32,
            (f64::from(top.1) + along * dy + side * ny).round() as i32,
        ));
    }
    points.push(bottom);
    area.draw(&PathElement::new(points, PLATFORM.stroke_width(1)))
}

/// The static equilibrium of the generated model `name`'s platform (its six coordinates free,
/// the arms held at `q`, flat road), starting from `q`.
pub fn equilibrium(name: &str, q: &[f64]) -> Result<Vec<f64>> {
    struct Balance<'a>(&'a [f64]);
    impl generated::ModelVisitor for Balance<'_> {
        type Output = Result<Vec<f64>>;
        fn visit<
            M: generated::Kinematics<N, R, F>,
            const N: usize,
            const R: usize,
            const F: usize,
        >(
            self,
        ) -> Result<Vec<f64>> {
            use generated::runtime::{Applied, State, static_equilibrium};
            if R == 0 || N < 6 {
                anyhow::bail!("the model has no platform on springs to balance");
            }
            let guess = State {
                q: std::array::from_fn(|i| self.0.get(i).copied().unwrap_or(0.0)),
                qd: [0.0; N],
            };
            let free: [bool; N] = std::array::from_fn(|i| i < 6);
            let params = M::Params::default();
            let state =
                static_equilibrium::<M, N, R>(&params, &guess, &free, &[0.0; R], &Applied::NONE)?;
            Ok(state.q.to_vec())
        }
    }
    generated::models::visit(name, Balance(q)).ok_or_else(|| {
        anyhow!("`{name}` is not among the generated models; run `cargo xtask gen` and rebuild")
    })?
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn views_look_from_where_they_say() {
        // Up is up in the three views that show it; forward is right from the side and top.
        assert_eq!(View::Front.project([0.0, 0.0, 1.0]), (0.0, 1.0));
        assert_eq!(View::Side.project([0.0, 0.0, 1.0]), (0.0, 1.0));
        assert_eq!(View::Side.project([1.0, 0.0, 0.0]), (1.0, 0.0));
        assert_eq!(View::Top.project([1.0, 0.0, 0.0]), (1.0, 0.0));
        // Facing the robot from ahead, its left (+y) is on the viewer's right.
        assert_eq!(View::Front.project([0.0, 1.0, 0.0]), (1.0, 0.0));
        // The isometric view looks along (1, -1, 1): that direction collapses to a point, and
        // the three axes have equal length on the picture.
        let (u, v) = View::Isometric.project([1.0, -1.0, 1.0]);
        assert!(u.abs() < 1e-15 && v.abs() < 1e-15);
        let lengths = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]].map(|a| {
            let (u, v) = View::Isometric.project(a);
            u.hypot(v)
        });
        assert!((lengths[0] - lengths[1]).abs() < 1e-15 && (lengths[0] - lengths[2]).abs() < 1e-15);
    }

    #[test]
    fn grid_lines_are_bounded_wherever_the_window_is() {
        let lines: Vec<f64> = grid_lines(-1.0, 1.0, 0.5).collect();
        assert_eq!(lines, [-1.0, -0.5, 0.0, 0.5, 1.0]);
        // Far from the origin a step of 0.5 is below the coordinates' resolution: a loop that
        // adds it never ends; by index, the count is what it is, and bounded.
        assert!(grid_lines(1e17, 1e17 + 3.0, 0.5).count() <= MAX_GRID_LINES as usize);
        assert_eq!(
            grid_lines(0.0, 1e9, 1e-6).count(),
            0,
            "too many: none drawn"
        );
        assert_eq!(grid_lines(f64::NAN, 1.0, 0.5).count(), 0);
    }

    #[test]
    fn grid_steps_are_one_two_five() {
        assert_eq!(grid_step(8.0), 1.0);
        assert_eq!(grid_step(3.0), 0.5);
        assert_eq!(grid_step(1.2), 0.2);
        assert_eq!(metres(0.30000000000000004), "0.3");
        assert_eq!(metres(-0.0), "0");
    }
}
