//! Line plots as PNG, with an embedded font so they render on a machine without system fonts.

use std::path::Path;
use std::sync::Once;

use anyhow::{Result, anyhow};
use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::pictures::glyphs::Glyphs;

mod log;

pub use log::log_plot;

/// One named curve of `(x, y)` points.
pub struct Series<'a> {
    /// Legend label.
    pub label: &'a str,
    /// The points.
    pub points: Vec<(f64, f64)>,
}

pub(crate) fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // DejaVu Sans from the `dejavu` crate: no system font is needed.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

pub(crate) const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// The series without their points that are not finite.
fn defined<'l>(series: &[Series<'l>]) -> Vec<Series<'l>> {
    series
        .iter()
        .map(|s| Series {
            label: s.label,
            points: s
                .points
                .iter()
                .copied()
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect(),
        })
        .collect()
}

/// The pieces of a curve between its points that are not finite (a stability measure where
/// the run could not define it): each is drawn on its own, so that the curve has a gap there
/// rather than a straight line across.
fn segments(points: &[(f64, f64)]) -> Vec<&[(f64, f64)]> {
    points
        .split(|(x, y)| !(x.is_finite() && y.is_finite()))
        .filter(|piece| !piece.is_empty())
        .collect()
}

/// The stretches `[from, to]` of x where a curve is undefined: from its last defined point
/// before a gap to its first after it (or to the first or last x of the run).
fn gaps(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start: Option<f64> = None;
    let mut last_defined: Option<f64> = None;
    for &(x, y) in points.iter().filter(|(x, _)| x.is_finite()) {
        if y.is_finite() {
            if let Some(from) = start.take() {
                out.push((from, x));
            }
            last_defined = Some(x);
        } else if start.is_none() {
            start = Some(last_defined.unwrap_or(x));
        }
    }
    if let (Some(from), Some(&(end, _))) = (start, points.iter().rfind(|(x, _)| x.is_finite())) {
        out.push((from, end));
    }
    out
}

/// For each series, the first one before it that it lies on: the same x, and y within
/// [`OVERLAP`] of the figure's y span everywhere (a few pixels). It is drawn dashed over that one
/// and named so in the legend, for a curve hidden under another tells the reader nothing (the
/// two arms' nearly equal torques on a symmetric road).
fn coincident(series: &[Series]) -> Vec<Option<usize>> {
    let (lo, hi) = series
        .iter()
        .flat_map(|s| &s.points)
        .filter(|(_, y)| y.is_finite())
        .fold((f64::MAX, f64::MIN), |(lo, hi), (_, y)| {
            (lo.min(*y), hi.max(*y))
        });
    let tolerance = OVERLAP * (hi - lo).max(0.0);
    let on = |a: &Series, b: &Series| {
        a.points.len() == b.points.len()
            && a.points
                .iter()
                .zip(&b.points)
                .all(|(p, q)| p.0 == q.0 && (p.1 == q.1 || (p.1 - q.1).abs() <= tolerance))
    };
    (0..series.len())
        .map(|k| (0..k).find(|&j| on(&series[j], &series[k])))
        .collect()
}

/// How close two curves are, as a fraction of the figure's y span, for one to hide the other:
/// 4.6 pixels of the 460 of a figure.
const OVERLAP: f64 = 0.01;

/// The smallest box of the figure: x over every point whose x is finite (a curve undefined at
/// the start still has its axis from there), y over the points defined.
fn figure_bounds<'a>(
    curves: impl Iterator<Item = &'a [(f64, f64)]>,
) -> Option<((f64, f64), (f64, f64))> {
    let (mut x, mut y) = ((f64::MAX, f64::MIN), (f64::MAX, f64::MIN));
    for &(px, py) in curves.flatten().filter(|(px, _)| px.is_finite()) {
        x = (x.0.min(px), x.1.max(px));
        if py.is_finite() {
            y = (y.0.min(py), y.1.max(py));
        }
    }
    (x.0 <= x.1 && y.0 <= y.1).then_some((x, y))
}

