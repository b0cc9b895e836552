//! The figures of a run: every time series against the reference when there is one, the
//! platform's path, the wheel loads, the stability margins, the carrying controller's figures.

use std::path::{Path, PathBuf};

use anyhow::Result;

use super::plot::Runs;
use crate::run::{Report, Table};

/// What the time-series figures are drawn from: the run, and the reference it is compared with.
struct Curves<'a> {
    report: &'a Report,
    t: Vec<f64>,
    reference: Option<(&'a Table, Vec<f64>)>,
    /// What the run and the reference are called in the figures.
    runs: Runs<'a>,
    /// The columns that the reference had too, as they are found.
    compared: std::cell::RefCell<Vec<String>>,
}

impl<'a> Curves<'a> {
    fn new(report: &'a Report, reference: Option<&'a Table>, runs: Runs<'a>) -> Result<Self> {
        let reference = match reference {
            Some(table) => {
                // Table::parse refuses a reference without one.
                let t = table.column("t").unwrap_or_default();
                Some((table, t))
            }
            None => None,
        };
        Ok(Curves {
            report,
            t: report.column("t")?,
            reference,
            runs,
            compared: Default::default(),
        })
    }

    /// Our column `name` against time, its values mapped by `f`, labelled `label`.
    fn ours<'l>(
        &self,
        name: &str,
        label: &'l str,
        f: fn(f64) -> f64,
    ) -> Result<super::plot::Series<'l>> {
        let values = self.report.column(name)?;
        Ok(super::plot::Series {
            label,
            points: self
                .t
                .iter()
                .copied()
                .zip(values.into_iter().map(f))
                .collect(),
        })
    }

    /// The reference's column `name` against its time, mapped and labelled as [`Curves::ours`].
    fn reference<'l>(
        &self,
        name: &str,
        label: &'l str,
        f: fn(f64) -> f64,
    ) -> Option<super::plot::Series<'l>> {
        let (table, t) = self.reference.as_ref()?;
        let values = table.column(name)?;
        self.compared.borrow_mut().push(name.to_string());
        Some(super::plot::Series {
            label,
            points: t.iter().copied().zip(values.into_iter().map(f)).collect(),
        })
    }

    /// One figure of the columns `names` (labelled `labels`) against time, at `path`.
    fn plot(
        &self,
        path: &Path,
        title: &str,
        unit: &str,
        names: &[&str],
        labels: &[&str],
        f: fn(f64) -> f64,
    ) -> Result<()> {
        let mut ours = Vec::new();
        let mut reference = Vec::new();
        for (name, label) in names.iter().zip(labels) {
            ours.push(self.ours(name, label, f)?);
            reference.extend(self.reference(name, label, f));
        }
        let runs = self.runs;
        super::plot::line_plot_against(path, title, "time (s)", unit, &ours, &reference, runs)
    }
}

/// Every column of the run whose name starts with `prefix`, against time, in one figure at
/// `path` (labelled without the prefix); `None` when there is no such column.
fn plot_prefixed(
    curves: &Curves,
    prefix: &str,
    path: &Path,
    title: &str,
    unit: &str,
) -> Result<Option<PathBuf>> {
    let names: Vec<&str> = curves
        .report
        .columns
        .iter()
        .map(String::as_str)
        .filter(|c| c.starts_with(prefix))
        .collect();
    if names.is_empty() {
        return Ok(None);
    }
    let labels: Vec<&str> = names.iter().map(|c| c.trim_start_matches(prefix)).collect();
    curves.plot(path, title, unit, &names, &labels, |v| v)?;
    Ok(Some(path.to_path_buf()))
}

/// The figures of a run, and the columns compared with a reference.
#[derive(Clone, Debug, Default)]
pub struct Figures {
    /// The files written.
    pub files: Vec<PathBuf>,
    /// The columns the reference had too and that were drawn against it.
    pub compared: Vec<String>,
}

