//! What a run gives: its samples and warnings ([`Report`]), the CSV rows, the columns' names,
//! and the forces a scenario applies at a time; shared by the plain and the constrained run.

use std::time::Duration;

use anyhow::{Result, anyhow};
use generated::runtime::Applied;

use crate::scenario::Load;

/// The outcome of a run: a table of samples and what it took.
#[derive(Clone, Debug)]
pub struct Report {
    /// Column names: `t`, every coordinate, every `<coordinate>_rate`, `tau_<coordinate>` for
    /// every prescribed coordinate (the generalized force it needs), `<frame>_x`, `_y`, `_z` for
    /// every named frame (its origin, inertial frame), then `load_<corner>` for every corner
    /// (the force the wheel exerts), `contact_<corner>` and the stability measures (see
    /// [`crate::run::support::columns`]).
    pub columns: Vec<String>,
    /// One row per `stride`-th output sample (every sample of a run of at most
    /// [`KEPT_ROWS`]); the CSV a run streams has every one.
    pub rows: Vec<Vec<f64>>,
    /// How many samples each row of `rows` stands for.
    pub stride: usize,
    /// What the run noticed and the user must know: a wheel load that reached zero (the wheel
    /// left the ground), with the corner and the time.
    pub warnings: Vec<String>,
    /// What happened that the user will want to know: each wheel's lift-off and landing with
    /// its time, when the stability margin crossed zero.
    pub notes: Vec<String>,
    /// The located lift-offs and landings of unilateral wheels, in time order.
    pub events: Vec<generated::runtime::ContactEvent>,
    /// The initial coordinates (the static equilibrium when the scenario asks for one).
    pub initial: Vec<f64>,
    /// Accepted integrator steps.
    pub steps: usize,
    /// Wall time of the integration.
    pub wall: Duration,
}

impl Report {
    /// The column named `name`, or an error naming the columns there are.
    pub fn column(&self, name: &str) -> Result<Vec<f64>> {
        let k = self
            .columns
            .iter()
            .position(|c| c == name)
            .ok_or_else(|| anyhow!("no column `{name}` in {:?}", self.columns))?;
        Ok(self.rows.iter().map(|r| r[k]).collect())
    }

    /// The CSV text of the rows held: a header line, then one line per row at full precision.
    pub fn csv(&self) -> String {
        let mut out = self.columns.join(",");
        out.push('\n');
        for row in &self.rows {
            out.push_str(&csv_line(row));
        }
        out
    }
}

/// A run's output times, written as the decimals its grid is given in: the `k`-th sample is
/// at `k * interval`, which in f64 is `0.35000000000000003` for `35 * 0.01`; the CSV and the
/// messages have `0.35`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeGrid {
    /// `10^d` for the `d` decimals of the interval and the duration, when both have a few.
    scale: Option<f64>,
}

impl TimeGrid {
    /// The grid of a run of `duration` s sampled every `interval` s.
    pub fn new(duration: f64, interval: f64) -> Self {
        let decimals = |x: f64| {
            (0..=9).find(|&d| {
                let scaled = x * 10f64.powi(d);
                (scaled - scaled.round()).abs() <= 1e-9 * scaled.abs().max(1.0)
            })
        };
        let scale = match (decimals(duration), decimals(interval)) {
            (Some(a), Some(b)) => Some(10f64.powi(a.max(b))),
            _ => None,
        };
        TimeGrid { scale }
    }

    /// `t` rounded to the grid's decimals when it is within rounding of them, else `t`.
    pub fn round(self, t: f64) -> f64 {
        let Some(scale) = self.scale else { return t };
        let scaled = t * scale;
        if (scaled - scaled.round()).abs() <= 1e-6 {
            scaled.round() / scale
        } else {
            t
        }
    }
}

