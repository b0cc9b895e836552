//! Trajectories of prescribed coordinates.
//!
//! Written by hand: in this crate only `src/models/` is generated.

/// A prescribed motion `q(t)` of one coordinate, with its first two derivatives.
#[derive(Clone, Debug, PartialEq)]
pub enum Trajectory {
    /// `q = value`.
    Constant(f64),
    /// `q = offset + amplitude · sin(frequency · t + phase)`, frequency in rad/s (the paper's
    /// arms: `0.15 sin(8t)` and `0.2 sin(4t)`).
    Sinusoid {
        /// Mean value.
        offset: f64,
        /// Amplitude.
        amplitude: f64,
        /// Angular frequency, rad/s.
        frequency: f64,
        /// Phase, rad.
        phase: f64,
    },
    /// Rest-to-rest quintic from `from` at `start` to `to` at `end` (zero rate and acceleration
    /// at both ends), constant outside.
    Quintic {
        /// Start time, s.
        start: f64,
        /// End time, s, after `start`.
        end: f64,
        /// Value at and before `start`.
        from: f64,
        /// Value at and after `end`.
        to: f64,
    },
}

impl Trajectory {
    /// `(q, qd, qdd)` at time `t`.
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        match self {
            Trajectory::Constant(v) => (*v, 0.0, 0.0),
            Trajectory::Sinusoid {
                offset,
                amplitude,
                frequency,
                phase,
            } => {
                let a = frequency * t + phase;
                let (s, c) = crate::math::sincos(a);
                (
                    offset + amplitude * s,
                    amplitude * frequency * c,
                    -amplitude * frequency * frequency * s,
                )
            }
            Trajectory::Quintic {
                start,
                end,
                from,
                to,
            } => {
                let duration = end - start;
                let tau = ((t - start) / duration).clamp(0.0, 1.0);
                let delta = to - from;
                // s(τ) = 10τ³ - 15τ⁴ + 6τ⁵ and its derivatives in τ.
                let s = tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau));
                let ds = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau);
                let dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau);
                (
                    from + delta * s,
                    delta * ds / duration,
                    delta * dds / (duration * duration),
                )
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_finite_differences() {
        let trajectories = [
            Trajectory::Sinusoid {
                offset: 0.1,
                amplitude: 0.15,
                frequency: 8.0,
                phase: 0.3,
            },
            Trajectory::Quintic {
                start: 0.5,
                end: 2.0,
                from: -0.3,
                to: 1.2,
            },
            Trajectory::Constant(0.7),
        ];
        let h = 1e-5;
        for tr in &trajectories {
            for k in 0..50 {
                let t = 0.013 + 0.05 * k as f64;
                let (_, qd, qdd) = tr.eval(t);
                let fd1 = (tr.eval(t + h).0 - tr.eval(t - h).0) / (2.0 * h);
                let fd2 = (tr.eval(t + h).1 - tr.eval(t - h).1) / (2.0 * h);
                assert!((qd - fd1).abs() < 1e-6, "{tr:?} at {t}");
                assert!((qdd - fd2).abs() < 1e-5, "{tr:?} at {t}");
            }
        }
    }

    #[test]
    fn a_quintic_goes_from_rest_to_rest() {
        let tr = Trajectory::Quintic {
            start: 1.0,
            end: 3.0,
            from: 0.5,
            to: -1.0,
        };
        assert_eq!(tr.eval(0.0), (0.5, 0.0, 0.0));
        assert_eq!(tr.eval(1.0), (0.5, 0.0, 0.0));
        let (q, qd, qdd) = tr.eval(3.0);
        assert!((q + 1.0).abs() < 1e-15 && qd.abs() < 1e-15 && qdd.abs() < 1e-15);
        assert!(
            (tr.eval(2.0).0 + 0.25).abs() < 1e-15,
            "halfway at the midpoint"
        );
    }
}
