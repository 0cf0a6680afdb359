//! Experiment records: uniformly sampled `t, u, y` as CSV.
//!
//! The format is what a DAQ exports: a header line naming the columns, then one sample per
//! line. The columns `t` (time, s, uniform and increasing), `u` (command at the amplifier
//! input, V) and `y` (sensor output, V) may come in any order; other columns are ignored.
//! Blank lines and lines starting with `#` are skipped. `u_k` is the command written at `t_k`
//! right after `y_k` was read (the convention of the project's loop and of
//! `nanoservo experiment`); how many samples later it reaches the DAC is the record's delay,
//! which [`super::linear_model`] finds or is told.

use crate::error::{Error, Result};
use std::io::Write;
use std::path::Path;

/// Largest deviation of a time stamp from the uniform grid, as a fraction of the sample period.
pub const TIME_JITTER_TOLERANCE: f64 = 0.01;

/// A uniformly sampled single-input single-output record.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// Time of the first sample (s).
    pub t0_s: f64,
    /// Sample period (s).
    pub sample_period_s: f64,
    /// Command at the amplifier input (V).
    pub u: Vec<f64>,
    /// Sensor output (V).
    pub y: Vec<f64>,
}

impl Record {
    /// Sample rate (Hz).
    pub fn sample_rate_hz(&self) -> f64 {
        1.0 / self.sample_period_s
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.u.len()
    }

    /// No samples.
    pub fn is_empty(&self) -> bool {
        self.u.is_empty()
    }

    /// Duration `N T` (s).
    pub fn duration_s(&self) -> f64 {
        self.len() as f64 * self.sample_period_s
    }

    /// Read and check a CSV record.
    pub fn from_csv_file(path: &Path) -> Result<Self> {
        crate::util::file_io::load(path, Self::from_csv_str)
    }

    /// Parse and check CSV text; `origin` names the source in errors.
    pub fn from_csv_str(text: &str, origin: &str) -> Result<Self> {
        let err = |line: Option<usize>, message: String| Error::Record {
            file: origin.to_string(),
            line,
            message,
        };
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let (header_line, header) = lines
            .next()
            .ok_or_else(|| err(None, "empty file: expected a header with t,u,y".into()))?;
        let names: Vec<&str> = header.split(',').map(|c| c.trim()).collect();
        let column = |name: &str| -> Result<usize> {
            names.iter().position(|c| *c == name).ok_or_else(|| {
                err(
                    Some(header_line),
                    format!(
                        "missing column `{name}` in the header (found: {}); need t, u and y",
                        names.join(", ")
                    ),
                )
            })
        };
        let cols = [column("t")?, column("u")?, column("y")?];
        let width = names.len();
        let (mut t, mut u, mut y) = (Vec::new(), Vec::new(), Vec::new());
        let mut line_of = Vec::new();
        for (no, line) in lines {
            let fields: Vec<&str> = line.split(',').map(|c| c.trim()).collect();
            if fields.len() != width {
                return Err(err(
                    Some(no),
                    format!("{} fields, the header has {width}", fields.len()),
                ));
            }
            let mut vals = [0.0; 3];
            for (v, (&c, name)) in vals.iter_mut().zip(cols.iter().zip(["t", "u", "y"])) {
                let raw = fields[c];
                *v = raw.parse::<f64>().map_err(|_| {
                    err(
                        Some(no),
                        format!("column `{name}`: `{raw}` is not a number"),
                    )
                })?;
                if !v.is_finite() {
                    return Err(err(
                        Some(no),
                        format!("column `{name}`: `{raw}` is not finite"),
                    ));
                }
            }
            t.push(vals[0]);
            u.push(vals[1]);
            y.push(vals[2]);
            line_of.push(no);
        }
        Self::on_grid(&t, u, y, origin, &|k| {
            (Some(line_of[k]), "column `t`".to_string())
        })
    }

