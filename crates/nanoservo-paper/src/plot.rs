//! Figures as data, drawn to PNG and SVG in one shared style.
//!
//! A [`Figure`] is a title, an optional key shared by its panels, and a grid of [`Panel`]s,
//! each a set of [`Series`] (a line, dashed or dotted, with or without markers) on labelled
//! axes, linear or logarithmic, with optional vertical markers and an inside legend.
//! [`Figure::save`] writes `STEM.png` and `STEM.svg` from the same drawing routine, so both
//! show the same content.
//!
//! The style is meant for a figure shown in a README column, about 830 px wide: every figure
//! is [`WIDTH`] = 1660 px wide (half-size on screen, sharp on high-density displays), text is
//! at least 13 px on screen and at least [`MIN_TEXT_FRACTION`] of the figure's height, lines
//! and markers at least 1.5 px on screen, colours from the Okabe-Ito palette (distinguishable
//! with the common colour-vision deficiencies) and every series that may coincide with
//! another also told apart by its dash pattern or marker. Text is DejaVu Sans, bundled: the
//! PNG's glyphs are drawn by [`bitmap_text`] at the SVG's size and anchors.

mod axes;
mod bitmap_text;
mod marks;
pub(crate) mod ticks;

use axes::{Axis, axis_ticks, clip_polyline, data_range, with_room};
use bitmap_text::{SVG_EM_DIVISOR, TextBitmap};
use marks::{Glyph, LINE_PX, Look, dashes, shape};
use nanoservo::error::{Error, Result};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;
use std::sync::Once;
use ticks::Ticks;

/// DejaVu Sans (Bitstream Vera licence, `data/fonts/DejaVu-LICENSE.txt`).
const FONT: &[u8] = include_bytes!("../data/fonts/DejaVuSans.ttf");

/// Width of every figure (px): twice the 830 px of a README column.
const WIDTH: u32 = 1660;

/// The smallest text, as a fraction of the figure's height.
const MIN_TEXT_FRACTION: f64 = 0.022;

/// Text sizes (em, px at [`WIDTH`]) before scaling for tall figures.
const TITLE_EM: f64 = 36.0;
const PANEL_EM: f64 = 30.0;
const AXIS_EM: f64 = 28.0;
/// Tick labels and legends: 13 px on a README column.
const TICK_EM: f64 = 26.0;

/// Length of a legend sample (px).
const SAMPLE_PX: i32 = 56;

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // layout (label areas, legend boxes) measures text with this font in both backends;
        // the bundled font is valid, a failure would only lose the measurements
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// A colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub(crate) struct Rgb(pub u8, pub u8, pub u8);

/// Okabe & Ito's colour-blind-safe palette without its yellow (too light on white).
pub(crate) const PALETTE: [Rgb; 7] = [
    Rgb(0, 0, 0),
    Rgb(230, 159, 0),
    Rgb(86, 180, 233),
    Rgb(0, 158, 115),
    Rgb(213, 94, 0),
    Rgb(0, 114, 178),
    Rgb(204, 121, 167),
];

/// Grey for references and guides.
pub(crate) const GREY: Rgb = Rgb(110, 110, 110);

/// Palette colour `i` (wrapping).
pub(crate) fn palette(i: usize) -> Rgb {
    PALETTE[i % PALETTE.len()]
}

