//! Marks: a series' look (line pattern, width, marker) and its glyph, drawn with the backend's
//! own primitives so that the PNG and the SVG draw the same shapes.

use super::{Line, Marker, Rgb, Series};
use plotters::element::{Drawable, PointCollection};
use plotters::prelude::*;
use plotters_backend::{BackendCoord, DrawingErrorKind};

/// Default line width (px).
pub(super) const LINE_PX: u32 = 3;
/// Default marker radius (px).
const MARKER_PX: i32 = 9;

pub(super) fn color(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

pub(super) fn shape(c: Rgb, width: u32) -> ShapeStyle {
    ShapeStyle::from(&color(c)).stroke_width(width)
}

/// A series' look where a legend needs it: a stretch of its line (with its pattern) and its
/// marker in the middle; or only the marker (`len = 0`), as drawn at each point.
#[derive(Clone, Copy, Debug)]
pub(super) struct Look {
    pub(super) color: Rgb,
    pub(super) line: Line,
    pub(super) width: u32,
    pub(super) marker: Marker,
    /// Length of the line sample (px), starting at the anchor; 0: the marker only, centred.
    pub(super) len: i32,
}

impl Look {
    pub(super) fn of(s: &Series, len: i32) -> Self {
        Self {
            color: s.color,
            line: s.line,
            width: if s.width == 0 {
                LINE_PX
            } else {
                s.width.min(6)
            },
            marker: s.marker,
            len,
        }
    }
}

/// A [`Look`] anchored at a point (chart or pixel coordinates), drawn with the backend's
/// primitives so that both backends draw the same shapes.
pub(super) struct Glyph<C> {
    pub(super) at: C,
    pub(super) look: Look,
}

impl<'b, C> PointCollection<'b, C> for &'b Glyph<C> {
    type Point = &'b C;
    type IntoIter = std::iter::Once<&'b C>;
    fn point_iter(self) -> Self::IntoIter {
        std::iter::once(&self.at)
    }
}

impl<DB: DrawingBackend, C> Drawable<DB> for Glyph<C> {
    fn draw<I: Iterator<Item = BackendCoord>>(
        &self,
        mut pos: I,
        backend: &mut DB,
        _parent_dim: (u32, u32),
    ) -> std::result::Result<(), DrawingErrorKind<DB::ErrorType>> {
        let Some((x, y)) = pos.next() else {
            return Ok(());
        };
        let l = self.look;
        let c = color(l.color);
        if l.len > 0 {
            let st = shape(l.color, l.width);
            match l.line {
                Line::Solid => backend.draw_path(vec![(x, y), (x + l.len, y)], &st)?,
                Line::Dashed | Line::Dotted => {
                    let (d, g) = dashes(l.line);
                    let mut a = x;
                    while a < x + l.len {
                        let b = (a + d as i32).min(x + l.len);
                        backend.draw_path(vec![(a, y), (b, y)], &st)?;
                        a = b + g as i32;
                    }
                }
                Line::None => {}
            }
        }
        let (cx, cy) = if l.len > 0 {
            (x + l.len / 2, y)
        } else {
            (x, y)
        };
        let r = MARKER_PX;
        let fill = c.filled();
        match l.marker {
            Marker::None => {}
            Marker::Circle => backend.draw_circle((cx, cy), r as u32, &fill, true)?,
            Marker::OpenCircle => {
                // two rings: 2 px wide, hollow, so a line through the point stays visible
                let st = shape(l.color, 1);
                backend.draw_circle((cx, cy), (r - 1) as u32, &st, false)?;
                backend.draw_circle((cx, cy), (r - 2) as u32, &st, false)?;
            }
            Marker::Square => {
                let s = r * 8 / 10;
                backend.draw_rect((cx - s, cy - s), (cx + s, cy + s), &fill, true)?;
            }
            Marker::Triangle => backend.fill_polygon(
                vec![
                    (cx, cy - r - 1),
                    (cx + r, cy + r * 7 / 10),
                    (cx - r, cy + r * 7 / 10),
                ],
                &fill,
            )?,
            Marker::Diamond => backend.fill_polygon(
                vec![
                    (cx, cy - r - 1),
                    (cx + r, cy),
                    (cx, cy + r + 1),
                    (cx - r, cy),
                ],
                &fill,
            )?,
            Marker::Cross => {
                let s = r * 8 / 10;
                let st = shape(l.color, 3);
                backend.draw_path(vec![(cx - s, cy - s), (cx + s, cy + s)], &st)?;
                backend.draw_path(vec![(cx - s, cy + s), (cx + s, cy - s)], &st)?;
            }
        }
        Ok(())
    }
}

/// Dash and gap (px) of a pattern.
pub(super) fn dashes(line: Line) -> (u32, u32) {
    match line {
        Line::Dotted => (4, 6),
        _ => (16, 9),
    }
}
