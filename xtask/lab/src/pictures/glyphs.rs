//! Text that lands where the font says: a drawing backend that lays out and rasterizes text
//! itself and hands every other primitive to the backend it wraps.
//!
//! plotters 0.3.7 draws each glyph of a text from the pen position, ignoring the glyph's left
//! side bearing, so that glyphs with a small bearing (`_`, `(`) sit too far right of their
//! neighbours: `a1_q1` renders as `a1 _q1`. Here each glyph is placed by its outline's own
//! pixel bounds, as the font's metrics put it.

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use plotters::prelude::*;
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
};

/// Wraps a backend `B`; all text is set in the embedded DejaVu Sans, whatever family is asked.
pub struct Glyphs<B> {
    inner: B,
    font: FontRef<'static>,
}

impl<B: DrawingBackend> Glyphs<B> {
    /// Text on `inner` in DejaVu Sans.
    pub fn new(inner: B) -> Self {
        let font = FontRef::try_from_slice(dejavu::sans::regular())
            .expect("the embedded DejaVu Sans is a valid font");
        Self { inner, font }
    }

    /// Each glyph of `text` at `size` pixels with its position relative to the text's top left
    /// corner, and the text's width and height.
    fn layout(&self, text: &str, size: f64) -> (Vec<ab_glyph::Glyph>, f32, f32) {
        let font = self.font.as_scaled(PxScale::from(size as f32));
        let mut glyphs = Vec::with_capacity(text.len());
        let mut caret = 0.0f32;
        let mut previous = None;
        for c in text.chars() {
            let id = font.glyph_id(c);
            if let Some(p) = previous {
                caret += font.kern(p, id);
            }
            glyphs.push(id.with_scale_and_position(font.scale(), point(caret, font.ascent())));
            caret += font.h_advance(id);
            previous = Some(id);
        }
        (glyphs, caret, font.ascent() - font.descent())
    }
}

impl<B: DrawingBackend> DrawingBackend for Glyphs<B> {
    type ErrorType = B::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.present()
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_path(path, style)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.fill_polygon(vert, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.blit_bitmap(pos, size, src)
    }

    fn estimate_text_size<TStyle: BackendTextStyle>(
        &self,
        text: &str,
        style: &TStyle,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        let (_, width, height) = self.layout(text, style.size());
        Ok((width.ceil() as u32, height.ceil() as u32))
    }

    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let (glyphs, width, height) = self.layout(text, style.size());
        let anchor = style.anchor();
        let dx = match anchor.h_pos {
            HPos::Left => 0.0,
            HPos::Center => -width / 2.0,
            HPos::Right => -width,
        };
        let dy = match anchor.v_pos {
            VPos::Top => 0.0,
            VPos::Center => -height / 2.0,
            VPos::Bottom => -height,
        };
        let transform = style.transform();
        let mut pixels = Vec::new();
        for glyph in glyphs {
            let Some(outline) = self.font.outline_glyph(glyph) else {
                continue;
            };
            let bounds = outline.px_bounds();
            outline.draw(|x, y, coverage| {
                let x = (bounds.min.x + dx).round() as i32 + x as i32;
                let y = (bounds.min.y + dy).round() as i32 + y as i32;
                pixels.push((transform.transform(x, y), coverage));
            });
        }
        for ((x, y), coverage) in pixels {
            if coverage <= 0.0 {
                continue;
            }
            let shade = BackendColor {
                alpha: color.alpha * f64::from(coverage.min(1.0)),
                rgb: color.rgb,
            };
            self.inner.draw_pixel((pos.0 + x, pos.1 + y), shade)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The columns of a rendered text that hold ink.
    fn inked_columns(text: &str) -> Vec<bool> {
        let (w, h) = (200u32, 40u32);
        let mut buffer = vec![255u8; (w * h * 3) as usize];
        {
            let backend = Glyphs::new(BitMapBackend::with_buffer(&mut buffer, (w, h)));
            let area = backend.into_drawing_area();
            area.draw_text(text, &("sans-serif", 24).into_font().color(&BLACK), (10, 5))
                .unwrap();
            area.present().unwrap();
        }
        (0..w)
            .map(|x| (0..h).any(|y| buffer[((y * w + x) * 3) as usize] < 128))
            .collect()
    }

    /// The widest run of blank columns between the first and the last inked column.
    fn widest_gap(columns: &[bool]) -> usize {
        let first = columns.iter().position(|&c| c).unwrap();
        let last = columns.iter().rposition(|&c| c).unwrap();
        columns[first..=last]
            .split(|&c| c)
            .map(<[bool]>::len)
            .max()
            .unwrap_or(0)
    }

    #[test]
    fn an_underscore_sits_against_its_neighbours() {
        // In DejaVu Sans `_` spans its whole advance: `1_q` has ink in every column from the
        // `1` to the `q` but for the gaps the glyphs' own bearings leave, as in `1q`.
        let joined = widest_gap(&inked_columns("a1_q1"));
        let plain = widest_gap(&inked_columns("a1q1"));
        assert!(
            joined <= plain,
            "a gap of {joined} px in `a1_q1` against {plain} px in `a1q1`"
        );
    }
}