/// Colour `i` of `n` ordered ones (viridis from dark blue to green, stopping before its light
/// yellow end): for series that are a sequence, such as the surfaces `s_1 .. s_9`.
pub(crate) fn sequential(i: usize, n: usize) -> Rgb {
    // viridis at 0, 0.1, ..., 0.8 of its range
    const STOPS: [(f64, f64, f64); 9] = [
        (68.0, 1.0, 84.0),
        (72.0, 36.0, 117.0),
        (65.0, 68.0, 135.0),
        (53.0, 95.0, 141.0),
        (42.0, 120.0, 142.0),
        (33.0, 145.0, 140.0),
        (34.0, 168.0, 132.0),
        (68.0, 191.0, 112.0),
        (122.0, 209.0, 81.0),
    ];
    let t = if n <= 1 {
        0.0
    } else {
        i as f64 / (n - 1) as f64
    };
    let pos = t * (STOPS.len() - 1) as f64;
    let (k, f) = (
        (pos.floor() as usize).min(STOPS.len() - 2),
        pos - pos.floor(),
    );
    let f = if k == STOPS.len() - 2 && pos >= (STOPS.len() - 1) as f64 {
        1.0
    } else {
        f
    };
    let mix = |a: f64, b: f64| (a + (b - a) * f).round() as u8;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    Rgb(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// How a series' points are joined.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub(crate) enum Line {
    /// Solid line.
    #[default]
    Solid,
    /// Long dashes.
    Dashed,
    /// Short dashes.
    Dotted,
    /// No line: markers only.
    None,
}

/// A marker drawn at a series' points.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub(crate) enum Marker {
    /// None.
    #[default]
    None,
    /// Filled circle.
    Circle,
    /// Open circle, hollow (a line through it stays visible).
    OpenCircle,
    /// Filled square.
    Square,
    /// Filled triangle.
    Triangle,
    /// Filled diamond.
    Diamond,
    /// Diagonal cross.
    Cross,
}

/// One series.
#[derive(Clone, Debug, Default)]
pub(crate) struct Series {
    /// Legend entry (empty: none).
    pub(crate) label: String,
    /// Abscissae.
    pub(crate) x: Vec<f64>,
    /// Ordinates.
    pub(crate) y: Vec<f64>,
    /// Colour.
    pub(crate) color: Rgb,
    /// Line pattern.
    pub(crate) line: Line,
    /// Line width (px; 0: the default).
    pub(crate) width: u32,
    /// Marker.
    pub(crate) marker: Marker,
    /// Marker on every `marker_every`-th point (0 or 1: every point).
    pub(crate) marker_every: usize,
}

impl Series {
    /// A solid line.
    pub(crate) fn line(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>, color: Rgb) -> Self {
        Self {
            label: label.into(),
            x,
            y,
            color,
            ..Self::default()
        }
    }

    /// Markers only.
    pub(crate) fn points(
        label: impl Into<String>,
        x: Vec<f64>,
        y: Vec<f64>,
        color: Rgb,
        marker: Marker,
    ) -> Self {
        Self {
            line: Line::None,
            marker,
            ..Self::line(label, x, y, color)
        }
    }

    /// With line pattern `line`.
    pub(crate) fn with_line(mut self, line: Line) -> Self {
        self.line = line;
        self
    }

    /// With line width `px`.
    pub(crate) fn with_width(mut self, px: u32) -> Self {
        self.width = px;
        self
    }

    /// With `marker` on every `every`-th point.
    pub(crate) fn with_marker(mut self, marker: Marker, every: usize) -> Self {
        self.marker = marker;
        self.marker_every = every;
        self
    }

    /// Only the look (for a figure's key): label, colour, line, marker.
    pub(crate) fn key(label: impl Into<String>, color: Rgb, line: Line, marker: Marker) -> Self {
        Self {
            label: label.into(),
            color,
            line,
            marker,
            ..Self::default()
        }
    }
}

/// A vertical marker line.
#[derive(Clone, Debug, Default)]
pub(crate) struct VLine {
    /// Abscissa.
    pub(crate) x: f64,
    /// Legend entry.
    pub(crate) label: String,
    /// Colour.
    pub(crate) color: Rgb,
    /// Pattern.
    pub(crate) line: Line,
}

/// Where a panel's legend goes (every corner, though today's figures use the upper ones).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[allow(dead_code)]
pub(crate) enum Legend {
    /// No legend (the figure's key, or none).
    None,
    /// Inside, upper right (room is made above the data).
    #[default]
    UpperRight,
    /// Inside, upper left (room is made above the data).
    UpperLeft,
    /// Inside, lower right (room is made below the data).
    LowerRight,
    /// Inside, lower left (room is made below the data).
    LowerLeft,
}