/// Draws `series` against a shared x axis into a 1000 x 500 PNG at `path`.
pub fn line_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<()> {
    line_plot_against(path, title, x_label, y_label, series, &[], Runs::DEFAULT)
}

/// What the two runs of a compared figure are called in its legend and on its difference axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Runs<'a> {
    /// The run drawn as lines.
    pub ours: &'a str,
    /// The run drawn as bands under them.
    pub reference: &'a str,
}

impl Runs<'_> {
    /// "ours" against "reference".
    pub const DEFAULT: Runs<'static> = Runs {
        ours: "ours",
        reference: "reference",
    };
}

/// [`line_plot`] with the curves of `reference` that share a label with one of `series` drawn
/// under it (a wide pale band of the same colour), and each difference `ours − reference`
/// on a second axis below (the reference interpolated linearly at our x values), the two runs
/// named by `runs`: the paper's Figures 4-6 overlay Adams and Maple so. Without a matching
/// reference curve the figure is the plain one.
#[allow(clippy::too_many_arguments)]
pub fn line_plot_against(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    reference: &[Series],
    runs: Runs,
) -> Result<()> {
    register_font();
    // A value a run could not define (a stability measure without a support polygon) is not
    // drawn: the curve has a gap there, shaded when the figure has one curve.
    let pairs: Vec<(usize, &Series)> = series
        .iter()
        .enumerate()
        .filter_map(|(k, s)| {
            reference
                .iter()
                .find(|r| r.label == s.label)
                .map(|r| (k, r))
        })
        .collect();
    let (finite, finite_reference) = (defined(series), defined(reference));
    let differences: Vec<(usize, Vec<(f64, f64)>)> = pairs
        .iter()
        .map(|&(k, r)| {
            let r = finite_reference.iter().find(|f| f.label == r.label);
            (
                k,
                difference(&finite[k].points, r.map_or(&[][..], |r| &r.points)),
            )
        })
        .collect();
    let Some(((x_min, x_max), (y_min, y_max))) = figure_bounds(
        series
            .iter()
            .chain(pairs.iter().map(|(_, r)| *r))
            .map(|s| &s.points[..]),
    ) else {
        return Err(anyhow!("nothing to plot in {}", path.display()));
    };
    let undefined = match series {
        [only] => gaps(&only.points),
        _ => Vec::new(),
    };
    let same_as = coincident(series);
    let legend = legend(series, &pairs, &same_as, !undefined.is_empty(), runs);
    let legend_rows = legend_rows(&legend, WIDTH - 110);
    let header = 40 + 24 * legend_rows.len() as u32;
    let plot_height = 460 + header;
    let height = if pairs.is_empty() {
        plot_height
    } else {
        plot_height + 220
    };
    let root = Glyphs::new(BitMapBackend::new(path, (WIDTH, height))).into_drawing_area();
    let draw = |e: DrawingAreaErrorKind<_>| anyhow!("drawing {}: {e:?}", path.display());
    root.fill(&WHITE).map_err(draw)?;
    let (head, rest) = root.split_vertically(header);
    draw_head(&head, title, &legend_rows).map_err(draw)?;
    let (top, bottom) = if pairs.is_empty() {
        (rest, None)
    } else {
        let (top, bottom) = rest.split_vertically(460);
        (top, Some(bottom))
    };
    let margin = ((y_max - y_min) * 0.05).max(1e-9);
    let y_range = (y_min - margin, y_max + margin);
    let mut chart = ChartBuilder::on(&top)
        .margin(15)
        .margin_top(5)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(x_min..x_max, y_range.0..y_range.1)
        .map_err(draw)?;
    chart
        .configure_mesh()
        .x_desc(if bottom.is_some() { "" } else { x_label })
        .y_desc(y_label)
        .x_label_formatter(&|x| tick(on_axis(*x, x_max - x_min)))
        .y_label_formatter(&|y| tick(on_axis(*y, y_range.1 - y_range.0)))
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()
        .map_err(draw)?;
    for &(from, to) in &undefined {
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(from, y_range.0), (to, y_range.1)],
                UNDEFINED.filled(),
            )))
            .map_err(draw)?;
    }
    for &(k, r) in &pairs {
        for piece in segments(&r.points) {
            chart
                .draw_series(LineSeries::new(piece.iter().copied(), band(k)))
                .map_err(draw)?;
        }
    }
    for (k, s) in series.iter().enumerate() {
        for piece in segments(&s.points) {
            let points = piece.iter().copied();
            if same_as[k].is_some() {
                chart
                    .draw_series(DashedLineSeries::new(points, 10, 8, line(k)))
                    .map_err(draw)?;
            } else {
                chart
                    .draw_series(LineSeries::new(points, line(k)))
                    .map_err(draw)?;
            }
        }
    }
    if let Some(bottom) = bottom {
        let label = format!("{} − {}", runs.ours, runs.reference);
        draw_differences(&bottom, (x_label, &label), (x_min, x_max), &differences).map_err(draw)?;
    }
    root.present().map_err(draw)?;
    Ok(())
}