/// A ratio such as a run's speed against real time, with two significant digits at least
/// (`250`, `53`, `4.2`, `0.043`), never `0`.
pub fn significant(x: f64) -> String {
    if !x.is_finite() || x <= 0.0 || x >= 10.0 {
        return format!("{x:.0}");
    }
    let decimals = (1.0 - x.log10().floor()).max(1.0) as usize;
    format!("{x:.decimals$}")
}

/// The most rows a [`Report`] holds (for the figures and the summary); a longer run keeps every
/// k-th sample in memory and streams all of them to its CSV.
pub const KEPT_ROWS: usize = 100_000;

/// One CSV line of a row, at full precision (the shortest decimals that read back to the same
/// number, by zmij: several times faster than `format!`, which took a tenth of a short run's
/// wall time); a value the run could not define (not finite: a stability measure without a
/// support polygon) is an empty field.
pub(crate) fn csv_line(row: &[f64]) -> String {
    let mut line = String::with_capacity(24 * row.len() + 1);
    let mut decimal = zmij::Buffer::new();
    for (i, x) in row.iter().enumerate() {
        if i > 0 {
            line.push(',');
        }
        if x.is_finite() {
            line.push_str(decimal.format_finite(*x));
        }
    }
    line.push('\n');
    line
}

/// The applied forces of the scenario at time `t`.
pub(crate) fn applied<const N: usize>(forces: &[crate::scenario::Force], t: f64) -> Applied<N> {
    let mut out = Applied::NONE;
    for f in forces.iter().filter(|f| f.start <= t && t < f.end) {
        match f.load {
            Load::Coordinate { index, value } => out.joint[index] += value,
            Load::Platform(w) => {
                for (o, x) in out.wrench.iter_mut().zip(w) {
                    *o += x;
                }
            }
        }
    }
    out
}

/// Every CSV column named once. Columns are named from the model's names (`<coordinate>`,
/// `<coordinate>_rate`, `tau_<coordinate>`, `<frame>_x`, `load_<corner>`, `<constraint>_fx`),
/// and names the model validator accepts can spell one column twice (a coordinate `tau_t0` beside
/// the torque of a prescribed `t0`, a coordinate named `t`): the run is refused before anything is
/// written, rather than writing a CSV that no reader can take apart.
pub fn unique_columns(columns: &[String]) -> Result<()> {
    for (i, column) in columns.iter().enumerate() {
        if let Some(j) = columns[..i].iter().position(|c| c == column) {
            anyhow::bail!(
                "the CSV would have two columns `{column}` (columns {} and {}): the columns are named `t`, `<coordinate>`, `<coordinate>_rate`, `tau_<coordinate>`, `<frame>_x|y|z`, `load_<corner>` and `<constraint>_fx...`, and the model's names spell this one twice; rename a coordinate, frame, corner or constraint",
                j + 1,
                i + 1
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{TimeGrid, significant};

    #[test]
    fn sample_times_read_as_the_grid_is_written() {
        let grid = TimeGrid::new(1.0, 0.01);
        assert_eq!(35.0 * 0.01, 0.35000000000000003);
        assert_eq!(grid.round(35.0 * 0.01).to_string(), "0.35");
        assert_eq!(grid.round(82.0 * 0.01).to_string(), "0.82");
        // A duration off the grid keeps its own decimals at the last sample.
        let grid = TimeGrid::new(1.005, 0.01);
        assert_eq!(grid.round(1.005).to_string(), "1.005");
        // A grid with no decimal writing leaves the times as they are.
        let third = 1.0 / 3.0;
        assert_eq!(TimeGrid::new(1.0, third).round(2.0 * third), 2.0 * third);
    }

    #[test]
    fn ratios_keep_two_significant_digits() {
        for (x, shown) in [
            (253.7, "254"),
            (53.2, "53"),
            (4.23, "4.2"),
            (0.0432, "0.043"),
            (0.5, "0.50"),
        ] {
            assert_eq!(significant(x), shown);
        }
    }
}