/// One set of axes.
#[derive(Clone, Debug, Default)]
pub(crate) struct Panel {
    /// Panel title.
    pub(crate) title: String,
    /// x-axis label (with unit).
    pub(crate) x_label: String,
    /// y-axis label (with unit).
    pub(crate) y_label: String,
    /// Logarithmic x axis.
    pub(crate) x_log: bool,
    /// Logarithmic y axis.
    pub(crate) y_log: bool,
    /// Series, drawn in order (later on top).
    pub(crate) series: Vec<Series>,
    /// Vertical markers.
    pub(crate) vlines: Vec<VLine>,
    /// A thin horizontal line at `y = 0`.
    pub(crate) zero_line: bool,
    /// Legend of the labelled series and markers.
    pub(crate) legend: Legend,
    /// Fixed x range (default: the data's).
    pub(crate) x_range: Option<(f64, f64)>,
    /// Fixed y range (default: the data's, with room for the legend).
    pub(crate) y_range: Option<(f64, f64)>,
}

/// A titled grid of panels.
#[derive(Clone, Debug, Default)]
pub(crate) struct Figure {
    /// Title over the grid.
    pub(crate) title: String,
    /// A key shared by every panel, drawn under the title (entries from [`Series::key`]).
    pub(crate) key: Vec<Series>,
    /// Panels, row-major.
    pub(crate) panels: Vec<Panel>,
    /// Grid columns.
    pub(crate) columns: usize,
    /// Height (px); the width is [`WIDTH`].
    pub(crate) height: u32,
}

/// Text sizes (em px) of one figure.
#[derive(Clone, Copy, Debug)]
struct Style {
    title: f64,
    panel: f64,
    axis: f64,
    tick: f64,
}

impl Style {
    fn for_height(height: u32) -> Self {
        let k = (MIN_TEXT_FRACTION * f64::from(height) / TICK_EM).max(1.0);
        Self {
            title: TITLE_EM * k,
            panel: PANEL_EM * k,
            axis: AXIS_EM * k,
            tick: TICK_EM * k,
        }
    }
}

/// plotters' font size for an em of `em` px (its SVG writes `font-size = size / 1.24`).
fn font(em: f64) -> FontDesc<'static> {
    ("sans-serif", em * SVG_EM_DIVISOR).into_font()
}

impl Figure {
    /// Size in pixels.
    pub(crate) fn size(&self) -> (u32, u32) {
        (WIDTH, self.height)
    }

    /// The smallest text of this figure (em px) over its height.
    #[cfg(test)]
    fn smallest_text_fraction(&self) -> f64 {
        Style::for_height(self.height).tick / f64::from(self.height)
    }