/// The legend: each curve's sample (over its reference's band when it has one, dashed when it
/// lies on another curve), then what band, line and the shading of `undefined` stand for;
/// nothing for a single curve.
fn legend(
    series: &[Series],
    pairs: &[(usize, &Series)],
    same_as: &[Option<usize>],
    undefined: bool,
    runs: Runs,
) -> Vec<Entry> {
    let mut legend: Vec<Entry> = series
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let compared = pairs.iter().any(|&(j, _)| j == k);
            let mut samples = if compared {
                vec![Sample::Solid(band(k)), Sample::Solid(line(k))]
            } else {
                vec![Sample::Solid(line(k))]
            };
            let label = match same_as[k] {
                Some(j) => {
                    samples = vec![Sample::Dashed(line(k))];
                    format!("{} (dashed, on {})", s.label, series[j].label)
                }
                None => s.label.to_string(),
            };
            (label, samples)
        })
        .collect();
    if !pairs.is_empty() {
        let grey = RGBColor(110, 110, 110);
        legend.push((
            runs.reference.into(),
            vec![Sample::Solid(grey.mix(0.3).stroke_width(7))],
        ));
        legend.push((runs.ours.into(), vec![Sample::Solid(grey.stroke_width(2))]));
    }
    if undefined {
        legend.push((
            "undefined".into(),
            vec![Sample::Solid(UNDEFINED.stroke_width(12))],
        ));
    }
    if legend.len() < 2 {
        legend.clear();
    }
    legend
}

/// A legend entry: the label and the line styles drawn over each other as its sample.
type Entry = (String, Vec<Sample>);

/// One line of a legend entry's sample.
#[derive(Clone, Copy)]
enum Sample {
    /// A line as the curve is drawn.
    Solid(ShapeStyle),
    /// Two dashes, for a curve drawn dashed over the one it coincides with.
    Dashed(ShapeStyle),
}

/// The shade of a stretch where the figure's measure is undefined.
const UNDEFINED: RGBAColor = RGBAColor(120, 120, 120, 0.15);

/// Width of every figure, pixels.
const WIDTH: u32 = 1000;

/// Our curve `k`: a solid line of its colour.
fn line(k: usize) -> ShapeStyle {
    COLORS[k % COLORS.len()].stroke_width(2)
}

/// The reference of our curve `k`: a wide pale band of the same colour, under it.
fn band(k: usize) -> ShapeStyle {
    COLORS[k % COLORS.len()].mix(0.3).stroke_width(7)
}

/// Width of a legend entry: its sample line, its label (at 15 px, about 8 px a character) and
/// the space after it.
fn entry_width(label: &str) -> u32 {
    30 + 8 * label.chars().count() as u32 + 24
}

