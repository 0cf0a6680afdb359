//! Experiment records: uniformly sampled command `u` (amplifier input, V) and output `y`
//! (sensor, V).
//!
//! `nanoservo experiment` writes CSV `t,u,y`; records from a lab's DAQ are read in whatever
//! layout it exports (the `record_format` module: delimiters, comments, headers, units).
//! `u_k` is the command written at `t_k` right after `y_k` was read (the convention of the
//! project's loop and of `nanoservo experiment`); how many samples later it reaches the DAC
//! is the record's delay, which the linear identification finds from the data or is told.

use super::time_grid::{SAMPLE_RATE_RANGE_HZ, snap_rate, time_grid};
use crate::error::{Error, Result};
use std::io::Write;
use std::path::Path;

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
    /// Sample rate (Hz): `1/T`, to nine significant digits when it is that close to them (a
    /// period of 4e-5 s is 25 kHz, not 24999.999999999996 Hz).
    pub fn sample_rate_hz(&self) -> f64 {
        snap_rate(1.0 / self.sample_period_s)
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

    /// A record of sampled arrays (`t` s, `u` V, `y` V), with the checks a record file gets
    /// (`RecordFormat::parse`: finite values, increasing time on a uniform grid, a plausible
    /// sample rate); `origin` names the data in errors, which name the array and index at
    /// fault.
    ///
    /// # Errors
    /// [`Error::Record`]: arrays of different lengths, fewer than two samples, a value that is
    /// not finite, time that does not increase or is not uniformly sampled, a sample rate
    /// outside 100 Hz to 10 MHz.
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
        if t.len() < 2 {
            return Err(err(format!(
                "{} samples: a record needs at least two",
                t.len()
            )));
        }
        let at = |k: usize| (None, format!("t[{k}]"), format!("t[{k}]"));
        let (t0_s, sample_period_s, _, _) = time_grid(t, &at, origin)?;
        let fs = 1.0 / sample_period_s;
        let (lo, hi) = SAMPLE_RATE_RANGE_HZ;
        if !(lo..=hi).contains(&fs) {
            return Err(err(format!(
                "t: the times give a sample rate of {} Hz, far from any control loop \
                 ({lo}-{} Hz): give t in s",
                crate::error::sig(fs),
                crate::error::show(hi)
            )));
        }
        Ok(Self {
            t0_s,
            sample_period_s,
            u: u.to_vec(),
            y: y.to_vec(),
        })
    }

    /// Write as a LabVIEW-style measurement file: a `.lvm` preamble, a `%` comment, then tab
    /// separated `X_Value`, `Command`, `Sensor` with time in ms and voltages in mV (what a
    /// lab's DAQ export looks like; `identify` reads it with `--time-scale 0.001 --u-scale
    /// 0.001 --y-scale 0.001`). Values to 1e-6 mV (`u`) and 1e-4 mV (`y`).
    ///
    /// # Errors
    /// The file cannot be created or written.
    pub fn write_labview(&self, path: &Path) -> Result<()> {
        let mut w = std::io::BufWriter::new(
            std::fs::File::create(path).map_err(crate::util::file_io::io_error("create", path))?,
        );
        let io = crate::util::file_io::io_error("write", path);
        write!(
            w,
            "LabVIEW Measurement\t\r\nWriter_Version\t2\r\nReader_Version\t2\r\nSeparator\tTab\r\n\
             Decimal_Separator\t.\r\n***End_of_Header***\t\r\n\
             % channels: X_Value = time (ms), Command = amplifier input (mV), Sensor = capacitive sensor (mV)\r\n\
             X_Value\tCommand\tSensor\r\n"
        )
        .map_err(io)?;
        let fs = self.sample_rate_hz();
        for (k, (u, y)) in self.u.iter().zip(&self.y).enumerate() {
            let t = (self.t0_s + k as f64 / fs) * 1e3;
            write!(w, "{t:.5}\t{:.6}\t{:.4}\r\n", u * 1e3, y * 1e3).map_err(io)?;
        }
        w.flush().map_err(io)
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