    /// Write `stem.png` and `stem.svg`.
    ///
    /// # Errors
    /// A file cannot be written.
    pub(crate) fn save(&self, stem: &Path) -> Result<()> {
        register_font();
        let png = stem.with_extension("png");
        let svg = stem.with_extension("svg");
        let err = |path: &Path, e: String| Error::Io {
            action: "write",
            path: path.to_path_buf(),
            source: std::io::Error::other(e),
        };
        {
            let inner = BitMapBackend::new(&png, self.size());
            let root = TextBitmap::new(inner, FONT)
                .map_err(|e| err(&png, e))?
                .into_drawing_area();
            self.draw(&root).map_err(|e| err(&png, e))?;
            root.present().map_err(|e| err(&png, e.to_string()))?;
        }
        {
            let root = SVGBackend::new(&svg, self.size()).into_drawing_area();
            self.draw(&root).map_err(|e| err(&svg, e))?;
            root.present().map_err(|e| err(&svg, e.to_string()))?;
        }
        Ok(())
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> std::result::Result<(), String> {
        let style = Style::for_height(self.height);
        root.fill(&WHITE).map_err(err_text)?;
        let mut top = (0.35 * style.title) as i32;
        if !self.title.is_empty() {
            root.draw_text(
                &self.title,
                &font(style.title)
                    .color(&BLACK)
                    .pos(Pos::new(HPos::Center, VPos::Top)),
                (WIDTH as i32 / 2, top),
            )
            .map_err(err_text)?;
            top += (1.35 * style.title) as i32;
        }
        if !self.key.is_empty() {
            top = draw_key(root, &self.key, style, top)?;
        }
        let (_, body) = root.split_vertically(top);
        let cols = self.columns.max(1);
        let rows = self.panels.len().div_ceil(cols).max(1);
        let areas = body.split_evenly((rows, cols));
        for (panel, area) in self.panels.iter().zip(areas.iter()) {
            draw_panel(panel, area, style)?;
        }
        Ok(())
    }
}

/// The figure's key: entries in rows under the title, centred; returns the new top.
fn draw_key<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    key: &[Series],
    style: Style,
    top: i32,
) -> std::result::Result<i32, String> {
    let em = style.tick;
    let sample_len = SAMPLE_PX;
    let gap = (0.4 * em) as i32;
    let spacing = (1.3 * em) as i32;
    let widths: Vec<i32> = key
        .iter()
        .map(|s| {
            root.estimate_text_size(&s.label, &TextStyle::from(font(em)))
                .map(|(w, _)| sample_len + gap + w as i32)
        })
        .collect::<std::result::Result<_, _>>()
        .map_err(err_text)?;
    // greedy rows
    let usable = WIDTH as i32 - 2 * spacing;
    let mut rows: Vec<Vec<usize>> = vec![vec![]];
    let mut used = 0;
    for (i, &w) in widths.iter().enumerate() {
        let row = rows.last_mut().expect("a row");
        if !row.is_empty() && used + spacing + w > usable {
            rows.push(vec![i]);
            used = w;
        } else {
            used += if row.is_empty() { w } else { spacing + w };
            row.push(i);
        }
    }
    let line_h = (1.5 * em) as i32;
    let mut y = top + line_h / 2;
    for row in &rows {
        let total: i32 =
            row.iter().map(|&i| widths[i]).sum::<i32>() + spacing * (row.len() as i32 - 1).max(0);
        let mut x = (WIDTH as i32 - total) / 2;
        for &i in row {
            root.draw(&Glyph {
                at: (x, y),
                look: Look::of(&key[i], sample_len),
            })
            .map_err(err_text)?;
            root.draw_text(
                &key[i].label,
                &font(em)
                    .color(&BLACK)
                    .pos(Pos::new(HPos::Left, VPos::Center)),
                (x + sample_len + gap, y),
            )
            .map_err(err_text)?;
            x += widths[i] + spacing;
        }
        y += line_h;
    }
    Ok(top + line_h * rows.len() as i32 + (0.3 * em) as i32)
}

/// A drawing error as the text [`Figure::save`] reports.
fn err_text<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> String {
    e.to_string()
}

/// A panel's chart: both axes carry our ticks ([`Axis`]), linear or logarithmic.
type Chart<'a, DB, X, Y> = ChartContext<'a, DB, Cartesian2d<Axis<X>, Axis<Y>>>;

/// A panel's layout: the axes' ranges and ticks, and the room around the plot (px).
struct Frame {
    /// x range (data units).
    xs: (f64, f64),
    /// y range (data units), with room for an inside legend.
    ys: (f64, f64),
    x_ticks: Ticks,
    y_ticks: Ticks,
    /// Margin around the chart (px).
    margin: f64,
    /// Height of the x label area (px).
    x_area: f64,
    /// Width of the y label area (px): the widest tick label and the axis label.
    y_area: f64,
    /// Legend entries: the labelled series and vertical markers.
    entries: usize,
}