/// The legend's entries in rows that fit in `width` pixels.
fn legend_rows(legend: &[Entry], width: u32) -> Vec<Vec<Entry>> {
    let mut rows: Vec<Vec<Entry>> = Vec::new();
    let mut used = width;
    for entry in legend {
        let w = entry_width(&entry.0);
        if used + w > width {
            rows.push(Vec::new());
            used = 0;
        }
        used += w;
        rows.last_mut()
            .expect("a row was pushed")
            .push(entry.clone());
    }
    rows
}

/// The title, and under it the legend, outside the plot so that it covers no curve.
fn draw_head<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    rows: &[Vec<Entry>],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let centered =
        ("sans-serif", 24)
            .into_font()
            .color(&BLACK)
            .pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Center,
                plotters::style::text_anchor::VPos::Top,
            ));
    area.draw(&Text::new(
        title.to_string(),
        ((WIDTH / 2) as i32, 8),
        centered,
    ))?;
    for (r, row) in rows.iter().enumerate() {
        let y = 50 + 24 * r as i32;
        let mut x = 95;
        for (label, samples) in row {
            for sample in samples {
                match *sample {
                    Sample::Solid(style) => {
                        area.draw(&PathElement::new(vec![(x, y), (x + 24, y)], style))?
                    }
                    Sample::Dashed(style) => {
                        area.draw(&PathElement::new(vec![(x, y), (x + 9, y)], style))?;
                        area.draw(&PathElement::new(vec![(x + 15, y), (x + 24, y)], style))?;
                    }
                }
            }
            area.draw(&Text::new(
                label.clone(),
                (x + 30, y - 9),
                ("sans-serif", 15).into_font().color(&BLACK),
            ))?;
            x += entry_width(label) as i32;
        }
    }
    Ok(())
}

/// The smallest box holding every point of `curves`, `None` when there is none.
fn bounds<'a>(curves: impl Iterator<Item = &'a [(f64, f64)]>) -> Option<((f64, f64), (f64, f64))> {
    let (mut x_min, mut x_max, mut y_min, mut y_max) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in curves.flatten() {
        (x_min, x_max, y_min, y_max) = (x_min.min(x), x_max.max(x), y_min.min(y), y_max.max(y));
    }
    (x_min <= x_max).then_some(((x_min, x_max), (y_min, y_max)))
}

/// `ours − reference` at each of our points inside the reference's x range, the reference
/// interpolated linearly (its x increasing).
fn difference(ours: &[(f64, f64)], reference: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(ours.len());
    let mut j = 0;
    for &(x, y) in ours {
        while j + 1 < reference.len() && reference[j + 1].0 < x {
            j += 1;
        }
        let Some(&(x1, y1)) = reference.get(j + 1) else {
            if reference.len() == 1 && reference[0].0 == x {
                out.push((x, y - reference[0].1));
            }
            continue;
        };
        let (x0, y0) = reference[j];
        if x < x0 || x > x1 {
            continue;
        }
        let at = if x1 > x0 {
            y0 + (y1 - y0) * (x - x0) / (x1 - x0)
        } else {
            y0
        };
        out.push((x, y - at));
    }
    out
}

/// The second axis of a compared figure: each curve's difference from its reference, the axes
/// labelled `(x, y)`.
fn draw_differences<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    (x_label, y_label): (&str, &str),
    x: (f64, f64),
    differences: &[(usize, Vec<(f64, f64)>)],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (_, (lo, hi)) =
        bounds(differences.iter().map(|(_, d)| &d[..])).unwrap_or(((0.0, 1.0), (0.0, 0.0)));
    let half = (lo.abs().max(hi.abs()) * 1.1).max(1e-300);
    let mut chart = ChartBuilder::on(area)
        .margin(15)
        .margin_top(0)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(x.0..x.1, -half..half)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_label_formatter(&|t| tick(on_axis(*t, x.1 - x.0)))
        .y_label_formatter(&|y| tick(on_axis(*y, 2.0 * half)))
        .y_labels(5)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()?;
    for (k, d) in differences {
        let color = COLORS[k % COLORS.len()];
        chart.draw_series(LineSeries::new(d.iter().copied(), color.stroke_width(1)))?;
    }
    Ok(())
}

