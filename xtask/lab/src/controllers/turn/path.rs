//! The turn's path: straight, arc, straight, with the curvature ramped in and out.

use super::TurnSpec;
use crate::controllers::carry::PathPoint;

/// A straight, an arc to the left whose curvature ramps up linearly over `transition` metres
/// and down again (clothoids), and a straight, driven at constant speed from the origin. The
/// heading is the integral of the curvature; the position the integral of the heading's
/// direction, tabulated at [`PATH_STEP`] by Simpson's rule and interpolated.
#[derive(Clone, Debug)]
pub struct SmoothPath {
    speed: f64,
    straight: f64,
    transition: f64,
    /// Length of the arc at full curvature, m.
    full: f64,
    curvature: f64,
    /// Positions at every PATH_STEP of arc length.
    table: Vec<[f64; 2]>,
}

/// The arc length between two tabulated points of a [`SmoothPath`], m.
pub const PATH_STEP: f64 = 1e-3;

/// The longest path a turn takes to the end of its arc, m: a million tabulated points.
pub const MAX_PATH_LENGTH: f64 = 1e3;

impl SmoothPath {
    /// The path of a turn task.
    pub fn new(spec: &TurnSpec) -> Self {
        let angle = spec.arc.to_radians();
        // The ramps turn by κ t / 2 each: κ (full + t) = angle with full = R angle - t.
        let length = spec.radius * angle;
        let curvature = if length > 0.0 { angle / length } else { 0.0 };
        let mut path = SmoothPath {
            speed: spec.speed,
            straight: spec.straight,
            transition: spec.transition,
            full: (length - spec.transition).max(0.0),
            curvature,
            table: Vec::new(),
        };
        let total = path.curve_end() + 1.0;
        let steps = (total / PATH_STEP).ceil() as usize;
        let mut position = [0.0, 0.0];
        path.table.push(position);
        for k in 0..steps {
            let s = k as f64 * PATH_STEP;
            let direction = |s: f64| {
                let (sin, cos) = path.heading_at(s).0.sin_cos();
                [cos, sin]
            };
            let (a, m, b) = (
                direction(s),
                direction(s + 0.5 * PATH_STEP),
                direction(s + PATH_STEP),
            );
            for i in 0..2 {
                position[i] += PATH_STEP * (a[i] + 4.0 * m[i] + b[i]) / 6.0;
            }
            path.table.push(position);
        }
        path
    }

    fn curve_end(&self) -> f64 {
        self.straight + 2.0 * self.transition + self.full
    }

    /// Heading, curvature and the curvature's derivative in arc length at arc length `s`.
    fn heading_at(&self, s: f64) -> (f64, f64, f64) {
        let (k, t) = (self.curvature, self.transition);
        let u = s - self.straight;
        if u <= 0.0 {
            return (0.0, 0.0, 0.0);
        }
        let ramp = if t > 0.0 { k / t } else { 0.0 };
        if u < t {
            return (0.5 * ramp * u * u, ramp * u, ramp);
        }
        let entered = 0.5 * k * t;
        if u < t + self.full {
            return (entered + k * (u - t), k, 0.0);
        }
        let w = u - t - self.full;
        let turned = entered + k * self.full;
        if w < t {
            return (turned + k * w - 0.5 * ramp * w * w, k - ramp * w, -ramp);
        }
        (turned + entered, 0.0, 0.0)
    }

    /// The reference at time `t`.
    pub fn at(&self, t: f64) -> PathPoint {
        let v = self.speed;
        let s = v * t;
        let (heading, curvature, change) = self.heading_at(s);
        let (sin, cos) = heading.sin_cos();
        let end = self.table.len() - 1;
        let position = if s < end as f64 * PATH_STEP {
            let k = (s / PATH_STEP).floor() as usize;
            let f = s / PATH_STEP - k as f64;
            let (a, b) = (self.table[k], self.table[k + 1]);
            [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])]
        } else {
            let beyond = s - end as f64 * PATH_STEP;
            [
                self.table[end][0] + beyond * cos,
                self.table[end][1] + beyond * sin,
            ]
        };
        PathPoint {
            position,
            velocity: [v * cos, v * sin],
            acceleration: [-v * v * curvature * sin, v * v * curvature * cos],
            heading: [heading, v * curvature, v * v * change],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controllers::turn::Swing;

    fn spec(transition: f64) -> TurnSpec {
        TurnSpec {
            heading: "yaw".into(),
            straight: 2.0,
            radius: 3.0,
            arc: 120.0,
            speed: 3.0,
            road_depth: 0.5,
            transition,
            swing: Swing {
                coordinates: vec![],
                to: vec![],
                start: 0.0,
                duration: 1.0,
            },
            platform_gains: [4.0, 4.0],
            arm_gains: [400.0, 40.0],
            keep_wheels_down: None,
        }
    }

    /// Without ramps the path is the carry controller's, which has a closed form.
    #[test]
    fn without_ramps_the_path_is_the_straight_arc_straight() {
        let smooth = SmoothPath::new(&spec(0.0));
        let exact = crate::controllers::carry::Path {
            straight: 2.0,
            radius: 3.0,
            arc: 120f64.to_radians(),
            speed: 3.0,
        };
        for k in 0..60 {
            let t = 0.05 * k as f64;
            let (a, b) = (smooth.at(t), exact.at(t));
            for i in 0..2 {
                assert!(
                    (a.position[i] - b.position[i]).abs() < 1e-8,
                    "t = {t}: {:?} {:?}",
                    a.position,
                    b.position
                );
                assert!((a.velocity[i] - b.velocity[i]).abs() < 1e-12);
            }
            assert!((a.heading[0] - b.heading[0]).abs() < 1e-12);
        }
    }

    /// With ramps the heading turns by the whole angle, and velocity and heading are the time
    /// derivatives of position and heading.
    #[test]
    fn with_ramps_the_path_is_smooth_and_turns_by_its_angle() {
        let path = SmoothPath::new(&spec(1.5));
        let end = path.at(10.0);
        assert!((end.heading[0] - 120f64.to_radians()).abs() < 1e-12);
        let dt = 1e-6;
        for k in 0..80 {
            let t = 0.037 * k as f64;
            let (a, b) = (path.at(t), path.at(t + dt));
            for i in 0..2 {
                let rate = (b.position[i] - a.position[i]) / dt;
                // Linear interpolation between points PATH_STEP apart: a chord, off by κ PATH_STEP / 2.
                assert!(
                    (rate - a.velocity[i]).abs() < 1e-3,
                    "t = {t}: {rate} {}",
                    a.velocity[i]
                );
                let acceleration = (b.velocity[i] - a.velocity[i]) / dt;
                assert!((acceleration - a.acceleration[i]).abs() < 1e-3, "t = {t}");
            }
            let turn = (b.heading[0] - a.heading[0]) / dt;
            assert!((turn - a.heading[1]).abs() < 1e-5, "t = {t}");
        }
    }
}