/// Lay out panel `p` in `area`: ranges (room made for its legend), ticks as many as fit,
/// and label areas wide enough for the tick labels.
fn layout<DB: DrawingBackend>(
    p: &Panel,
    area: &DrawingArea<DB, Shift>,
    style: Style,
) -> std::result::Result<Frame, String> {
    let (aw, ah) = area.dim_in_pixel();
    let entries = p.vlines.iter().filter(|v| !v.label.is_empty()).count()
        + p.series.iter().filter(|s| !s.label.is_empty()).count();
    let caption_h = if p.title.is_empty() {
        0.0
    } else {
        1.5 * style.panel
    };
    let margin = 0.5 * style.tick;
    let x_area = 1.45 * style.tick + 1.7 * style.axis;
    let plot_h = (f64::from(ah) - caption_h - x_area - 2.0 * margin).max(50.0);
    let xs = p
        .x_range
        .unwrap_or_else(|| data_range(p.series.iter().flat_map(|s| s.x.iter().copied()), p.x_log));
    let mut ys = p
        .y_range
        .unwrap_or_else(|| data_range(p.series.iter().flat_map(|s| s.y.iter().copied()), p.y_log));
    if p.y_range.is_none() && entries > 0 && p.legend != Legend::None {
        let legend_h = entries as f64 * 1.45 * style.tick + 1.2 * style.tick;
        let top = matches!(p.legend, Legend::UpperRight | Legend::UpperLeft);
        ys = with_room(ys, p.y_log, legend_h / plot_h, top);
    }
    let y_ticks = axis_ticks(
        ys,
        p.y_log,
        ((plot_h / (2.6 * style.tick)) as usize).clamp(3, 9),
    );
    let y_area =
        f64::from(widest_label(area, &y_ticks, style)?) + 0.9 * style.tick + 1.7 * style.axis;
    let plot_w = (f64::from(aw) - y_area - 3.0 * margin).max(50.0);
    let x_ticks = axis_ticks(
        xs,
        p.x_log,
        ((plot_w / (5.2 * style.tick)) as usize).clamp(3, 10),
    );
    Ok(Frame {
        xs,
        ys,
        x_ticks,
        y_ticks,
        margin,
        x_area,
        y_area,
        entries,
    })
}

/// Width of the widest major tick label of `ticks` (px).
fn widest_label<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    ticks: &Ticks,
    style: Style,
) -> std::result::Result<u32, String> {
    Ok(ticks
        .major
        .iter()
        .map(|&v| {
            area.estimate_text_size(
                &ticks::label(v, ticks.format),
                &TextStyle::from(font(style.tick)),
            )
            .map(|(w, _)| w)
        })
        .collect::<std::result::Result<Vec<u32>, _>>()
        .map_err(err_text)?
        .into_iter()
        .max()
        .unwrap_or(0))
}

/// One panel in `area`: laid out, its chart built on linear or logarithmic axes, then drawn.
fn draw_panel<DB: DrawingBackend>(
    p: &Panel,
    area: &DrawingArea<DB, Shift>,
    style: Style,
) -> std::result::Result<(), String> {
    let f = layout(p, area, style)?;
    let mut builder = ChartBuilder::on(area);
    builder
        .margin_top(f.margin as u32)
        .margin_bottom(f.margin as u32)
        .margin_left(f.margin as u32)
        .margin_right((2.0 * f.margin) as u32)
        .x_label_area_size(f.x_area as u32)
        .y_label_area_size(f.y_area as u32);
    if !p.title.is_empty() {
        builder.caption(&p.title, font(style.panel));
    }
    let lin = |r: (f64, f64), t: &Ticks| Axis {
        inner: RangedCoordf64::from(r.0..r.1),
        ticks: t.clone(),
    };
    let log = |r: (f64, f64), t: &Ticks| Axis {
        inner: LogCoord::from((r.0..r.1).log_scale()),
        ticks: t.clone(),
    };
    let (x, y) = ((f.xs, &f.x_ticks), (f.ys, &f.y_ticks));
    match (p.x_log, p.y_log) {
        (false, false) => draw_chart(
            builder
                .build_cartesian_2d(lin(x.0, x.1), lin(y.0, y.1))
                .map_err(err_text)?,
            p,
            &f,
            style,
        ),
        (true, false) => draw_chart(
            builder
                .build_cartesian_2d(log(x.0, x.1), lin(y.0, y.1))
                .map_err(err_text)?,
            p,
            &f,
            style,
        ),
        (false, true) => draw_chart(
            builder
                .build_cartesian_2d(lin(x.0, x.1), log(y.0, y.1))
                .map_err(err_text)?,
            p,
            &f,
            style,
        ),
        (true, true) => draw_chart(
            builder
                .build_cartesian_2d(log(x.0, x.1), log(y.0, y.1))
                .map_err(err_text)?,
            p,
            &f,
            style,
        ),
    }
}