    /// A record of sampled arrays (`t` s, `u` V, `y` V, as in a record file), with the checks
    /// of [`Record::from_csv_str`]; `origin` names the data in errors, which name the array
    /// and index at fault.
    ///
    /// # Errors
    /// [`Error::Record`]: arrays of different lengths, fewer than two samples, a value that is
    /// not finite, time that does not increase or is not uniformly sampled.
    ///
    /// ```
    /// use nanoservo::ident::Record;
    /// let t = [0.0, 1e-4, 2e-4];
    /// let r = Record::from_samples(&t, &[0.0, 0.1, 0.2], &[0.0, 0.0, 0.1], "arrays")?;
    /// assert_eq!(r.len(), 3);
    /// assert!((r.sample_rate_hz() - 1e4).abs() < 1e-6);
    /// let bad = Record::from_samples(&[0.0, 1e-4, 1e-4], &[0.0; 3], &[0.0; 3], "arrays");
    /// assert!(bad.unwrap_err().to_string().contains("t[2]"));
    /// # Ok::<(), nanoservo::Error>(())
    /// ```
    pub fn from_samples(t: &[f64], u: &[f64], y: &[f64], origin: &str) -> Result<Self> {
        let err = |message: String| Error::Record {
            file: origin.to_string(),
            line: None,
            message,
        };
        if u.len() != t.len() || y.len() != t.len() {
            return Err(err(format!(
                "arrays of different lengths: t has {}, u {}, y {} samples",
                t.len(),
                u.len(),
                y.len()
            )));
        }
        for (name, v) in [("t", t), ("u", u), ("y", y)] {
            if let Some(k) = v.iter().position(|x| !x.is_finite()) {
                return Err(err(format!("{name}[{k}] = {} is not finite", v[k])));
            }
        }
        Self::on_grid(t, u.to_vec(), y.to_vec(), origin, &|k| {
            (None, format!("t[{k}]"))
        })
    }

    /// The record of finite samples `t, u, y` once `t` is checked to increase on a uniform
    /// grid; `at(k)` locates sample `k` in errors (line, and how to name its time).
    fn on_grid(
        t: &[f64],
        u: Vec<f64>,
        y: Vec<f64>,
        origin: &str,
        at: &dyn Fn(usize) -> (Option<usize>, String),
    ) -> Result<Self> {
        let err = |line: Option<usize>, message: String| Error::Record {
            file: origin.to_string(),
            line,
            message,
        };
        if t.len() < 2 {
            return Err(err(
                None,
                format!("{} samples: a record needs at least two", t.len()),
            ));
        }
        for k in 1..t.len() {
            if t[k] <= t[k - 1] {
                let (line, name) = at(k);
                return Err(err(
                    line,
                    format!(
                        "{name}: time {} s does not increase (previous {} s)",
                        t[k],
                        t[k - 1]
                    ),
                ));
            }
        }
        let n = t.len();
        let dt = (t[n - 1] - t[0]) / (n - 1) as f64;
        for k in 0..n {
            let dev = t[k] - (t[0] + k as f64 * dt);
            if dev.abs() > TIME_JITTER_TOLERANCE * dt {
                let (line, name) = at(k);
                return Err(err(
                    line,
                    format!(
                        "{name}: sampling is not uniform: {} s is {:.3e} s off the grid of \
                         period {dt:.6e} s (tolerance {} of a period)",
                        t[k], dev, TIME_JITTER_TOLERANCE
                    ),
                ));
            }
        }
        Ok(Self {
            t0_s: t[0],
            sample_period_s: dt,
            u,
            y,
        })
    }

    /// Write as CSV `t,u,y` (s, V, V). Values are written to 1e-9 V (`u`) and 1e-7 V (`y`),
    /// far below a 16-bit converter's step over ±10 V (3e-4 V).
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        let mut w = std::io::BufWriter::new(
            std::fs::File::create(path).map_err(crate::util::file_io::io_error("create", path))?,
        );
        let io = crate::util::file_io::io_error("write", path);
        writeln!(w, "t,u,y").map_err(io)?;
        let fs = self.sample_rate_hz();
        for (k, (u, y)) in self.u.iter().zip(&self.y).enumerate() {
            let t = self.t0_s + k as f64 / fs;
            writeln!(w, "{t},{u:.9},{y:.7}").map_err(io)?;
        }
        w.flush().map_err(io)
    }
}
