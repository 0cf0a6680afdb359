//! The PNG's text, drawn as the SVG places it.
//!
//! plotters 0.3.7 rasterises bitmap text through ab_glyph one glyph at a time and places each
//! glyph's bitmap at `(size / 2 + top) as i32`, truncating towards zero: glyphs whose top lies
//! above the middle of the line (digits) are rounded down and those below it (a decimal point)
//! up, so at label sizes a decimal point sits a pixel or more above the baseline ("0·79"); it
//! also ignores each glyph's left side bearing and renders at a larger em than the SVG does.
//!
//! [`TextBitmap`] wraps the bitmap backend and draws text itself: one subpixel-positioned
//! outline per glyph on a common baseline, kerning and side bearings from the font, the em
//! and the anchors of the SVG backend (`font-size = size / 1.24`; baseline `0.76 em` below a
//! top anchor, `0.5 ex` below a centre anchor, `0.5 ex` above a bottom anchor), and the same
//! quarter-turn rotations. Everything else goes to the wrapped backend unchanged.

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use plotters::prelude::*;
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
};

/// SVG font size is plotters' size over this (plotters-svg's `draw_text`).
pub(super) const SVG_EM_DIVISOR: f64 = 1.24;

/// The bitmap backend with text drawn by [`TextBitmap::draw_text`].
pub(super) struct TextBitmap<'a> {
    inner: BitMapBackend<'a>,
    font: FontRef<'static>,
    /// x-height over em (for the centre and bottom anchors, as `ex` in SVG).
    ex_per_em: f32,
}

impl<'a> TextBitmap<'a> {
    /// Wrap `inner`, drawing text in `font` (a TrueType/OpenType file).
    ///
    /// # Errors
    /// The font cannot be parsed.
    pub(super) fn new(inner: BitMapBackend<'a>, font: &'static [u8]) -> Result<Self, String> {
        let font = FontRef::try_from_slice(font).map_err(|e| format!("bundled font: {e}"))?;
        let upem = font.units_per_em().unwrap_or(2048.0);
        let x = font.glyph_id('x');
        let ex_per_em = font
            .outline(x)
            .map(|o| o.bounds.max.y / upem)
            .filter(|v| *v > 0.2 && *v < 0.9)
            .unwrap_or(0.55);
        Ok(Self {
            inner,
            font,
            ex_per_em,
        })
    }

    /// Glyph scale for an em of `em_px` pixels.
    fn scale(&self, em_px: f32) -> PxScale {
        let upem = self.font.units_per_em().unwrap_or(2048.0);
        PxScale::from(em_px * self.font.height_unscaled() / upem)
    }

    /// Advance width of `text` at `scale` (px), kerning included.
    fn advance(&self, text: &str, scale: PxScale) -> f32 {
        let f = self.font.as_scaled(scale);
        let mut w = 0.0;
        let mut prev = None;
        for c in text.chars() {
            let id = f.glyph_id(c);
            if let Some(p) = prev {
                w += f.kern(p, id);
            }
            w += f.h_advance(id);
            prev = Some(id);
        }
        w
    }
}

/// `(dx, dy)` of the first glyph's origin on the baseline from the anchor, in the text's own
/// (unrotated) frame, as the SVG backend places it.
pub(super) fn baseline_offset(
    anchor_h: HPos,
    anchor_v: VPos,
    width: f32,
    em: f32,
    ex: f32,
) -> (f32, f32) {
    let dx = match anchor_h {
        HPos::Left => 0.0,
        HPos::Center => -0.5 * width,
        HPos::Right => -width,
    };
    let dy = match anchor_v {
        VPos::Top => 0.76 * em,
        VPos::Center => 0.5 * ex,
        VPos::Bottom => -0.5 * ex,
    };
    (dx, dy)
}