/// Panel `p` on its built chart, bottom to top: the mesh and axis labels, the zero line, the
/// vertical markers, the series, and the legend.
fn draw_chart<'a, DB, X, Y>(
    mut chart: Chart<'a, DB, X, Y>,
    p: &Panel,
    f: &Frame,
    style: Style,
) -> std::result::Result<(), String>
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let tick_px = (0.35 * style.tick) as i32;
    chart
        .configure_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .label_style(font(style.tick))
        .axis_desc_style(font(style.axis))
        .axis_style(ShapeStyle::from(&BLACK).stroke_width(2))
        .bold_line_style(RGBColor(205, 205, 205).stroke_width(1))
        .light_line_style(RGBColor(238, 238, 238).stroke_width(1))
        .set_all_tick_mark_size(tick_px)
        .draw()
        .map_err(err_text)?;
    let (xs, ys) = (f.xs, f.ys);
    if p.zero_line && ys.0 < 0.0 && ys.1 > 0.0 && !p.y_log {
        chart
            .draw_series(LineSeries::new(
                vec![(xs.0, 0.0), (xs.1, 0.0)],
                ShapeStyle::from(&RGBColor(120, 120, 120)).stroke_width(2),
            ))
            .map_err(err_text)?;
    }
    for v in &p.vlines {
        draw_vline(&mut chart, v, ys)?;
    }
    for s in &p.series {
        draw_series(&mut chart, s, p, f)?;
    }
    if f.entries > 0 && p.legend != Legend::None {
        draw_legend(&mut chart, p.legend, style)?;
    }
    Ok(())
}

/// `pts` joined in pattern `line` (solid or dashed); its annotation, for a legend entry.
fn draw_path<'c, 'a, DB: DrawingBackend, X, Y>(
    chart: &'c mut Chart<'a, DB, X, Y>,
    pts: Vec<(f64, f64)>,
    line: Line,
    st: ShapeStyle,
) -> std::result::Result<&'c mut plotters::chart::SeriesAnno<'a, DB>, String>
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    if line == Line::Solid {
        chart
            .draw_series(LineSeries::new(pts, st))
            .map_err(err_text)
    } else {
        let (d, g) = dashes(line);
        chart
            .draw_series(std::iter::once(DashedPathElement::new(pts, d, g, st)))
            .map_err(err_text)
    }
}

/// Vertical marker `v` across the y range `ys`, with its legend entry if labelled.
fn draw_vline<DB: DrawingBackend, X: Ranged<ValueType = f64>, Y: Ranged<ValueType = f64>>(
    chart: &mut Chart<'_, DB, X, Y>,
    v: &VLine,
    ys: (f64, f64),
) -> std::result::Result<(), String> {
    let st = shape(v.color, LINE_PX);
    let anno = draw_path(chart, vec![(v.x, ys.0), (v.x, ys.1)], v.line, st)?;
    if !v.label.is_empty() {
        let look = Look::of(
            &Series::key(v.label.clone(), v.color, v.line, Marker::None),
            SAMPLE_PX,
        );
        anno.label(v.label.clone())
            .legend(move |at| Glyph { at, look });
    }
    Ok(())
}

