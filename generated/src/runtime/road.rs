//! The road under each suspension corner, as a function of time.
//!
//! Written by hand: in this crate only `src/models/` is generated.

use core::f64::consts::PI;

/// The road height under one corner as a function of time, with its rate.
#[derive(Clone, Debug, PartialEq)]
pub enum Road {
    /// Flat ground at height zero.
    Flat,
    /// `h(t) = amplitude · sin(2π / wavelength · (speed · t + offset))`, the paper's road
    /// (Table 1); `offset` is a distance, m.
    Sinusoid {
        /// Amplitude, m.
        amplitude: f64,
        /// Wavelength, m.
        wavelength: f64,
        /// Forward speed of the platform over the road, m/s.
        speed: f64,
        /// Distance added to `speed · t`, m (the paper's s_i).
        offset: f64,
    },
    /// A step from 0 to `height` at `time`.
    Step {
        /// When the step happens, s.
        time: f64,
        /// Height after the step, m.
        height: f64,
    },
    /// A smooth bump `height · (1 - cos(2π (t - start) / duration)) / 2` during
    /// `[start, start + duration]`, zero elsewhere.
    Bump {
        /// Start of the bump, s.
        start: f64,
        /// Duration of the bump, s.
        duration: f64,
        /// Peak height, m.
        height: f64,
    },
    /// Linear interpolation in a table of `(time, height)` points with increasing times; constant
    /// before the first and after the last point.
    Table {
        /// Times, s, strictly increasing.
        times: Vec<f64>,
        /// Heights, m, one per time.
        heights: Vec<f64>,
    },
}

impl Road {
    /// `(h(t), dh/dt(t))`.
    pub fn height_and_rate(&self, t: f64) -> (f64, f64) {
        match self {
            Road::Flat => (0.0, 0.0),
            Road::Sinusoid {
                amplitude,
                wavelength,
                speed,
                offset,
            } => {
                let k = 2.0 * PI / wavelength;
                let (sin, cos) = crate::math::sincos(k * (speed * t + offset));
                (amplitude * sin, amplitude * k * speed * cos)
            }
            Road::Step { time, height } => (if t >= *time { *height } else { 0.0 }, 0.0),
            Road::Bump {
                start,
                duration,
                height,
            } => {
                if t < *start || t > start + duration {
                    return (0.0, 0.0);
                }
                let w = 2.0 * PI / duration;
                let (sin, cos) = crate::math::sincos(w * (t - start));
                (0.5 * height * (1.0 - cos), 0.5 * height * w * sin)
            }
            Road::Table { times, heights } => table(times, heights, t),
        }
    }
}

fn table(times: &[f64], heights: &[f64], t: f64) -> (f64, f64) {
    let (Some(&first), Some(&last)) = (times.first(), times.last()) else {
        return (0.0, 0.0);
    };
    if t <= first {
        return (heights[0], 0.0);
    }
    if t >= last {
        return (heights[heights.len() - 1], 0.0);
    }
    // The first point after t; the table is short and sorted.
    let i = times.partition_point(|&x| x <= t);
    let (t0, t1, h0, h1) = (times[i - 1], times[i], heights[i - 1], heights[i]);
    let slope = (h1 - h0) / (t1 - t0);
    (h0 + slope * (t - t0), slope)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rate_by_difference(road: &Road, t: f64) -> f64 {
        let h = 1e-6;
        (road.height_and_rate(t + h).0 - road.height_and_rate(t - h).0) / (2.0 * h)
    }

    #[test]
    fn rates_are_the_derivatives_of_the_heights() {
        let roads = [
            Road::Sinusoid {
                amplitude: 0.09,
                wavelength: 0.6,
                speed: 2.0,
                offset: 1.0,
            },
            Road::Bump {
                start: 0.5,
                duration: 0.4,
                height: 0.1,
            },
            Road::Table {
                times: vec![0.0, 1.0, 3.0],
                heights: vec![0.0, 0.2, -0.2],
            },
        ];
        for road in &roads {
            for k in 0..40 {
                let t = 0.0371 + 0.0973 * k as f64;
                let (_, rate) = road.height_and_rate(t);
                let fd = rate_by_difference(road, t);
                assert!((rate - fd).abs() < 1e-6, "{road:?} at {t}: {rate} vs {fd}");
            }
        }
    }

    #[test]
    fn the_paper_road_starts_with_a_step() {
        let front = Road::Sinusoid {
            amplitude: 0.09,
            wavelength: 0.6,
            speed: 2.0,
            offset: 1.0,
        };
        let expected = 0.09 * (2.0 * PI / 0.6).sin();
        assert!((front.height_and_rate(0.0).0 - expected).abs() < 1e-15);
        assert_eq!(
            Road::Step {
                time: 1.0,
                height: 0.05
            }
            .height_and_rate(0.5),
            (0.0, 0.0)
        );
        assert_eq!(
            Road::Step {
                time: 1.0,
                height: 0.05
            }
            .height_and_rate(1.5),
            (0.05, 0.0)
        );
    }
}
