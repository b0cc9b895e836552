//! What the wheels and the stability measures give at each sample of a run: the loads the
//! wheels exert, which are on the road, the measures over their polygon; and what the run must
//! say about them (lift-offs and landings, a margin below the scenario's threshold or below
//! zero, the stretches where a measure is undefined).

use generated::Kinematics;
use generated::runtime::{ContactChange, ContactEvent, stability};

use crate::scenario::{Measure, StabilityWarning};

/// The CSV columns after the frames: `load_<corner>` (the force each wheel exerts, zero off the
/// road), `contact_<corner>` (1 on the road, 0 off), then with three corners or more
/// `supporting` (the wheels on the road), `force_angle`, `moment_height`, `zmp_x`, `zmp_y`,
/// `zmp_margin` (each measure's least value over the polygon's edges; empty where undefined, and
/// the run says where).
pub fn columns(corners: &[&str]) -> Vec<String> {
    let mut columns: Vec<String> = corners.iter().map(|c| format!("load_{c}")).collect();
    columns.extend(corners.iter().map(|c| format!("contact_{c}")));
    if corners.len() >= 3 {
        columns.extend(
            [
                "supporting",
                "force_angle",
                "moment_height",
                "zmp_x",
                "zmp_y",
                "zmp_margin",
            ]
            .map(String::from),
        );
    }
    columns
}

/// The platform's tilt, rad, past which a machine without a support polygon has tipped over:
/// the run stops there, for nothing holds the platform on the road any more.
pub const TIPPED: f64 = 0.5;

/// The platform's tilt from its corners' upper points at `q` (see [`tilt_of`]).
fn tilt<M, const N: usize, const R: usize, const F: usize>(
    p: &M::Params,
    q: &[f64; N],
) -> Option<f64>
where
    M: Kinematics<N, R, F>,
{
    let mut points = [[0.0; 3]; R];
    M::corner_points(p, q, &mut points);
    tilt_of(&points)
}

/// The tilt, rad, of the rigid set of `points` (the corners' upper points, fixed on the
/// platform): the angle between the horizontal and the plane of the three points that span
/// the largest triangle; with every point on one line, the line's angle to the horizontal (how
/// far it tilts along the line, all that points on a line can show); `None` when the points are
/// one point, which shows no tilt at all.
pub fn tilt_of(points: &[[f64; 3]]) -> Option<f64> {
    let sub = |a: [f64; 3], b: [f64; 3]| -> [f64; 3] { std::array::from_fn(|i| a[i] - b[i]) };
    let norm = |a: [f64; 3]| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    let mut widest = (0.0, [0.0; 3]);
    let mut longest = (0.0, [0.0; 3]);
    for (i, &a) in points.iter().enumerate() {
        for (j, &b) in points.iter().enumerate().skip(i + 1) {
            let ab = sub(b, a);
            if norm(ab) > longest.0 {
                longest = (norm(ab), ab);
            }
            for &c in &points[j + 1..] {
                let ac = sub(c, a);
                let normal = [
                    ab[1] * ac[2] - ab[2] * ac[1],
                    ab[2] * ac[0] - ab[0] * ac[2],
                    ab[0] * ac[1] - ab[1] * ac[0],
                ];
                if norm(normal) > widest.0 {
                    widest = (norm(normal), normal);
                }
            }
        }
    }
    // A triangle whose area is a rounding error of its sides' is a line.
    if widest.0 > 1e-9 * longest.0 * longest.0 {
        let (area, normal) = widest;
        return Some((normal[2].abs() / area).clamp(0.0, 1.0).acos());
    }
    let (length, line) = longest;
    (length > 0.0).then(|| (line[2].abs() / length).clamp(0.0, 1.0).asin())
}

/// What a run has seen of its wheels and margins so far.
#[derive(Debug)]
pub struct Watch {
    corners: Vec<String>,
    linear: Vec<bool>,
    warning: Option<StabilityWarning>,
    /// First sample time at which each linear corner's load was not positive.
    pulled: Vec<Option<f64>>,
    /// The located lift-offs and landings, in time order.
    pub events: Vec<ContactEvent>,
    first_below_threshold: Option<(f64, f64)>,
    least: Option<(f64, f64)>,
    first_below_zero: Option<f64>,
    /// Stretches `[from, to]` of samples without a polygon, and without a zero-moment point.
    no_polygon: Vec<[f64; 2]>,
    no_zmp: Vec<[f64; 2]>,
    /// When the machine tipped over: fewer than three wheels on the road and the platform
    /// tilted past [`TIPPED`].
    pub tipped: Option<f64>,
    /// Whether the corners' upper points were one point when a tip-over was looked for, so
    /// that the platform's tilt could not be seen.
    no_tilt: bool,
    /// The longest time between two samples of one stretch (1.5 output intervals).
    gap: f64,
}