/// Series `s` of panel `p`: its finite points (positive on a log axis), the line cut at the
/// plot's edges, then the markers inside it; the legend entry on the line, or on the markers
/// of a series without one.
fn draw_series<DB: DrawingBackend, X: Ranged<ValueType = f64>, Y: Ranged<ValueType = f64>>(
    chart: &mut Chart<'_, DB, X, Y>,
    s: &Series,
    p: &Panel,
    f: &Frame,
) -> std::result::Result<(), String> {
    let (xs, ys) = (f.xs, f.ys);
    let pts: Vec<(f64, f64)> =
        s.x.iter()
            .zip(&s.y)
            .filter(|(x, y)| {
                x.is_finite() && y.is_finite() && (!p.x_log || **x > 0.0) && (!p.y_log || **y > 0.0)
            })
            .map(|(x, y)| (*x, *y))
            .collect();
    let st = shape(s.color, if s.width == 0 { LINE_PX } else { s.width });
    let look = Look::of(s, SAMPLE_PX);
    let labelled = !s.label.is_empty();
    if s.line != Line::None {
        let runs = clip_polyline(&pts, (xs, ys), (p.x_log, p.y_log));
        let mut first = true;
        for run in runs {
            let anno = draw_path(chart, run, s.line, st)?;
            if labelled && first {
                anno.label(s.label.clone())
                    .legend(move |at| Glyph { at, look });
            }
            first = false;
        }
    }
    if s.marker != Marker::None {
        let every = s.marker_every.max(1);
        let mark = Look { len: 0, ..look };
        let inside = |&(x, y): &(f64, f64)| {
            x >= xs.0.min(xs.1) && x <= xs.1.max(xs.0) && y >= ys.0.min(ys.1) && y <= ys.1.max(ys.0)
        };
        let anno = chart
            .draw_series(
                pts.iter()
                    .step_by(every)
                    .filter(|q| inside(q))
                    .map(|&q| Glyph { at: q, look: mark }),
            )
            .map_err(err_text)?;
        if labelled && s.line == Line::None {
            anno.label(s.label.clone())
                .legend(move |at| Glyph { at, look });
        }
    }
    Ok(())
}

/// The legend of the labelled series and markers, inside the plot at `legend`'s corner.
fn draw_legend<'a, DB, X, Y>(
    chart: &mut Chart<'a, DB, X, Y>,
    legend: Legend,
    style: Style,
) -> std::result::Result<(), String>
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let pos = match legend {
        Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
        Legend::LowerRight => SeriesLabelPosition::LowerRight,
        Legend::LowerLeft => SeriesLabelPosition::LowerLeft,
        _ => SeriesLabelPosition::UpperRight,
    };
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(150, 150, 150))
        .label_font(font(style.tick))
        .legend_area_size(SAMPLE_PX + (0.4 * style.tick) as i32)
        .margin((0.4 * style.tick) as i32)
        .position(pos)
        .draw()
        .map_err(err_text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_at_least_the_minimum_fraction_of_any_height() {
        for h in [400, 800, 1181, 1500, 3000] {
            let f = Figure {
                height: h,
                ..Figure::default()
            };
            assert!(
                f.smallest_text_fraction() >= MIN_TEXT_FRACTION - 1e-12,
                "{h}"
            );
        }
        // and 13 px or more on a README column
        assert!(TICK_EM * 830.0 / f64::from(WIDTH) >= 13.0);
    }

    #[test]
    fn sequential_colours_run_from_the_first_to_the_last_stop() {
        assert_eq!(sequential(0, 9), Rgb(68, 1, 84));
        assert_eq!(sequential(8, 9), Rgb(122, 209, 81));
        assert_eq!(sequential(4, 9), Rgb(42, 120, 142));
    }
}
