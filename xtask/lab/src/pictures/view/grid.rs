//! The metric grid of a view and the ground's: a step a reader can count, lines from their
//! index (bounded, whatever the coordinates), their labels in metres.

use super::*;

/// A step of 1, 2 or 5 times a power of ten near `span / 8`.
pub(super) fn grid_step(span: f64) -> f64 {
    let raw = (span / 8.0).max(1e-6);
    let power = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * power)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * power)
}

/// The most grid lines a panel draws along one axis: far more than a step of a tenth of the
/// span gives, so only a window of no size (or one far from the origin, where a step is below
/// the coordinates' resolution) reaches it.
pub(super) const MAX_GRID_LINES: i64 = 200;

/// The multiples of `step` from `lo` to `hi`, each computed from its index: adding the step
/// again and again would stand still where the step is below the coordinates' resolution. None
/// when there would be more than [`MAX_GRID_LINES`].
pub(super) fn grid_lines(lo: f64, hi: f64, step: f64) -> impl Iterator<Item = f64> {
    let (first, last) = ((lo / step).ceil(), (hi / step + 1e-9).floor());
    let count = last - first + 1.0;
    let drawn = if count.is_finite() && count > 0.0 && count <= MAX_GRID_LINES as f64 {
        count as i64
    } else {
        0
    };
    (0..drawn).map(move |k| (first as i64 + k) as f64 * step)
}

/// A grid coordinate as a label: `0.5`, `-1`, `2`.
pub(super) fn metres(x: f64) -> String {
    let text = format!("{:.3}", x);
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" {
        "0".into()
    } else {
        text.into()
    }
}

/// The metric grid with labelled lines (orthographic views), or the ground's grid seen at an
/// angle (isometric), and the ground line where the view shows it edge on.
pub(super) fn draw_grid<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    skeleton: &Skeleton,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (w, h) = (f64::from(panel.size.0), f64::from(panel.size.1));
    let (lo, hi) = (panel.plane_of(0.0, h), panel.plane_of(w, 0.0));
    let step = grid_step((hi.0 - lo.0).max(hi.1 - lo.1));
    let Some([(_, su, nu), (_, sv, nv)]) = panel.view.grid_axes() else {
        return draw_ground_grid(area, panel, skeleton, step);
    };
    let label = font(12, &RGBColor(110, 110, 110));
    for u in grid_lines(lo.0, hi.0, step) {
        let (x, _) = panel.pixel_of((u, 0.0));
        area.draw(&PathElement::new(vec![(x, 0), (x, panel.size.1)], GRID))?;
        // Not under the column of the v labels, nor cut off at the right edge.
        if (40..panel.size.0 - 40).contains(&x) {
            let text = format!("{nu} {}", metres(su * u));
            area.draw(&Text::new(text, (x + 3, panel.size.1 - 16), label.clone()))?;
        }
    }
    for v in grid_lines(lo.1, hi.1, step) {
        let (_, y) = panel.pixel_of((0.0, v));
        area.draw(&PathElement::new(vec![(0, y), (panel.size.0, y)], GRID))?;
        // Not under the panel's title, nor beside the u labels at the bottom.
        if (44..panel.size.1 - 20).contains(&y) {
            let text = format!("{nv} {}", metres(sv * v));
            area.draw(&Text::new(text, (4, y - 14), label.clone()))?;
        }
    }
    area.draw(&Text::new(
        format!("grid {} m", metres(step)),
        (panel.size.0 - 90, 8),
        font(13, &RGBColor(110, 110, 110)),
    ))?;
    if matches!(panel.view, View::Front | View::Side) {
        let (_, y) = panel.pixel_of((0.0, 0.0));
        area.draw(&PathElement::new(
            vec![(0, y), (panel.size.0, y)],
            GROUND.stroke_width(2),
        ))?;
    }
    Ok(())
}

/// The ground plane's grid, seen at an angle, under everything drawn.
pub(super) fn draw_ground_grid<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    skeleton: &Skeleton,
    step: f64,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let points = skeleton.points();
    let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
    for p in &points {
        for i in 0..2 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    }
    if lo[0] > hi[0] {
        return Ok(());
    }
    let (lo, hi) = (
        lo.map(|x| (x / step).floor() * step - step),
        hi.map(|x| (x / step).ceil() * step + step),
    );
    for axis in 0..2 {
        for c in grid_lines(lo[axis], hi[axis], step) {
            let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
            a[axis] = c;
            b[axis] = c;
            a[1 - axis] = lo[1 - axis];
            b[1 - axis] = hi[1 - axis];
            area.draw(&PathElement::new(
                vec![panel.pixel(a), panel.pixel(b)],
                GRID,
            ))?;
        }
    }
    area.draw(&Text::new(
        format!("ground grid {} m", metres(step)),
        (panel.size.0 - 150, 8),
        font(13, &RGBColor(110, 110, 110)),
    ))?;
    Ok(())
}