/// Draws the paper's figures into `out`: the platform's height and each Euler angle against
/// time (Figs 4-6: pitch, roll, z), the forces of the prescribed coordinates, the paths of the
/// named frames (side view), the wheel loads and the stability margins. With a `reference` table, every time series
/// whose column the reference has too is drawn against it, with the difference below, the two
/// runs named by `runs`.
pub fn plot_report(
    report: &Report,
    model: &codegen::Model,
    out: &Path,
    reference: Option<&Table>,
    runs: Runs,
) -> Result<Figures> {
    use super::plot::{Series, line_plot};
    let curves = Curves::new(report, reference, runs)?;
    let mut written = Vec::new();
    if let Some(platform) = &model.platform {
        let names = &platform.coordinate_names;
        let path = out.join(format!("{}.png", names[2]));
        let title = format!("Platform height {}", names[2]);
        curves.plot(
            &path,
            &title,
            "height (m)",
            &[&names[2]],
            &[&names[2]],
            |v| v,
        )?;
        written.push(path);
        for name in &names[3..] {
            let path = out.join(format!("{name}.png"));
            let unit = format!("{name} (deg)");
            let title = format!("Platform {name}");
            curves.plot(&path, &title, &unit, &[name], &[name], f64::to_degrees)?;
            written.push(path);
        }
    }
    let prefixed = [
        (
            "tau_",
            "joint_torques.png",
            "Generalized forces of the prescribed coordinates",
            "torque (N m) or force (N)",
        ),
        (
            "load_",
            "wheel_loads.png",
            "Wheel loads (spring-damper force along the vertical)",
            "load (N)",
        ),
    ];
    for (prefix, file, title, unit) in prefixed {
        if let Some(path) = plot_prefixed(&curves, prefix, &out.join(file), title, unit)? {
            written.push(path);
        }
    }
    let margins = [
        (
            "force_angle",
            "Force-angle stability margin, least over the support polygon's edges",
            "margin (N rad)",
        ),
        (
            "zmp_margin",
            "Zero-moment point's distance inside the support polygon",
            "distance (m)",
        ),
    ];
    for (name, title, unit) in margins {
        if report.columns.iter().any(|c| c == name) {
            let path = out.join(format!("{name}.png"));
            curves.plot(&path, title, unit, &[name], &[name], |v| v)?;
            written.push(path);
        }
    }
    let t = &curves.t;
    let frames: Vec<&str> = report
        .columns
        .iter()
        .filter_map(|c| c.strip_suffix("_x"))
        .filter(|f| report.columns.iter().any(|c| *c == format!("{f}_z")))
        .filter(|f| model.frames.iter().any(|m| m.name == *f))
        .collect();
    if !frames.is_empty() {
        let mut series = Vec::new();
        for f in &frames {
            let x = report.column(&format!("{f}_x"))?;
            let z = report.column(&format!("{f}_z"))?;
            series.push(Series {
                label: f,
                points: x.into_iter().zip(z).collect(),
            });
        }
        let path = out.join("frame_paths.png");
        line_plot(
            &path,
            "Paths of the named frames, side view",
            "x (m)",
            "z (m)",
            &series,
        )?;
        written.push(path);
    }
    if report.columns.iter().any(|c| c == "path_x") {
        written.extend(plot_carry(&curves, model, t, out)?);
    }
    Ok(Figures {
        files: written,
        compared: curves.compared.into_inner(),
    })
}

/// The size of the object's errors in a carry run and in the run it is compared with, on a
/// logarithmic axis (two laws' errors differ by orders of magnitude): the position error's
/// length in mm and the orientation error's angle in mrad, each run's named.
fn plot_error_magnitudes(curves: &Curves, path: &Path) -> Result<()> {
    use super::plot::{Series, log_plot};
    let Some((table, t_reference)) = &curves.reference else {
        return Ok(());
    };
    let position = |x: &[f64], y: &[f64], z: &[f64]| -> Vec<f64> {
        (0..x.len())
            .map(|i| 1e3 * (x[i] * x[i] + y[i] * y[i] + z[i] * z[i]).sqrt())
            .collect()
    };
    let ours = |name: &str| curves.report.column(name);
    let theirs = |name: &str| {
        curves.compared.borrow_mut().push(name.to_string());
        table
            .column(name)
            .ok_or_else(|| anyhow::anyhow!("the reference has no column `{name}`"))
    };
    let [x, y, z, angle] = [
        "object_error_x",
        "object_error_y",
        "object_error_z",
        "object_error_angle",
    ];
    let our_position = position(&ours(x)?, &ours(y)?, &ours(z)?);
    let their_position = position(&theirs(x)?, &theirs(y)?, &theirs(z)?);
    let milli = |v: Vec<f64>| -> Vec<f64> { v.into_iter().map(|a| 1e3 * a).collect() };
    let (our_angle, their_angle) = (milli(ours(angle)?), milli(theirs(angle)?));
    let on = |t: &[f64], v: Vec<f64>| t.iter().copied().zip(v).collect::<Vec<_>>();
    let Runs { ours, reference } = curves.runs;
    let pair = |a: Vec<(f64, f64)>, b: Vec<(f64, f64)>| {
        vec![
            Series {
                label: ours,
                points: a,
            },
            Series {
                label: reference,
                points: b,
            },
        ]
    };
    let panels = [
        (
            "position error (mm)",
            pair(on(&curves.t, our_position), on(t_reference, their_position)),
        ),
        (
            "orientation error (mrad)",
            pair(on(&curves.t, our_angle), on(t_reference, their_angle)),
        ),
    ];
    let title = "Size of the object's position and orientation errors";
    log_plot(path, title, "time (s)", &panels)
}

