//! Text for the figures: a drawing backend wrapper that measures every text with the
//! embedded DejaVu Sans and, for pixel backends, rasterizes it too.
//!
//! Plotters lays out tick labels, axis titles and legends from the backend's text
//! measurements; with this wrapper the SVG and the PNG get the same layout. The PNG's
//! glyphs are placed at their advance positions (with kerning and side bearings) and drawn
//! with anti-aliased coverage; the SVG keeps its text as `<text>` for the viewer to draw.
use ab_glyph::{Font, FontRef, PxScale, ScaleFont};
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
};
use std::sync::OnceLock;

/// DejaVu Sans 2.37 (see `assets/fonts/LICENSE-DejaVu.txt`).
const FONT_BYTES: &[u8] = include_bytes!("../../../../assets/fonts/DejaVuSans.ttf");

/// The family name written into SVG text: the embedded font first, so a viewer that has it
/// draws what was measured.
pub const SVG_FAMILY: &str = "DejaVu Sans, sans-serif";

/// The embedded font, parsed once (`None` if it could not be read).
pub fn font() -> Option<&'static FontRef<'static>> {
    static FONT: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(FONT_BYTES).ok())
        .as_ref()
}

/// The glyph scale for a plotters text size. Plotters takes a size as 1.24 em (its SVG
/// backend writes `font-size = size / 1.24`); ab_glyph scales to the font's ascent−descent
/// height. Matching them gives the PNG the SVG's text size.
fn px_scale(font: &FontRef<'static>, size: f64) -> PxScale {
    let em = size as f32 / 1.24;
    let scale = font
        .units_per_em()
        .map_or(em, |upem| em * font.height_unscaled() / upem);
    PxScale::from(scale)
}

/// A text's horizontal extent and vertical metrics at a size: `(width, ascent, descent)`
/// in pixels, `descent` positive below the baseline.
fn metrics(font: &FontRef<'static>, size: f64, text: &str) -> (f32, f32, f32) {
    let f = font.as_scaled(px_scale(font, size));
    let mut width = 0.0;
    let mut prev = None;
    for c in text.chars() {
        let id = f.glyph_id(c);
        if let Some(p) = prev {
            width += f.kern(p, id);
        }
        width += f.h_advance(id);
        prev = Some(id);
    }
    (width, f.ascent(), -f.descent())
}

/// A backend that takes over text measurement (and, when `raster`, text drawing) from the
/// one it wraps, and passes everything else through.
pub struct Typeset<B> {
    inner: B,
    font: &'static FontRef<'static>,
    raster: bool,
}

impl<B: DrawingBackend> Typeset<B> {
    /// Wraps `inner`; `raster` draws text as pixels (for bitmap backends), otherwise the
    /// inner backend draws it (SVG `<text>`).
    pub fn new(inner: B, font: &'static FontRef<'static>, raster: bool) -> Self {
        Self {
            inner,
            font,
            raster,
        }
    }
}

impl<B: DrawingBackend> DrawingBackend for Typeset<B> {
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

    fn estimate_text_size<S: BackendTextStyle>(
        &self,
        text: &str,
        style: &S,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        let (w, ascent, descent) = metrics(self.font, style.size(), text);
        Ok((w.ceil() as u32, (ascent + descent).ceil() as u32))
    }

    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        if !self.raster {
            return self.inner.draw_text(text, style, pos);
        }
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let size = style.size();
        let (width, ascent, descent) = metrics(self.font, size, text);
        let anchor = style.anchor();
        // The pen's start and the baseline, relative to the anchor point, before rotation.
        let x0 = match anchor.h_pos {
            HPos::Left => 0.0,
            HPos::Center => -width / 2.0,
            HPos::Right => -width,
        };
        let baseline = match anchor.v_pos {
            VPos::Top => ascent,
            VPos::Center => (ascent - descent) / 2.0,
            VPos::Bottom => -descent,
        };
        let scaled = self.font.as_scaled(px_scale(self.font, size));
        let transform = style.transform();
        let (w, h) = self.inner.get_size();
        let mut pen = x0;
        let mut prev = None;
        let mut result = Ok(());
        for c in text.chars() {
            let id = scaled.glyph_id(c);
            if let Some(p) = prev {
                pen += scaled.kern(p, id);
            }
            prev = Some(id);
            let glyph = id.with_scale_and_position(scaled.scale(), ab_glyph::point(pen, baseline));
            pen += scaled.h_advance(id);
            let Some(outline) = self.font.outline_glyph(glyph) else {
                continue;
            };
            let bounds = outline.px_bounds();
            let inner = &mut self.inner;
            outline.draw(|gx, gy, coverage| {
                if result.is_err() || coverage <= 0.0 {
                    return;
                }
                let lx = bounds.min.x as i32 + gx as i32;
                let ly = bounds.min.y as i32 + gy as i32;
                let (rx, ry) = transform.transform(lx, ly);
                let (x, y) = (pos.0 + rx, pos.1 + ry);
                if x >= 0 && y >= 0 && (x as u32) < w && (y as u32) < h {
                    result = inner.draw_pixel(
                        (x, y),
                        BackendColor {
                            alpha: color.alpha * f64::from(coverage.min(1.0)),
                            rgb: color.rgb,
                        },
                    );
                }
            });
            if result.is_err() {
                break;
            }
        }
        result
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_font_reads_and_measures() {
        let f = font().expect("embedded font");
        let (w1, a, d) = metrics(f, 20.0, "i");
        let (w2, ..) = metrics(f, 20.0, "iiii");
        assert!(w1 > 2.0 && (w2 - 4.0 * w1).abs() < 1e-3);
        assert!(a > 10.0 && d > 2.0 && a + d <= 25.0);
        // Kerning applies: "AV" is narrower than "A" + "V".
        let (av, ..) = metrics(f, 40.0, "AV");
        let (aa, ..) = metrics(f, 40.0, "A");
        let (vv, ..) = metrics(f, 40.0, "V");
        assert!(av < aa + vv, "{av} vs {}", aa + vv);
        // The degree sign and the minus sign have glyphs.
        assert_ne!(f.glyph_id('°').0, 0);
        assert_ne!(f.glyph_id('−').0, 0);
    }
}