impl Watch {
    /// A watch of the corners `corners`, `linear` marking those the run keeps linear, sampled
    /// every `interval` seconds.
    pub fn new(
        corners: &[&str],
        linear: Vec<bool>,
        warning: Option<StabilityWarning>,
        interval: f64,
    ) -> Self {
        Watch {
            gap: 1.5 * interval,
            corners: corners.iter().map(|c| c.to_string()).collect(),
            pulled: vec![None; corners.len()],
            linear,
            warning,
            events: Vec::new(),
            first_below_threshold: None,
            least: None,
            first_below_zero: None,
            no_polygon: Vec::new(),
            no_zmp: Vec::new(),
            tipped: None,
            no_tilt: false,
        }
    }

    /// The row's part for a sample at `t`: loads as the linear model has them, the road under
    /// the corners, and `qdd` from the run.
    #[allow(clippy::too_many_arguments)]
    pub fn sample<M, const N: usize, const R: usize, const F: usize>(
        &mut self,
        p: &M::Params,
        t: f64,
        q: &[f64; N],
        qd: &[f64; N],
        qdd: &[f64; N],
        road: &[f64; R],
        loads: &[f64; R],
    ) -> Vec<f64>
    where
        M: Kinematics<N, R, F>,
    {
        let on_road: [bool; R] = std::array::from_fn(|i| self.linear[i] || loads[i] > 0.0);
        let exerted: [f64; R] = std::array::from_fn(|i| if on_road[i] { loads[i] } else { 0.0 });
        for ((pulled, &linear), &load) in self.pulled.iter_mut().zip(&self.linear).zip(loads) {
            if linear && load <= 0.0 && pulled.is_none() {
                *pulled = Some(t);
            }
        }
        let mut row: Vec<f64> = exerted.to_vec();
        row.extend(on_road.map(|on| if on { 1.0 } else { 0.0 }));
        if R < 3 {
            return row;
        }
        let supporting: [bool; R] = std::array::from_fn(|i| exerted[i] > 0.0);
        row.push(supporting.iter().filter(|&&s| s).count() as f64);
        match stability::<M, N, R, F>(p, q, qd, qdd, road, &supporting) {
            Ok(s) => {
                let zmp = s.zmp.unwrap_or([f64::NAN; 2]);
                let margin = s.zmp_margin.unwrap_or(f64::NAN);
                if s.zmp.is_none() {
                    extend(&mut self.no_zmp, t, self.gap);
                }
                row.extend([
                    s.force_angle_min(),
                    s.moment_height_min(),
                    zmp[0],
                    zmp[1],
                    margin,
                ]);
                self.margins(t, s.force_angle_min(), s.moment_height_min(), margin);
            }
            Err(_) => {
                extend(&mut self.no_polygon, t, self.gap);
                row.extend([f64::NAN; 5]);
                match tilt::<M, N, R, F>(p, q) {
                    Some(tilt) if tilt > TIPPED && self.tipped.is_none() => self.tipped = Some(t),
                    Some(_) => {}
                    None => self.no_tilt = true,
                }
            }
        }
        row
    }

    fn margins(&mut self, t: f64, force_angle: f64, moment_height: f64, zmp: f64) {
        if force_angle < 0.0 && self.first_below_zero.is_none() {
            self.first_below_zero = Some(t);
        }
        let Some(warning) = self.warning else { return };
        let value = match warning.measure {
            Measure::ForceAngle => force_angle,
            Measure::MomentHeight => moment_height,
            Measure::ZmpMargin => zmp,
        };
        if value.is_nan() {
            return;
        }
        if value < warning.threshold && self.first_below_threshold.is_none() {
            self.first_below_threshold = Some((t, value));
        }
        if self.least.is_none_or(|(_, least)| value < least) {
            self.least = Some((t, value));
        }
    }

    /// A line per lift-off and landing, and what the margins did before the first lift-off.
    pub fn notes(&self) -> Vec<String> {
        let mut notes: Vec<String> = self
            .events
            .iter()
            .map(|e| {
                let what = match e.change {
                    ContactChange::LiftOff => "leaves the road",
                    ContactChange::TouchDown => "lands",
                };
                format!(
                    "t = {:.6} s: the wheel at `{}` {what}",
                    e.t, self.corners[e.corner]
                )
            })
            .collect();
        if let Some(&[lost, _]) = self.no_polygon.first() {
            // The lift-off that left fewer than three wheels on the road.
            let last = self
                .events
                .iter()
                .rev()
                .find(|e| e.change == ContactChange::LiftOff && e.t <= lost);
            let (onset, which) = match last {
                Some(e) => (
                    e.t,
                    format!(" (the last to leave: `{}`)", self.corners[e.corner]),
                ),
                None => (lost, String::new()),
            };
            notes.push(format!(
                "t = {onset:.6} s: fewer than three wheels on the road{which}, no support polygon"
            ));
            if let (Some(warning), Some((below, _))) = (self.warning, self.first_below_threshold)
                && below <= onset
            {
                notes.push(format!(
                    "the {} margin had fallen below the threshold {} {} at t = {below} s, {:.3} s before",
                    warning.measure.name(),
                    warning.threshold,
                    warning.measure.unit(),
                    onset - below
                ));
            }
        }
        if let Some(zero) = self.first_below_zero {
            notes.push(format!(
                "the force-angle margin crossed zero at t = {zero} s: the wheels on the road pulled the machine down (only linear corners can)"
            ));
        }
        if let Some(t) = self.tipped {
            notes.push(format!(
                "the machine tipped over at t = {t} s (fewer than three wheels on the road, the platform tilted past {:.0}°): the run stops there",
                TIPPED.to_degrees()
            ));
        }
        notes
    }