/// The figures of a carry run (crate::controllers::carry): the platform's path in the plane against the
/// path's reference, the object's position and orientation errors, and each constraint's squeeze
/// against its command; with a reference run (another law on the same run, say), the errors and
/// the squeezes against that run's instead.
fn plot_carry(
    curves: &Curves,
    model: &codegen::Model,
    t: &[f64],
    out: &Path,
) -> Result<Vec<PathBuf>> {
    use super::plot::{Series, line_plot};
    let report = curves.report;
    let mut written = Vec::new();
    let names = match &model.platform {
        Some(p) => [p.coordinate_names[0].clone(), p.coordinate_names[1].clone()],
        None => ["x".to_string(), "y".to_string()],
    };
    let plane = |x: &str, y: &str| -> Result<Vec<(f64, f64)>> {
        Ok(report
            .column(x)?
            .into_iter()
            .zip(report.column(y)?)
            .collect())
    };
    let path = out.join("platform_path.png");
    line_plot(
        &path,
        "Platform path in the plane",
        "x (m)",
        "y (m)",
        &[
            Series {
                label: "reference",
                points: plane("path_x", "path_y")?,
            },
            Series {
                label: "platform",
                points: plane(&names[0], &names[1])?,
            },
        ],
    )?;
    written.push(path);
    let millimetres = |name: &str| -> Result<Vec<(f64, f64)>> {
        Ok(t.iter()
            .copied()
            .zip(report.column(name)?.into_iter().map(|x| 1e3 * x))
            .collect())
    };
    let path = out.join("object_error.png");
    let title = "Object position error (target minus actual) and orientation error";
    let errors = [
        "object_error_x",
        "object_error_y",
        "object_error_z",
        "object_error_angle",
    ];
    let labels = ["x (mm)", "y (mm)", "z (mm)", "angle (mrad)"];
    if curves.reference.is_some() {
        plot_error_magnitudes(curves, &path)?;
        written.push(path);
    } else {
        let series: Vec<Series> = errors
            .iter()
            .zip(labels)
            .map(|(name, label)| {
                Ok(Series {
                    label,
                    points: millimetres(name)?,
                })
            })
            .collect::<Result<_>>()?;
        line_plot(&path, title, "time (s)", "error (mm, mrad)", &series)?;
        written.push(path);
    }
    let command = report.column("squeeze_command")?;
    for squeeze in report.columns.iter().filter(|c| c.ends_with("_squeeze")) {
        let path = out.join(format!("{squeeze}.png"));
        if curves.reference.is_some() {
            let title = "Squeeze (internal force between the hands)";
            curves.plot(&path, title, "force (N)", &[squeeze], &[squeeze], |x| x)?;
            written.push(path);
            continue;
        }
        line_plot(
            &path,
            "Squeeze (internal force between the hands) and its command",
            "time (s)",
            "force (N)",
            &[
                Series {
                    label: "command",
                    points: t.iter().copied().zip(command.iter().copied()).collect(),
                },
                Series {
                    label: squeeze,
                    points: t.iter().copied().zip(report.column(squeeze)?).collect(),
                },
            ],
        )?;
        written.push(path);
    }
    Ok(written)
}
