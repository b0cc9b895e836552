//! Line plots as PNG, with an embedded font so they render on a machine without system fonts.

use std::path::Path;
use std::sync::Once;

use anyhow::{Result, anyhow};
use plotters::prelude::*;
use plotters::style::FontStyle;

/// One named curve of `(x, y)` points.
pub struct Series<'a> {
    /// Legend label.
    pub label: &'a str,
    /// The points.
    pub points: Vec<(f64, f64)>,
}

fn register_font() {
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

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// Draws `series` against a shared x axis into a 1000 x 500 PNG at `path`.
pub fn line_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<()> {
    register_font();
    let (mut x_min, mut x_max, mut y_min, mut y_max) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for s in series {
        for &(x, y) in &s.points {
            (x_min, x_max, y_min, y_max) = (x_min.min(x), x_max.max(x), y_min.min(y), y_max.max(y));
        }
    }
    if x_min > x_max {
        return Err(anyhow!("nothing to plot in {}", path.display()));
    }
    let margin = ((y_max - y_min) * 0.05).max(1e-9);
    let root = BitMapBackend::new(path, (1000, 500)).into_drawing_area();
    let draw = |e: DrawingAreaErrorKind<_>| anyhow!("drawing {}: {e:?}", path.display());
    root.fill(&WHITE).map_err(draw)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(x_min..x_max, (y_min - margin)..(y_max + margin))
        .map_err(draw)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_label_formatter(&|x| tick(*x))
        .y_label_formatter(&|y| tick(*y))
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()
        .map_err(draw)?;
    for (k, s) in series.iter().enumerate() {
        let color = COLORS[k % COLORS.len()];
        chart
            .draw_series(LineSeries::new(
                s.points.iter().copied(),
                color.stroke_width(2),
            ))
            .map_err(draw)?
            .label(s.label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
    }
    if series.len() > 1 {
        let corner = emptiest_corner(series, (x_min, x_max), (y_min - margin, y_max + margin));
        chart
            .configure_series_labels()
            .position(corner)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 15))
            .draw()
            .map_err(draw)?;
    }
    root.present().map_err(draw)?;
    Ok(())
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

/// The corner of the plot whose quarter-width, third-height box holds the fewest points, for
/// the legend, so that it covers as little of the curves as it can.
fn emptiest_corner(series: &[Series], x: (f64, f64), y: (f64, f64)) -> SeriesLabelPosition {
    let (w, h) = ((x.1 - x.0).max(1e-300), (y.1 - y.0).max(1e-300));
    let corners = [
        (SeriesLabelPosition::UpperRight, 0.75, 1.0, 2.0 / 3.0, 1.0),
        (SeriesLabelPosition::UpperLeft, 0.0, 0.25, 2.0 / 3.0, 1.0),
        (SeriesLabelPosition::LowerRight, 0.75, 1.0, 0.0, 1.0 / 3.0),
        (SeriesLabelPosition::LowerLeft, 0.0, 0.25, 0.0, 1.0 / 3.0),
    ];
    let count = |&(_, x0, x1, y0, y1): &(SeriesLabelPosition, f64, f64, f64, f64)| {
        series
            .iter()
            .flat_map(|s| &s.points)
            .filter(|(px, py)| {
                let (u, v) = ((px - x.0) / w, (py - y.0) / h);
                (x0..=x1).contains(&u) && (y0..=y1).contains(&v)
            })
            .count()
    };
    corners
        .iter()
        .min_by_key(|c| count(c))
        .map(|c| c.0.clone())
        .unwrap_or(SeriesLabelPosition::UpperRight)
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
    }

    #[test]
    fn the_legend_goes_where_the_curves_are_not() {
        // A curve rising from the lower left to the upper right leaves the other two corners.
        let rising = Series {
            label: "rising",
            points: (0..=100).map(|i| (i as f64, i as f64)).collect(),
        };
        let corner = emptiest_corner(&[rising], (0.0, 100.0), (0.0, 100.0));
        assert!(matches!(
            corner,
            SeriesLabelPosition::UpperLeft | SeriesLabelPosition::LowerRight
        ));
    }
}