    /// What the user must know: linear wheels that pulled, margins below the threshold,
    /// stretches where a measure is undefined.
    pub fn warnings(&self) -> Vec<String> {
        let mut warnings: Vec<String> = self
            .pulled
            .iter()
            .zip(&self.corners)
            .filter_map(|(t, corner)| {
                t.map(|t| format!("the wheel load at corner `{corner}` reached zero by t = {t} s (the first output sample where it is not positive): the wheel has left the ground, and the linear spring model pulls it back down, which a real wheel cannot do (`contact = \"unilateral\"` on the corner, or in the scenario, lets it leave)"))
            })
            .collect();
        if let (Some(warning), Some((t, value))) = (self.warning, self.first_below_threshold) {
            let (least_t, least) = self.least.unwrap_or((t, value));
            warnings.push(format!(
                "the {} margin fell below the scenario's threshold {} {} at t = {t} s ({value:.4}); its least was {least:.4} at t = {least_t} s",
                warning.measure.name(),
                warning.threshold,
                warning.measure.unit()
            ));
        }
        if self.no_tilt {
            warnings.push(format!(
                "the corners' upper points are all at one point: they show nothing of the platform's tilt, so the run cannot tell whether the machine tipped over (past {:.0}°) and does not stop for it",
                TIPPED.to_degrees()
            ));
        }
        for (stretches, what) in [
            (
                &self.no_polygon,
                "fewer than three wheels on the road (or all on one line): there is no support polygon and every stability measure is undefined (empty fields in the CSV)",
            ),
            (
                &self.no_zmp,
                "nothing pressed the machine onto the road (the net force points upwards): the zero-moment point is undefined (empty fields in the CSV)",
            ),
        ] {
            if let Some(list) = describe(stretches) {
                warnings.push(format!("{list}: {what}"));
            }
        }
        warnings
    }
}

/// Adds the sample at `t` to the last stretch when it follows it within `gap`, else starts a
/// new one.
fn extend(stretches: &mut Vec<[f64; 2]>, t: f64, gap: f64) {
    match stretches.last_mut() {
        Some(last) if t - last[1] <= gap => last[1] = t,
        _ => stretches.push([t, t]),
    }
}

fn describe(stretches: &[[f64; 2]]) -> Option<String> {
    if stretches.is_empty() {
        return None;
    }
    let shown: Vec<String> = stretches
        .iter()
        .take(5)
        .map(|[a, b]| format!("t = {a} to {b} s"))
        .collect();
    let more = stretches.len().saturating_sub(5);
    let tail = if more > 0 {
        format!(" and {more} more stretches")
    } else {
        String::new()
    };
    Some(format!("from {}{tail}", shown.join(", ")))
}

#[cfg(test)]
mod tests {
    use super::tilt_of;

    /// The corners of a 2 m by 1 m rectangle turned by `angle` about the x axis.
    fn rectangle(angle: f64) -> Vec<[f64; 3]> {
        let (s, c) = angle.sin_cos();
        [[1.0, 0.5], [1.0, -0.5], [-1.0, 0.5], [-1.0, -0.5]]
            .map(|[x, y]| [x, c * y, s * y])
            .to_vec()
    }

    #[test]
    fn the_tilt_is_the_angle_of_the_corners_plane() {
        for angle in [0.0, 0.1, 0.7, 1.2] {
            let tilt = tilt_of(&rectangle(angle)).unwrap();
            assert!((tilt - angle).abs() < 1e-12, "{angle}: {tilt}");
        }
        // The first three corners on one line: the plane comes from the others.
        let mut points = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        points.push([0.0, 0.6f64.cos(), 0.6f64.sin()]);
        assert!((tilt_of(&points).unwrap() - 0.6).abs() < 1e-12);
    }

    #[test]
    fn corners_on_a_line_show_its_angle_and_corners_at_a_point_none() {
        let line = [
            [0.0, 0.0, 0.0],
            [0.3f64.cos(), 0.0, 0.3f64.sin()],
            [0.0, 0.0, 0.0],
        ];
        assert!((tilt_of(&line).unwrap() - 0.3).abs() < 1e-12);
        assert_eq!(tilt_of(&[[0.2, 0.1, -0.1]; 4]), None);
    }
}
