//! Axis ticks and their labels: round steps on linear axes (1, 2, 2.5, 5 x 10^k, every label
//! with the same decimals), decades on logarithmic axes (with 2 and 5 when the axis spans
//! few decades), a true minus sign, and powers of ten as `10⁻⁸` rather than `1e-8`.

/// Tick positions and how to label them.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Ticks {
    /// Labelled ticks (grid lines).
    pub(crate) major: Vec<f64>,
    /// Unlabelled light grid lines.
    pub(crate) minor: Vec<f64>,
    /// Label format.
    pub(crate) format: TickFormat,
}

/// How tick values are written.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum TickFormat {
    /// Fixed decimals.
    Fixed(usize),
    /// Mantissa and power of ten, `2.5×10⁵`.
    Scientific,
    /// Logarithmic axis in plain numbers (`0.01`, `20`, `1000`).
    LogPlain,
    /// Logarithmic axis in powers of ten (`10⁻⁸`, `2×10⁻⁸`).
    LogPower,
}

/// Round linear ticks on `[lo, hi]`, at most `max_count` labelled.
pub(crate) fn linear(lo: f64, hi: f64, max_count: usize) -> Ticks {
    let max_count = max_count.max(2);
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return Ticks {
            major: vec![lo],
            minor: vec![],
            format: TickFormat::Fixed(0),
        };
    }
    let raw = span / (max_count - 1) as f64;
    let mut k = raw.log10().floor() as i32 - 1;
    let (step, mantissa, exponent) = loop {
        let base = 10f64.powi(k);
        let found = [1.0, 2.0, 2.5, 5.0].iter().find_map(|&m| {
            let step = m * base;
            let count = (hi / step).floor() - (lo / step).ceil() + 1.0;
            (count <= max_count as f64).then_some((step, m, k))
        });
        if let Some(f) = found {
            break f;
        }
        k += 1;
    };
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    let snap = |v: f64| if v.abs() < 1e-9 * step { 0.0 } else { v };
    let major: Vec<f64> = (first..=last).map(|i| snap(i as f64 * step)).collect();
    let minor_step = step / if mantissa == 2.0 { 4.0 } else { 5.0 };
    let minor: Vec<f64> = ((lo / minor_step).ceil() as i64..=(hi / minor_step).floor() as i64)
        .map(|i| i as f64 * minor_step)
        .collect();
    let largest = major.iter().fold(0f64, |m, v| m.max(v.abs()));
    let format = if largest >= 1e5 || (largest > 0.0 && largest < 1e-3) {
        TickFormat::Scientific
    } else {
        // 2.5 x 10^k needs one more decimal than 10^k, down to none at 25, 250, ...
        let decimals = (i32::from(mantissa == 2.5) - exponent).max(0) as usize;
        TickFormat::Fixed(decimals)
    };
    Ticks {
        major,
        minor,
        format,
    }
}

/// Decade ticks on `[lo, hi]` (`0 < lo < hi`), at most `max_count` labelled; 2 and 5 are
/// labelled too when the axis spans less than about two and a half decades.
pub(crate) fn logarithmic(lo: f64, hi: f64, max_count: usize) -> Ticks {
    let (a, b) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let inside = |v: f64| v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9);
    let decades = (hi / lo).log10();
    let sets: &[&[f64]] = if decades < 2.5 {
        &[&[1.0, 2.0, 5.0], &[1.0, 5.0], &[1.0]]
    } else {
        &[&[1.0]]
    };
    let split = |mantissas: &[f64]| {
        let (mut major, mut minor) = (Vec::new(), Vec::new());
        for e in a..=b {
            let base = 10f64.powi(e);
            for m in 1..10 {
                let v = m as f64 * base;
                if !inside(v) {
                    continue;
                }
                if mantissas.contains(&(m as f64)) {
                    major.push(v);
                } else {
                    minor.push(v);
                }
            }
        }
        (major, minor)
    };
    let (mut major, mut minor) = sets
        .iter()
        .map(|m| split(m))
        .find(|(major, _)| major.len() <= max_count.max(2))
        .unwrap_or_else(|| split(&[1.0]));
    // too many decades: label every other (or every third ...) one
    let mut every = 1;
    while major.len().div_ceil(every) > max_count.max(2) {
        every += 1;
    }
    if every > 1 {
        let all = std::mem::take(&mut major);
        for (i, v) in all.into_iter().enumerate() {
            if i % every == 0 {
                major.push(v);
            } else {
                minor.push(v);
            }
        }
    }
    let plain = major.iter().all(|v| (1e-3..1e5).contains(v));
    Ticks {
        major,
        minor,
        format: if plain {
            TickFormat::LogPlain
        } else {
            TickFormat::LogPower
        },
    }
}

const SUPERSCRIPT: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];

fn superscript(e: i32) -> String {
    let digits: String = e
        .unsigned_abs()
        .to_string()
        .chars()
        .map(|c| SUPERSCRIPT[c.to_digit(10).unwrap_or(0) as usize])
        .collect();
    if e < 0 {
        format!("⁻{digits}")
    } else {
        digits
    }
}

