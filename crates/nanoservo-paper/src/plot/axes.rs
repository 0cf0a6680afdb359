//! Axes: data ranges (with room for a legend), polylines cut at the plot's edges, and the
//! plotters axis that carries our ticks and labels.

use super::ticks::{self, Ticks};
use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, ValueFormatter};
use plotters::prelude::*;

/// `(lo, hi)` of the finite (and, on a log axis, positive) values, padded.
pub(super) fn data_range(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return if log { (1.0, 10.0) } else { (0.0, 1.0) };
    }
    if log {
        let pad = (hi / lo).powf(0.03).max(1.05);
        (lo / pad, hi * pad)
    } else {
        let span = if hi > lo {
            hi - lo
        } else {
            hi.abs().max(1e-12)
        };
        (lo - 0.04 * span, hi + 0.04 * span)
    }
}

/// `(lo, hi)` widened so that a fraction `room` of the axis is free at the top (`top`) or
/// bottom.
pub(super) fn with_room((lo, hi): (f64, f64), log: bool, room: f64, top: bool) -> (f64, f64) {
    let room = room.clamp(0.0, 0.6);
    if log {
        let (a, b) = (lo.ln(), hi.ln());
        let span = (b - a) / (1.0 - room);
        if top {
            (lo, (a + span).exp())
        } else {
            ((b - span).exp(), hi)
        }
    } else {
        let span = (hi - lo) / (1.0 - room);
        if top {
            (lo, lo + span)
        } else {
            (hi - span, hi)
        }
    }
}

/// The parts of the polyline `pts` inside the box `xr` x `yr` (on log axes, in log
/// coordinates), cut where it crosses the box's edges: plotters would clamp points outside
/// the plot onto its edge and draw lines along it.
pub(super) fn clip_polyline(
    pts: &[(f64, f64)],
    (xr, yr): ((f64, f64), (f64, f64)),
    (x_log, y_log): (bool, bool),
) -> Vec<Vec<(f64, f64)>> {
    let fwd = |v: f64, log: bool| if log { v.log10() } else { v };
    let back = |v: f64, log: bool| if log { 10f64.powf(v) } else { v };
    let (x0, x1) = (fwd(xr.0, x_log), fwd(xr.1, x_log));
    let (y0, y1) = (fwd(yr.0, y_log), fwd(yr.1, y_log));
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let to_data = |(x, y): (f64, f64)| (back(x, x_log), back(y, y_log));
    for w in pts.windows(2) {
        let (a, b) = (
            (fwd(w[0].0, x_log), fwd(w[0].1, y_log)),
            (fwd(w[1].0, x_log), fwd(w[1].1, y_log)),
        );
        // Liang-Barsky
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        let mut visible = true;
        for (p, q) in [
            (-dx, a.0 - x0),
            (dx, x1 - a.0),
            (-dy, a.1 - y0),
            (dy, y1 - a.1),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    visible = false;
                    break;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
            }
        }
        if !visible || t0 > t1 {
            if !current.is_empty() {
                runs.push(std::mem::take(&mut current));
            }
            continue;
        }
        let start = (a.0 + t0 * dx, a.1 + t0 * dy);
        let end = (a.0 + t1 * dx, a.1 + t1 * dy);
        if current.is_empty() || t0 > 0.0 {
            if !current.is_empty() {
                runs.push(std::mem::take(&mut current));
            }
            current.push(to_data(start));
        }
        current.push(to_data(end));
        if t1 < 1.0 {
            runs.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        runs.push(current);
    }
    if pts.len() == 1 {
        let (x, y) = (fwd(pts[0].0, x_log), fwd(pts[0].1, y_log));
        if x >= x0 && x <= x1 && y >= y0 && y <= y1 {
            runs.push(vec![pts[0]]);
        }
    }
    runs
}

/// An axis with our ticks and labels (plotters' own formatting of `f64` axes would be its
/// `Debug` text).
pub(super) struct Axis<R: Ranged<ValueType = f64>> {
    pub(super) inner: R,
    pub(super) ticks: Ticks,
}

impl<R: Ranged<ValueType = f64>> Ranged for Axis<R> {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;
    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }
    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.ticks.minor.clone()
        } else {
            self.ticks.major.clone()
        }
    }
    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
    fn axis_pixel_range(&self, limit: (i32, i32)) -> std::ops::Range<i32> {
        self.inner.axis_pixel_range(limit)
    }
}

impl<R: Ranged<ValueType = f64>> ValueFormatter<f64> for Axis<R> {
    fn format_ext(&self, value: &f64) -> String {
        ticks::label(*value, self.ticks.format)
    }
}

pub(super) fn axis_ticks(range: (f64, f64), log: bool, max_count: usize) -> Ticks {
    if log {
        ticks::logarithmic(range.0, range.1, max_count)
    } else {
        ticks::linear(range.0, range.1, max_count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polylines_are_cut_at_the_edges_of_the_plot() {
        let r = ((0.0, 10.0), (0.0, 1.0));
        // in, out through the top, back in: two runs ending and starting on the edge
        let pts = [(0.0, 0.5), (2.0, 1.5), (4.0, 0.5), (6.0, 0.5)];
        let runs = clip_polyline(&pts, r, (false, false));
        assert_eq!(runs.len(), 2, "{runs:?}");
        assert_eq!(runs[0], vec![(0.0, 0.5), (1.0, 1.0)]);
        assert_eq!(runs[1], vec![(3.0, 1.0), (4.0, 0.5), (6.0, 0.5)]);
        // entirely below a log axis: nothing
        let runs = clip_polyline(
            &[(1.0, 1e-9), (2.0, 1e-9)],
            ((1.0, 2.0), (1e-7, 1.0)),
            (false, true),
        );
        assert!(runs.is_empty());
        // a log axis is cut in log coordinates: 1e-8 -> 1e-6 crosses 1e-7 halfway
        let runs = clip_polyline(
            &[(0.0, 1e-6), (2.0, 1e-8)],
            ((0.0, 2.0), (1e-7, 1.0)),
            (false, true),
        );
        assert_eq!(runs.len(), 1);
        assert!((runs[0][1].0 - 1.0).abs() < 1e-12 && (runs[0][1].1 / 1e-7 - 1.0).abs() < 1e-9);
    }

    #[test]
    fn room_for_a_legend_leaves_that_fraction_free() {
        let (lo, hi) = with_room((0.0, 1.0), false, 0.25, true);
        assert_eq!(lo, 0.0);
        assert!(((1.0 - lo) / (hi - lo) - 0.75).abs() < 1e-12);
        let (lo, hi) = with_room((1.0, 100.0), true, 0.5, false);
        assert_eq!(hi, 100.0);
        assert!((lo - 0.01).abs() < 1e-12);
    }
}