impl DrawingBackend for TextBitmap<'_> {
    type ErrorType = <BitMapBackend<'static> as DrawingBackend>::ErrorType;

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
    /// Wide lines with round joins: plotters' bitmap polygonisation mitres every join, which
    /// at a sharp turn of a dense trace (a cusp on a log axis) throws a spike far beyond the
    /// line; the SVG's own stroking limits its mitres. Each segment is filled as a quad and
    /// each joint as a disc.
    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let width = style.stroke_width();
        if width <= 1 || style.color().alpha == 0.0 {
            return self.inner.draw_path(path, style);
        }
        let color = style.color();
        let fill = ShapeStyle {
            color: RGBAColor(color.rgb.0, color.rgb.1, color.rgb.2, color.alpha),
            filled: true,
            stroke_width: 1,
        };
        let half = f64::from(width) / 2.0;
        let points: Vec<BackendCoord> = path.into_iter().collect();
        for (i, w) in points.windows(2).enumerate() {
            let (a, b) = (w[0], w[1]);
            let (dx, dy) = (f64::from(b.0 - a.0), f64::from(b.1 - a.1));
            let len = dx.hypot(dy);
            if len == 0.0 {
                continue;
            }
            let (nx, ny) = (-dy / len * half, dx / len * half);
            let corner = |p: BackendCoord, s: f64| {
                (
                    (f64::from(p.0) + s * nx).round() as i32,
                    (f64::from(p.1) + s * ny).round() as i32,
                )
            };
            self.inner.fill_polygon(
                vec![
                    corner(a, 1.0),
                    corner(b, 1.0),
                    corner(b, -1.0),
                    corner(a, -1.0),
                ],
                &fill,
            )?;
            if i + 2 < points.len() && width >= 3 {
                self.inner
                    .draw_circle(b, (half - 0.5).max(1.0) as u32, &fill, true)?;
            }
        }
        Ok(())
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

    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        if color.alpha == 0.0 || text.is_empty() {
            return Ok(());
        }
        let em = (style.size() / SVG_EM_DIVISOR) as f32;
        let scale = self.scale(em);
        let width = self.advance(text, scale);
        let anchor = style.anchor();
        let (dx, dy) = baseline_offset(anchor.h_pos, anchor.v_pos, width, em, self.ex_per_em * em);
        let transform = style.transform();
        let (w, h) = self.inner.get_size();
        let font = self.font.as_scaled(scale);
        let mut caret = dx;
        let mut prev = None;
        let mut pixels: Vec<(i32, i32, f32)> = Vec::new();
        for c in text.chars() {
            let id = font.glyph_id(c);
            if let Some(p) = prev {
                caret += font.kern(p, id);
            }
            prev = Some(id);
            let glyph = id.with_scale_and_position(scale, point(caret, dy));
            caret += font.h_advance(id);
            let Some(outline) = font.outline_glyph(glyph) else {
                continue; // a space
            };
            let b = outline.px_bounds();
            let (x0, y0) = (b.min.x as i32, b.min.y as i32);
            outline.draw(|gx, gy, coverage| {
                if coverage > 0.0 {
                    pixels.push((x0 + gx as i32, y0 + gy as i32, coverage.min(1.0)));
                }
            });
        }
        for (x, y, coverage) in pixels {
            let (rx, ry) = transform.transform(x, y);
            let (px, py) = (pos.0 + rx, pos.1 + ry);
            if px >= 0 && py >= 0 && (px as u32) < w && (py as u32) < h {
                self.inner.draw_pixel(
                    (px, py),
                    BackendColor {
                        alpha: color.alpha * f64::from(coverage),
                        rgb: color.rgb,
                    },
                )?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FONT: &[u8] = include_bytes!("../../data/fonts/DejaVuSans.ttf");

    /// Rows (top, bottom) with ink in columns `x0..x1` of an RGB buffer `w` wide.
    fn ink_rows(buf: &[u8], w: usize, x0: usize, x1: usize) -> Option<(usize, usize)> {
        let h = buf.len() / (3 * w);
        let inked = |y: usize| (x0..x1).any(|x| buf[3 * (y * w + x)] < 128);
        let top = (0..h).find(|&y| inked(y))?;
        let bottom = (0..h).rev().find(|&y| inked(y))?;
        Some((top, bottom))
    }

    /// Columns (left, right) with ink anywhere.
    fn ink_columns(buf: &[u8], w: usize) -> Vec<usize> {
        let h = buf.len() / (3 * w);
        (0..w)
            .filter(|&x| (0..h).any(|y| buf[3 * (y * w + x)] < 128))
            .collect()
    }

    fn render(text: &str, size: f64, w: u32, h: u32) -> Vec<u8> {
        let mut buf = vec![255u8; (w * h * 3) as usize];
        {
            let inner = BitMapBackend::with_buffer(&mut buf, (w, h));
            let mut b = TextBitmap::new(inner, FONT).unwrap();
            let style = TextStyle::from(("sans-serif", size).into_font()).pos(
                plotters_backend::text_anchor::Pos::new(HPos::Left, VPos::Top),
            );
            b.draw_text(text, &style, (2, 2)).unwrap();
            b.present().unwrap();
        }
        buf
    }

    #[test]
    fn a_decimal_point_sits_on_the_baseline_of_the_digits() {
        // "0.0" at the tick-label size of the figures and at the smallest plotters default
        for size in [13.0, 16.0, 32.24, 40.0] {
            let (w, h) = (200u32, 80u32);
            let buf = render("0.0", size, w, h);
            let cols = ink_columns(&buf, w as usize);
            // the three glyphs: split the inked columns at their gaps
            let mut groups: Vec<(usize, usize)> = Vec::new();
            for &c in &cols {
                match groups.last_mut() {
                    Some(g) if c == g.1 + 1 => g.1 = c,
                    _ => groups.push((c, c)),
                }
            }
            assert_eq!(groups.len(), 3, "size {size}: {groups:?}");
            let digit = ink_rows(&buf, w as usize, groups[0].0, groups[0].1 + 1).unwrap();
            let dot = ink_rows(&buf, w as usize, groups[1].0, groups[1].1 + 1).unwrap();
            // the dot's bottom is the digit's bottom (the '0' overshoots the baseline by a
            // fraction of a pixel: allow one pixel)
            assert!(
                dot.1.abs_diff(digit.1) <= 1,
                "size {size}: dot rows {dot:?}, digit rows {digit:?}"
            );
            assert!(dot.0 > digit.0 + (digit.1 - digit.0) / 2, "size {size}");
        }
    }

    #[test]
    fn text_is_placed_as_the_svg_places_it() {
        // top anchor: the baseline 0.76 em below the anchor; cap height of DejaVu is 0.729 em
        let size = 40.0;
        let em = size / SVG_EM_DIVISOR;
        let (w, h) = (300u32, 100u32);
        let buf = render("H", size, w, h);
        let (top, bottom) = ink_rows(&buf, w as usize, 0, w as usize).unwrap();
        let baseline = 2.0 + 0.76 * em;
        assert!(
            (bottom as f64 + 1.0 - baseline).abs() <= 1.0,
            "{bottom} vs {baseline}"
        );
        assert!(((bottom - top + 1) as f64 - 0.729 * em).abs() <= 1.5);
        // width: the advance of "H" is 0.752 em; the ink a little less
        let cols = ink_columns(&buf, w as usize);
        let ink = (cols[cols.len() - 1] - cols[0] + 1) as f64;
        assert!(ink < 0.752 * em && ink > 0.55 * em, "{ink} px for em {em}");
    }
}
