//! Figures on logarithmic axes, for quantities that differ by orders of magnitude.

use std::path::Path;

use anyhow::{Result, anyhow};
use plotters::prelude::*;

use super::{
    Entry, Sample, Series, WIDTH, draw_head, legend_rows, line, on_axis, register_font, tick,
};
use crate::pictures::glyphs::Glyphs;

/// Panels of magnitudes against x on logarithmic y axes, one above the other, for quantities
/// that differ by orders of magnitude (two laws' errors): each panel its y label and its curves,
/// the k-th curve of every panel in the same colour and named in the legend by the first
/// panel's labels. Points that are not positive and finite are left out; each axis spans whole
/// decades from its values' first percentile to their largest.
pub fn log_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    panels: &[(&str, Vec<Series>)],
) -> Result<()> {
    register_font();
    let Some((_, first)) = panels.first() else {
        return Err(anyhow!("nothing to plot in {}", path.display()));
    };
    let legend: Vec<Entry> = first
        .iter()
        .enumerate()
        .map(|(k, s)| (s.label.to_string(), vec![Sample::Solid(line(k))]))
        .collect();
    let legend_rows = legend_rows(&legend, WIDTH - 110);
    let header = 40 + 24 * legend_rows.len() as u32;
    let panel = 300;
    let height = header + panel * panels.len() as u32 + 20;
    let root = Glyphs::new(BitMapBackend::new(path, (WIDTH, height))).into_drawing_area();
    let draw = |e: DrawingAreaErrorKind<_>| anyhow!("drawing {}: {e:?}", path.display());
    root.fill(&WHITE).map_err(draw)?;
    let (head, mut rest) = root.split_vertically(header);
    draw_head(&head, title, &legend_rows).map_err(draw)?;
    for (i, (y_label, series)) in panels.iter().enumerate() {
        let (area, below) =
            rest.split_vertically(panel + if i + 1 == panels.len() { 20 } else { 0 });
        rest = below;
        let last = i + 1 == panels.len();
        draw_log_panel(&area, (if last { x_label } else { "" }, y_label), series).map_err(draw)?;
    }
    root.present().map_err(draw)?;
    Ok(())
}

/// One panel of [`log_plot`].
fn draw_log_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    (x_label, y_label): (&str, &str),
    series: &[Series],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let positive: Vec<Vec<(f64, f64)>> = series
        .iter()
        .map(|s| {
            s.points
                .iter()
                .map(|&(x, y)| (x, y.abs()))
                .filter(|(x, y)| x.is_finite() && y.is_finite() && *y > 0.0)
                .collect()
        })
        .collect();
    let mut values: Vec<f64> = positive.iter().flatten().map(|p| p.1).collect();
    values.sort_by(f64::total_cmp);
    // The x axis spans every finite point, a curve's zeros included.
    let xs = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .filter(|x| x.is_finite());
    let (x_min, x_max) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    let (Some(&low), Some(&high)) = (values.get(values.len() / 100), values.last()) else {
        return Ok(());
    };
    let decades = (
        low.log10().floor() as i32,
        high.log10().ceil().max(low.log10().floor() + 1.0) as i32,
    );
    let range = 10f64.powi(decades.0)..10f64.powi(decades.1);
    let mut chart = ChartBuilder::on(area)
        .margin(15)
        .margin_top(5)
        .x_label_area_size(if x_label.is_empty() { 20 } else { 45 })
        .y_label_area_size(80)
        .build_cartesian_2d(x_min..x_max, range.log_scale())?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_label_formatter(&|x| tick(on_axis(*x, x_max - x_min)))
        .y_label_formatter(&|y| format!("1e{}", y.log10().round()))
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()?;
    for (k, points) in positive.iter().enumerate() {
        chart.draw_series(LineSeries::new(points.iter().copied(), line(k)))?;
    }
    Ok(())
}