/// A tick at `x` on an axis `span` long: zero when it is zero but for rounding (the tick
/// positions are sums of steps, and a tick at 0 came out as -2.8e-17).
fn on_axis(x: f64, span: f64) -> f64 {
    if x.abs() <= 1e-9 * span.abs() { 0.0 } else { x }
}

/// A tick label without needless decimals: `10000`, `0.25`, `-1.5e-3`.
fn tick(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    let size = x.abs();
    if !(1e-3..1e6).contains(&size) {
        return format!("{x:.1e}");
    }
    let text = format!("{x:.4}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" {
        "0".into()
    } else {
        text.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_have_no_needless_decimals() {
        assert_eq!(tick(10000.0), "10000");
        assert_eq!(tick(0.25), "0.25");
        assert_eq!(tick(-2.0), "-2");
        assert_eq!(tick(1.0 / 3.0), "0.3333");
        assert_eq!(tick(0.0), "0");
        assert_eq!(tick(2.5e-5), "2.5e-5");
        assert_eq!(tick(on_axis(-2.8e-17, 0.6)), "0");
        assert_eq!(tick(on_axis(2.5e-5, 1e-4)), "2.5e-5");
    }

    #[test]
    fn legend_entries_wrap_into_rows_that_fit() {
        let entry = |l: &str| (l.to_string(), vec![Sample::Solid(line(0))]);
        let legend: Vec<_> = ["a1_q1", "a1_q2", "a1_q3", "a2_q1", "a2_q2", "a2_q3"]
            .map(entry)
            .to_vec();
        let rows = legend_rows(&legend, 300);
        assert_eq!(rows.iter().map(Vec::len).sum::<usize>(), 6);
        for row in &rows {
            let width: u32 = row.iter().map(|(l, _)| entry_width(l)).sum();
            assert!(width <= 300 || row.len() == 1);
        }
        assert!(rows.len() > 1);
    }

    #[test]
    fn undefined_values_leave_gaps_and_keep_the_axis_from_the_start() {
        let nan = f64::NAN;
        let points = vec![
            (0.0, nan),
            (0.1, nan),
            (0.2, 1.0),
            (0.3, 2.0),
            (0.4, nan),
            (0.5, 3.0),
            (0.6, nan),
        ];
        let pieces = segments(&points);
        assert_eq!(pieces, [&points[2..4], &points[5..6]]);
        assert_eq!(gaps(&points), [(0.0, 0.2), (0.3, 0.5), (0.5, 0.6)]);
        let box_ = figure_bounds(std::iter::once(&points[..])).unwrap();
        assert_eq!(box_, ((0.0, 0.6), (1.0, 3.0)));
    }

    #[test]
    fn identical_curves_are_found() {
        let curve = |label, k: f64| Series {
            label,
            points: (0..5).map(|i| (i as f64, k * i as f64)).collect(),
        };
        // Over a y span of 8, a curve within 0.08 of another is on it.
        let series = [
            curve("a", 1.0),
            curve("b", 2.0),
            curve("c", 1.0 + 0.019),
            curve("d", 2.0 - 0.021),
        ];
        assert_eq!(coincident(&series), [None, None, Some(0), None]);
    }

    #[test]
    fn differences_interpolate_the_reference() {
        // The reference is the line y = 2x sampled at whole x; ours is y = 2x + 1 at half steps.
        let reference: Vec<(f64, f64)> = (0..=4).map(|i| (i as f64, 2.0 * i as f64)).collect();
        let ours: Vec<(f64, f64)> = (0..=10).map(|i| (i as f64 / 2.0, i as f64 + 1.0)).collect();
        let d = difference(&ours, &reference);
        // x = 4.5 and 5 lie beyond the reference and are left out.
        assert_eq!(d.len(), 9);
        for (x, e) in d {
            assert!((e - 1.0).abs() < 1e-12, "difference {e} at {x}");
        }
    }
}