/// `s` with a true minus sign (U+2212) for a leading `-`.
fn minus(s: String) -> String {
    match s.strip_prefix('-') {
        Some(rest) => format!("\u{2212}{rest}"),
        None => s,
    }
}

/// A tick label of `v` in `format`.
pub(crate) fn label(v: f64, format: TickFormat) -> String {
    if v == 0.0 {
        return "0".into();
    }
    match format {
        TickFormat::Fixed(d) => minus(format!("{v:.d$}")),
        TickFormat::LogPlain => {
            // shortest of up to 4 decimals that is exact for the 1-2-5 ticks
            let s = format!("{v:.4}");
            let s = s.trim_end_matches('0').trim_end_matches('.').to_string();
            minus(s)
        }
        TickFormat::Scientific | TickFormat::LogPower => {
            let mut e = v.abs().log10().floor() as i32;
            let mut m = v / 10f64.powi(e);
            if m.abs() >= 10.0 - 1e-9 {
                e += 1;
                m /= 10.0;
            } else if m.abs() < 1.0 - 1e-9 {
                e -= 1;
                m *= 10.0;
            }
            if (m.abs() - 1.0).abs() < 1e-9 {
                minus(format!(
                    "{}10{}",
                    if m < 0.0 { "-" } else { "" },
                    superscript(e)
                ))
            } else {
                let s = format!("{m:.2}");
                let s = s.trim_end_matches('0').trim_end_matches('.').to_string();
                minus(format!("{s}×10{}", superscript(e)))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_ticks_are_round_and_share_their_decimals() {
        let t = linear(-0.27, 1.13, 6);
        assert_eq!(t.major, vec![-0.25, 0.0, 0.25, 0.5, 0.75, 1.0]);
        assert_eq!(label(-0.25, t.format), "\u{2212}0.25");
        assert_eq!(label(0.5, t.format), "0.50");
        let t = linear(-0.27, 1.13, 3);
        assert_eq!(t.major, vec![0.0, 0.5, 1.0]);
        assert_eq!(t.format, TickFormat::Fixed(1));
        let labels: Vec<String> = t.major.iter().map(|&v| label(v, t.format)).collect();
        assert_eq!(labels, ["0", "0.5", "1.0"]);
        let t = linear(-2.2, 2.2, 5);
        let labels: Vec<String> = t.major.iter().map(|&v| label(v, t.format)).collect();
        assert_eq!(labels, ["\u{2212}2", "\u{2212}1", "0", "1", "2"]);
        let t = linear(0.0, 10.0, 5);
        assert_eq!(t.major, vec![0.0, 2.5, 5.0, 7.5, 10.0]);
        assert_eq!(label(7.5, t.format), "7.5");
        assert_eq!(label(10.0, t.format), "10.0");
        assert!(t.major.len() <= 5 && t.minor.len() > t.major.len());
        let t = linear(0.0, 80.0, 4);
        assert_eq!(t.major, vec![0.0, 25.0, 50.0, 75.0]);
        assert_eq!(label(25.0, t.format), "25");
        // never more labels than asked
        for (lo, hi, n) in [
            (0.0, 1.0, 3),
            (-3e5, 2e5, 4),
            (1e-5, 3e-5, 7),
            (5.0, 5.1, 2),
        ] {
            assert!(linear(lo, hi, n).major.len() <= n, "{lo} {hi} {n}");
        }
    }

    #[test]
    fn large_and_small_values_get_powers_of_ten() {
        let t = linear(-2.6e5, 2.6e5, 5);
        assert_eq!(t.format, TickFormat::Scientific);
        assert_eq!(label(2e5, t.format), "2×10⁵");
        assert_eq!(label(-2.5e5, TickFormat::Scientific), "\u{2212}2.5×10⁵");
        assert_eq!(label(1e-8, TickFormat::LogPower), "10⁻⁸");
        assert_eq!(label(2e-8, TickFormat::LogPower), "2×10⁻⁸");
    }

    #[test]
    fn log_ticks_label_decades_and_more_when_there_are_few() {
        let t = logarithmic(10.0, 1500.0, 10);
        assert_eq!(t.major, vec![10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0]);
        assert_eq!(t.format, TickFormat::LogPlain);
        assert_eq!(label(20.0, t.format), "20");
        let t = logarithmic(10.0, 1500.0, 5);
        assert_eq!(t.major, vec![10.0, 50.0, 100.0, 500.0, 1000.0]);
        let t = logarithmic(1e-9, 20.0, 6);
        assert!(t.major.len() <= 6, "{:?}", t.major);
        assert_eq!(t.format, TickFormat::LogPower);
        assert!(
            t.major
                .iter()
                .all(|v| (v.log10() - v.log10().round()).abs() < 1e-9)
        );
        let t = logarithmic(0.5, 1e4, 10);
        assert_eq!(t.major, vec![1.0, 10.0, 100.0, 1000.0, 10000.0]);
        assert_eq!(label(10000.0, t.format), "10000");
    }
}
