//! Records as labs write them: the text layout of a DAQ export, found from the file itself.
//!
//! - **Lines**: LF, CRLF or CR endings; a UTF-8 byte-order mark is skipped; blank lines and
//!   comment lines (starting with `#` or `%`) are skipped; non-numeric lines before the first
//!   row of numbers (a LabVIEW `.lvm` preamble, a title) are skipped too, and the last of them
//!   that names the columns is the header (a row of units right below it is read as units).
//! - **Delimiter**: tab, semicolon, comma or runs of whitespace, whichever splits the first
//!   rows into the same number of numeric fields (in that order of preference). With a tab or
//!   semicolon delimiter a decimal comma (`0,25`) is read as a decimal point.
//! - **Columns**: by [`RecordFormat::columns`] (header names, case-insensitive, or 1-based
//!   indices), else from the header by the usual names (see [`TIME_NAMES`], [`COMMAND_NAMES`],
//!   [`OUTPUT_NAMES`]), a unit in the name (`time [ms]`, `y_mV`) taken apart first.
//! - **Units**: the time column is converted to seconds and the command and output columns to
//!   volts by the scales given, else by the unit the header states (`ms`, `us`, `mV`, `uV`),
//!   else taken as s and V. A header in length units (`um`, `nm`) needs a scale (the sensor's
//!   V per unit). Instead of a time column, a sample rate may be given.
//! - **Timestamps** must increase and lie on a uniform grid within [`JITTER_TOLERANCE`](super::time_grid::JITTER_TOLERANCE) of a
//!   period; the rate is the least-squares slope of time against sample number.
//! - **Plausibility**: a sample rate outside [`SAMPLE_RATE_RANGE_HZ`] (no control loop runs
//!   there: time in ms read as s gives 20 Hz) or a command or output beyond
//!   [`CONVERTER_RANGE_V`] (mV read as V) is an error naming the column and the likely scale.

use super::record::Record;
use super::time_grid::{record_err, time_grid};
use crate::error::{Error, Result, Setting};
use std::path::Path;

use super::time_grid::SAMPLE_RATE_RANGE_HZ;

/// RMS timestamp jitter (fraction of a period) above which a warning says so.
pub(crate) const JITTER_WARNING: f64 = 0.02;
/// Largest magnitude of a command or output after scaling (V): no data converter's range
/// exceeds it (the common ones are ±10 V).
pub(crate) const CONVERTER_RANGE_V: f64 = 30.0;

/// Names of a time column (compared in lower case, spaces, `_` and `-` removed).
pub(crate) const TIME_NAMES: &[&str] = &[
    "t",
    "time",
    "times",
    "timestamp",
    "xvalue",
    "sec",
    "seconds",
    "elapsed",
    "elapsedtime",
];
/// Names of a command column (the amplifier input).
pub(crate) const COMMAND_NAMES: &[&str] = &[
    "u",
    "cmd",
    "command",
    "input",
    "in",
    "excitation",
    "drive",
    "dac",
    "ao",
    "ao0",
    "uin",
    "vin",
    "actuator",
];
/// Names of an output column (the sensor).
pub(crate) const OUTPUT_NAMES: &[&str] = &[
    "y",
    "sensor",
    "output",
    "out",
    "position",
    "pos",
    "displacement",
    "disp",
    "measured",
    "adc",
    "ai",
    "ai0",
    "vout",
];

/// A column chosen by header name (case-insensitive) or by 1-based index.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ColumnRef {
    /// By name.
    Name(String),
    /// By 1-based index.
    Index(usize),
}

impl ColumnRef {
    /// `3` is an index, anything else a name.
    pub fn parse(s: &str) -> Self {
        match s.trim().parse::<usize>() {
            Ok(i) => ColumnRef::Index(i),
            Err(_) => ColumnRef::Name(s.trim().to_string()),
        }
    }
}

impl std::fmt::Display for ColumnRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ColumnRef::Name(n) => write!(f, "`{n}`"),
            ColumnRef::Index(i) => write!(f, "column {i}"),
        }
    }
}

/// How to read a record; every field optional (found from the file where absent).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RecordFormat {
    /// Time, command and output columns; command and output only when
    /// [`RecordFormat::sample_rate_hz`] replaces the time column.
    pub columns: Option<Vec<ColumnRef>>,
    /// Seconds per unit of the time column.
    pub time_scale: Option<f64>,
    /// Volts per unit of the command column.
    pub u_scale: Option<f64>,
    /// Volts per unit of the output column.
    pub y_scale: Option<f64>,
    /// Sample rate (Hz) instead of a time column.
    pub sample_rate_hz: Option<f64>,
}

/// Field delimiter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Delimiter {
    /// `\t`
    Tab,
    /// `;`
    Semicolon,
    /// `,`
    Comma,
    /// runs of spaces or tabs
    Whitespace,
}

impl Delimiter {
    const ALL: [Delimiter; 4] = [
        Delimiter::Tab,
        Delimiter::Semicolon,
        Delimiter::Comma,
        Delimiter::Whitespace,
    ];

    /// Name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Delimiter::Tab => "tab",
            Delimiter::Semicolon => "semicolon",
            Delimiter::Comma => "comma",
            Delimiter::Whitespace => "whitespace",
        }
    }

    fn split(self, line: &str) -> Vec<&str> {
        let mut v: Vec<&str> = match self {
            Delimiter::Tab => line.split('\t').collect(),
            Delimiter::Semicolon => line.split(';').collect(),
            Delimiter::Comma => line.split(',').collect(),
            Delimiter::Whitespace => line.split_whitespace().collect(),
        };
        let v2: Vec<&str> = v
            .iter()
            .map(|f| f.trim().trim_matches('"').trim())
            .collect();
        v = v2;
        // a trailing delimiter (common in LabVIEW and spreadsheet exports) is no column
        while v.len() > 1 && v.last().is_some_and(|f| f.is_empty()) {
            v.pop();
        }
        v
    }
}

/// One column as read: which, and how it was scaled.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ColumnUse {
    /// 1-based index.
    pub index: usize,
    /// Header name (or `column N` without a header).
    pub name: String,
    /// Multiplier to SI (s or V).
    pub scale: f64,
    /// Where the scale came from (`given`, `header unit ms`, `default`).
    pub scale_from: String,
}

/// What the reader found in the file.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RecordSource {
    /// Delimiter.
    pub delimiter: Delimiter,
    /// Decimal commas were read as points.
    pub decimal_comma: bool,
    /// 1-based line of the header (`None`: no header).
    pub header_line: Option<usize>,
    /// Comment, blank and preamble lines skipped.
    pub skipped_lines: usize,
    /// Time column (`None` when a sample rate was given).
    pub time: Option<ColumnUse>,
    /// Command column.
    pub command: ColumnUse,
    /// Output column.
    pub output: ColumnUse,
    /// RMS deviation of the timestamps from the uniform grid (fraction of a period).
    pub jitter_rms: f64,
    /// Largest deviation (fraction of a period).
    pub jitter_max: f64,
    /// Findings worth a warning (timestamp jitter, a header unit overridden).
    pub warnings: Vec<String>,
}

/// A record and what the reader found.
#[derive(Clone, Debug, PartialEq)]
pub struct ReadRecord {
    /// The record, in s and V.
    pub record: Record,
    /// How it was read.
    pub source: RecordSource,
}

/// Unit of a column name (`time [ms]` → `ms`), with its SI multiplier and kind.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Unit {
    Time(f64),
    Volt(f64),
    Length(f64),
}

fn unit_of(s: &str) -> Option<(Unit, &'static str)> {
    let u = s.trim().to_lowercase().replace(['µ', 'μ'], "u");
    Some(match u.as_str() {
        "s" | "sec" => (Unit::Time(1.0), "s"),
        "ms" => (Unit::Time(1e-3), "ms"),
        "us" => (Unit::Time(1e-6), "us"),
        "ns" => (Unit::Time(1e-9), "ns"),
        "v" => (Unit::Volt(1.0), "V"),
        "mv" => (Unit::Volt(1e-3), "mV"),
        "uv" => (Unit::Volt(1e-6), "uV"),
        "kv" => (Unit::Volt(1e3), "kV"),
        "m" => (Unit::Length(1.0), "m"),
        "mm" => (Unit::Length(1e-3), "mm"),
        "um" => (Unit::Length(1e-6), "um"),
        "nm" => (Unit::Length(1e-9), "nm"),
        _ => return None,
    })
}

/// A header name split into its base (normalised) and unit: `Time [ms]`, `time (ms)`,
/// `time/ms`, `time_ms`, `time ms`.
fn split_name(name: &str) -> (String, Option<(Unit, &'static str)>) {
    let norm = |s: &str| {
        s.to_lowercase()
            .chars()
            .filter(|c| c.is_alphanumeric())
            .collect::<String>()
    };
    let t = name.trim();
    for (open, close) in [('[', ']'), ('(', ')'), ('{', '}')] {
        if let (Some(a), true) = (t.rfind(open), t.ends_with(close)) {
            if let Some(u) = unit_of(&t[a + 1..t.len() - 1]) {
                return (norm(&t[..a]), Some(u));
            }
        }
    }
    for sep in ['/', '_', ' ', '-'] {
        if let Some(a) = t.rfind(sep) {
            if a > 0 {
                if let Some(u) = unit_of(&t[a + 1..]) {
                    return (norm(&t[..a]), Some(u));
                }
            }
        }
    }
    (norm(t), None)
}

/// A field as a number; a decimal comma is accepted when `comma_ok`.
fn number(field: &str, comma_ok: bool) -> Option<f64> {
    if let Ok(v) = field.parse::<f64>() {
        return Some(v);
    }
    if comma_ok && field.matches(',').count() == 1 && !field.contains('.') {
        return field.replace(',', ".").parse::<f64>().ok();
    }
    None
}

/// A row of data: `width` fields, more than half of them numbers (other columns may hold
/// text, which is fine as long as it is not a column that is read).
fn data_row(fields: &[&str], width: usize, comma_ok: bool) -> bool {
    fields.len() == width
        && width >= 2
        && 2 * fields
            .iter()
            .filter(|f| number(f, comma_ok).is_some())
            .count()
            > width
}

/// Lines of the text with their 1-based numbers: BOM removed, CR and CRLF as LF, blank and
/// comment lines dropped.
fn content_lines(text: &str) -> (Vec<(usize, String)>, usize) {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let text = text.replace("\r\n", "\n").replace('\r', "\n");
    let mut skipped = 0;
    let mut out = Vec::new();
    for (i, l) in text.split('\n').enumerate() {
        let t = l.trim();
        if t.is_empty() {
            continue;
        }
        if t.starts_with('#') || t.starts_with('%') {
            skipped += 1;
            continue;
        }
        out.push((i + 1, l.trim_end().to_string()));
    }
    (out, skipped)
}

/// The delimiter that splits the most of the first rows into equally many fields, most of
/// them numbers; and that number of fields.
fn detect_delimiter(lines: &[(usize, String)]) -> Option<(Delimiter, usize)> {
    let probe: Vec<&str> = lines.iter().take(60).map(|(_, l)| l.as_str()).collect();
    let mut best: Option<(Delimiter, usize, usize)> = None;
    for d in Delimiter::ALL {
        let comma_ok = d != Delimiter::Comma;
        let mut counts = std::collections::BTreeMap::<usize, usize>::new();
        for l in &probe {
            let f = d.split(l);
            if data_row(&f, f.len(), comma_ok) {
                *counts.entry(f.len()).or_default() += 1;
            }
        }
        if let Some((&width, &rows)) = counts.iter().max_by_key(|(w, r)| (**r, **w)) {
            if best.is_none_or(|b| rows > b.2) {
                best = Some((d, width, rows));
            }
        }
    }
    best.map(|(d, w, _)| (d, w))
}

/// Which role a column plays.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    Time,
    Command,
    Output,
}

impl Role {
    fn what(self) -> &'static str {
        match self {
            Role::Time => "time",
            Role::Command => "command (u)",
            Role::Output => "output (y)",
        }
    }
    fn names(self) -> &'static [&'static str] {
        match self {
            Role::Time => TIME_NAMES,
            Role::Command => COMMAND_NAMES,
            Role::Output => OUTPUT_NAMES,
        }
    }
    fn setting(self) -> Setting {
        match self {
            Role::Time => Setting::TimeScale,
            Role::Command => Setting::CommandScale,
            Role::Output => Setting::OutputScale,
        }
    }
}

impl RecordFormat {
    /// Check the given values; errors name the setting.
    ///
    /// # Errors
    /// A scale or rate that is not finite and positive, or a column list of the wrong length.
    pub fn validate(&self) -> Result<()> {
        for (setting, v) in [
            (Setting::TimeScale, self.time_scale),
            (Setting::CommandScale, self.u_scale),
            (Setting::OutputScale, self.y_scale),
            (Setting::SampleRate, self.sample_rate_hz),
        ] {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return Err(Error::Argument {
                        setting,
                        value: crate::error::show(v),
                        reason: "must be finite and > 0".into(),
                    });
                }
            }
        }
        if self.sample_rate_hz.is_some() && self.time_scale.is_some() {
            return Err(Error::Argument {
                setting: Setting::TimeScale,
                value: crate::error::show(self.time_scale.unwrap_or(1.0)),
                reason: "a given sample rate replaces the time column; give one or the other"
                    .into(),
            });
        }
        if let Some(c) = &self.columns {
            let want = if self.sample_rate_hz.is_some() { 2 } else { 3 };
            if c.len() != want {
                return Err(Error::Argument {
                    setting: Setting::RecordColumns,
                    value: c
                        .iter()
                        .map(|x| x.to_string())
                        .collect::<Vec<_>>()
                        .join(","),
                    reason: if want == 3 {
                        "needs three columns: time, command, output".into()
                    } else {
                        "with a given sample rate, two columns: command, output".into()
                    },
                });
            }
            if let Some(ColumnRef::Index(0)) = c.iter().find(|x| **x == ColumnRef::Index(0)) {
                return Err(Error::Argument {
                    setting: Setting::RecordColumns,
                    value: "0".into(),
                    reason: "column indices start at 1".into(),
                });
            }
        }
        Ok(())
    }

    /// Read and check a record in this format; `origin` names the source in errors.
    ///
    /// # Errors
    /// See the module documentation: an empty or unreadable layout, a column that cannot be
    /// found or is ambiguous, a value that is not a finite number (with its line), timestamps
    /// that do not increase or are not uniform, implausible units (naming the column and the
    /// scale that would fix it).
    pub fn parse(&self, text: &str, origin: &str) -> Result<ReadRecord> {
        self.validate()?;
        let (lines, comments) = content_lines(text);
        let layout = Layout::find(&lines, comments, origin)?;
        let (roles, idx) = self.resolve_columns(&layout, origin)?;
        let mut warnings = Vec::new();
        let uses: Vec<ColumnUse> = roles
            .iter()
            .zip(&idx)
            .map(|(&r, &i)| self.column_use(&layout, r, i, origin, &mut warnings))
            .collect::<Result<_>>()?;
        let (mut cols, line_of) = layout.values(&lines, &idx, &uses, origin)?;
        let n = line_of.len();
        if n < 2 {
            return Err(record_err(
                origin,
                None,
                format!("{n} samples: a record needs at least two"),
            ));
        }
        let (y, u) = (
            cols.pop().expect("3 columns"),
            cols.pop().expect("3 columns"),
        );
        let (t0, dt, jitter_rms, jitter_max, time) =
            self.time_axis(&mut cols, &uses, &line_of, origin)?;
        let (command, output) = (uses[uses.len() - 2].clone(), uses[uses.len() - 1].clone());
        check_sample_rate(1.0 / dt, time.as_ref(), origin)?;
        check_converter_range(
            &[(Role::Command, &command, &u), (Role::Output, &output, &y)],
            origin,
        )?;
        if jitter_rms > JITTER_WARNING {
            let tname = time.as_ref().map_or("", |t| t.name.as_str());
            warnings.push(format!(
                "timestamps: column `{tname}` jitters by {:.1} % of a period RMS ({:.1} % at \
                 most); if the sampling itself jitters, phase errors grow with frequency",
                100.0 * jitter_rms,
                100.0 * jitter_max
            ));
        }
        let (delim, comma_ok, first_data) = (layout.delim, layout.comma_ok, layout.first_data);
        Ok(ReadRecord {
            record: Record {
                t0_s: t0,
                sample_period_s: dt,
                u,
                y,
            },
            source: RecordSource {
                delimiter: delim,
                decimal_comma: comma_ok
                    && lines[first_data..]
                        .iter()
                        .take(5)
                        .any(|(_, l)| delim.split(l).iter().any(|f| f.contains(','))),
                header_line: layout.header_line,
                skipped_lines: layout.skipped,
                time,
                command,
                output,
                jitter_rms,
                jitter_max,
                warnings,
            },
        })
    }

    /// Start, period and jitter (RMS, largest) of the time column (popped from `cols`), and
    /// the column; or the given sample rate's.
    fn time_axis(
        &self,
        cols: &mut Vec<Vec<f64>>,
        uses: &[ColumnUse],
        line_of: &[usize],
        origin: &str,
    ) -> Result<(f64, f64, f64, f64, Option<ColumnUse>)> {
        Ok(match self.sample_rate_hz {
            Some(fs) => (0.0, 1.0 / fs, 0.0, 0.0, None),
            None => {
                let t = cols.pop().expect("time column");
                let tu = &uses[0];
                let at = |k: usize| {
                    (
                        Some(line_of[k]),
                        format!("column `{}`", tu.name),
                        format!("line {}", line_of[k]),
                    )
                };
                let (t0, dt, rms, max) = time_grid(&t, &at, origin)?;
                (t0, dt, rms, max, Some(tu.clone()))
            }
        })
    }

    /// The roles to read (time only without a given sample rate) and the 0-based column of
    /// each: the given columns, else the header's usual names; one column in two roles is an
    /// error.
    fn resolve_columns(&self, layout: &Layout, origin: &str) -> Result<(Vec<Role>, Vec<usize>)> {
        let roles: Vec<Role> = if self.sample_rate_hz.is_some() {
            vec![Role::Command, Role::Output]
        } else {
            vec![Role::Time, Role::Command, Role::Output]
        };
        let mut idx = Vec::with_capacity(3);
        for (k, &role) in roles.iter().enumerate() {
            idx.push(match &self.columns {
                Some(c) => layout.column(&c[k], role, origin)?,
                None => layout.by_name(role, origin)?,
            });
        }
        for a in 0..idx.len() {
            for b in a + 1..idx.len() {
                if idx[a] == idx[b] {
                    return Err(Error::Argument {
                        setting: Setting::RecordColumns,
                        value: layout.names[idx[a]].clone(),
                        reason: format!(
                            "the same column is both the {} and the {}",
                            roles[a].what(),
                            roles[b].what()
                        ),
                    });
                }
            }
        }
        Ok((roles, idx))
    }

    /// How column `i` is read in `role`: its scale, from the given one (a header unit that
    /// disagrees is a warning), else the header's unit, else 1.
    fn column_use(
        &self,
        layout: &Layout,
        role: Role,
        i: usize,
        origin: &str,
        warnings: &mut Vec<String>,
    ) -> Result<ColumnUse> {
        let given = match role {
            Role::Time => self.time_scale,
            Role::Command => self.u_scale,
            Role::Output => self.y_scale,
        };
        let unit = layout.split[i].1;
        let name = layout.names[i].clone();
        let (scale, from) = match (given, unit) {
            (Some(g), Some((u, label))) => {
                let f = match u {
                    Unit::Time(f) | Unit::Volt(f) | Unit::Length(f) => f,
                };
                if matches!(u, Unit::Length(_)) || (g / f - 1.0).abs() < 1e-9 {
                    (g, "given".to_string())
                } else {
                    warnings.push(format!(
                        "column `{name}`: the header says {label} (x {}) but the {} given \
                         is {}; the given scale is used",
                        crate::error::show(f),
                        role.setting(),
                        crate::error::show(g)
                    ));
                    (g, "given".to_string())
                }
            }
            (Some(g), None) => (g, "given".to_string()),
            (None, Some((u, label))) => match (role, u) {
                (Role::Time, Unit::Time(f)) => (f, format!("header unit {label}")),
                (Role::Command | Role::Output, Unit::Volt(f)) => {
                    (f, format!("header unit {label}"))
                }
                _ => return Err(unit_mismatch(role, u, label, name, origin)),
            },
            (None, None) => (1.0, "default".to_string()),
        };
        Ok(ColumnUse {
            index: i + 1,
            name,
            scale,
            scale_from: from,
        })
    }

    /// [`RecordFormat::parse`] of a file.
    ///
    /// # Errors
    /// The file cannot be read, or see [`RecordFormat::parse`].
    pub fn read(&self, path: &Path) -> Result<ReadRecord> {
        self.validate()?;
        crate::util::file_io::load(path, |text, origin| self.parse(text, origin))
    }
}

/// The layout of a record's text: delimiter, header (with a units row) and where the data
/// start.
struct Layout {
    delim: Delimiter,
    /// Fields per data row.
    width: usize,
    /// A decimal comma may be read (any delimiter but a comma).
    comma_ok: bool,
    /// Index in the content lines of the first data row.
    first_data: usize,
    /// There is a header line.
    has_header: bool,
    /// 1-based line of the header.
    header_line: Option<usize>,
    /// Comment, blank and preamble lines skipped.
    skipped: usize,
    /// Column names (header fields, or `column N`).
    names: Vec<String>,
    /// Each name's normalised base and unit (from the name or the units row).
    split: Vec<(String, Option<(Unit, &'static str)>)>,
}

impl Layout {
    /// The delimiter and the width of the data rows, then the header: the last line before
    /// the data with `width` fields naming the columns; a units row right below it is read as
    /// units.
    fn find(lines: &[(usize, String)], comments: usize, origin: &str) -> Result<Self> {
        let (delim, width) = detect_delimiter(lines).ok_or_else(|| {
            record_err(
                origin,
                None,
                "0 samples: a record needs at least two (expected a header naming t, u, y and \
                 one sample per line, separated by tabs, semicolons, commas or spaces)"
                    .into(),
            )
        })?;
        let comma_ok = delim != Delimiter::Comma;
        let first_data = lines
            .iter()
            .position(|(_, l)| data_row(&delim.split(l), width, comma_ok))
            .expect("the delimiter was chosen on a numeric row");
        let pre: Vec<SplitLine> = lines[..first_data]
            .iter()
            .map(|(n, l)| (*n, delim.split(l).iter().map(|s| s.to_string()).collect()))
            .collect();
        let (header, units_row) = header_and_units(&pre, width);
        let skipped = comments + first_data
            - usize::from(header.is_some())
            - usize::from(units_row.is_some());
        let names: Vec<String> = match &header {
            Some((_, f)) => f.clone(),
            None => (1..=width).map(|i| format!("column {i}")).collect(),
        };
        let split: Vec<(String, Option<(Unit, &'static str)>)> = names
            .iter()
            .enumerate()
            .map(|(i, n)| {
                let (base, unit) = split_name(n);
                let unit = unit.or_else(|| {
                    units_row
                        .as_ref()
                        .and_then(|r| unit_of(r[i].trim_matches(['[', ']', '(', ')'])))
                });
                (base, unit)
            })
            .collect();
        Ok(Layout {
            delim,
            width,
            comma_ok,
            first_data,
            has_header: header.is_some(),
            header_line: header.as_ref().map(|h| h.0),
            skipped,
            names,
            split,
        })
    }

    /// The column names, comma-separated, for errors.
    fn listing(&self) -> String {
        self.names.join(", ")
    }

    /// The 0-based index of a given column in `role`.
    fn column(&self, r: &ColumnRef, role: Role, origin: &str) -> Result<usize> {
        let width = self.width;
        match r {
            ColumnRef::Index(i) => {
                if *i >= 1 && *i <= width {
                    Ok(i - 1)
                } else {
                    Err(Error::Argument {
                        setting: Setting::RecordColumns,
                        value: i.to_string(),
                        reason: format!("the {} column: {origin} has {width} columns", role.what()),
                    })
                }
            }
            ColumnRef::Name(n) => {
                let want = n.trim().to_lowercase();
                let (base, _) = split_name(n);
                self.names
                    .iter()
                    .position(|h| h.trim().to_lowercase() == want)
                    .or_else(|| self.split.iter().position(|(b, _)| *b == base))
                    .ok_or_else(|| Error::Argument {
                        setting: Setting::RecordColumns,
                        value: n.clone(),
                        reason: format!(
                            "no {} column of that name in {origin} (header: {})",
                            role.what(),
                            self.listing()
                        ),
                    })
            }
        }
    }

    /// The 0-based index of the one header column with a usual name of `role`.
    fn by_name(&self, role: Role, origin: &str) -> Result<usize> {
        if !self.has_header {
            return Err(record_err(
                origin,
                None,
                format!(
                    "no header line: name the columns (t, u, y) in a header, or choose them \
                     by 1-based index ({} columns; {})",
                    self.width,
                    Setting::RecordColumns
                ),
            ));
        }
        let hits: Vec<usize> = self
            .split
            .iter()
            .enumerate()
            .filter(|(_, (b, _))| role.names().contains(&b.as_str()))
            .map(|(i, _)| i)
            .collect();
        match hits.len() {
            1 => Ok(hits[0]),
            0 => Err(record_err(
                origin,
                self.header_line,
                format!(
                    "missing column `{}` in the header (found: {}); need the {} column \
                     named one of {}, or the columns chosen by name or index ({})",
                    match role {
                        Role::Time => "t",
                        Role::Command => "u",
                        Role::Output => "y",
                    },
                    self.listing(),
                    role.what(),
                    role.names().join(", "),
                    Setting::RecordColumns
                ),
            )),
            _ => Err(record_err(
                origin,
                self.header_line,
                format!(
                    "several columns could be the {}: {}; choose one ({})",
                    role.what(),
                    hits.iter()
                        .map(|&i| format!("`{}`", self.names[i]))
                        .collect::<Vec<_>>()
                        .join(", "),
                    Setting::RecordColumns
                ),
            )),
        }
    }

    /// The values of columns `idx`, scaled, and the 1-based line of each row.
    fn values(
        &self,
        lines: &[(usize, String)],
        idx: &[usize],
        uses: &[ColumnUse],
        origin: &str,
    ) -> Result<(Vec<Vec<f64>>, Vec<usize>)> {
        let width = self.width;
        let mut cols: Vec<Vec<f64>> = vec![Vec::new(); idx.len()];
        let mut line_of = Vec::new();
        for (no, l) in &lines[self.first_data..] {
            let f = self.delim.split(l);
            if f.len() != width {
                return Err(record_err(
                    origin,
                    Some(*no),
                    format!("{} fields, the data rows have {width}", f.len()),
                ));
            }
            for (k, &c) in idx.iter().enumerate() {
                let raw = f[c];
                let v = number(raw, self.comma_ok).ok_or_else(|| {
                    record_err(
                        origin,
                        Some(*no),
                        format!("column `{}`: `{raw}` is not a number", self.names[c]),
                    )
                })?;
                if !v.is_finite() {
                    return Err(record_err(
                        origin,
                        Some(*no),
                        format!("column `{}`: `{raw}` is not finite", self.names[c]),
                    ));
                }
                cols[k].push(v * uses[k].scale);
            }
            line_of.push(*no);
        }
        Ok((cols, line_of))
    }
}

/// A line's 1-based number and its fields.
type SplitLine = (usize, Vec<String>);

/// Header line and units row of the lines before the data: scanning back, a units row right
/// above the data is taken first; the next line with `width` fields is the header.
fn header_and_units(pre: &[SplitLine], width: usize) -> (Option<SplitLine>, Option<Vec<String>>) {
    let is_units_row = |f: &[String]| {
        f.iter()
            .all(|x| x.is_empty() || unit_of(x.trim_matches(['[', ']', '(', ')'])).is_some())
    };
    let mut header: Option<SplitLine> = None;
    let mut units_row: Option<Vec<String>> = None;
    for (k, (n, f)) in pre.iter().enumerate().rev() {
        if f.len() != width {
            continue;
        }
        if is_units_row(f) && k + 1 == pre.len() && units_row.is_none() {
            units_row = Some(f.clone());
            continue;
        }
        header = Some((*n, f.clone()));
        break;
    }
    (header, units_row)
}

/// The error for a header unit that is not one of `role`'s (a length unit on the output needs
/// the sensor's scale).
fn unit_mismatch(role: Role, u: Unit, label: &str, name: String, origin: &str) -> Error {
    Error::RecordUnits {
        file: origin.to_string(),
        column: name,
        message: format!(
            "the header gives {label}, which is not a unit of the {} \
             (s for time, V for the command and the sensor output)",
            role.what()
        ),
        fix: role.setting(),
        suggestion: match (role, u) {
            (Role::Output, Unit::Length(_)) => {
                format!("the sensor's volts per {label}")
            }
            _ => "the multiplier to s or V".into(),
        },
    }
}

/// A sample rate `fs` outside [`SAMPLE_RATE_RANGE_HZ`] is an error naming the time column
/// (or the given rate) and the time scale that would give a plausible rate.
fn check_sample_rate(fs: f64, time: Option<&ColumnUse>, origin: &str) -> Result<()> {
    let (lo, hi) = SAMPLE_RATE_RANGE_HZ;
    if (lo..=hi).contains(&fs) {
        return Ok(());
    }
    let (column, fix, message) = match time {
        Some(tc) => (
            tc.name.clone(),
            Setting::TimeScale,
            format!(
                "the timestamps give a sample rate of {} Hz (x {} to s), far from any \
                 control loop ({}-{} Hz)",
                crate::error::sig(fs),
                crate::error::show(tc.scale),
                lo,
                crate::error::show(hi)
            ),
        ),
        None => (
            "(none)".into(),
            Setting::SampleRate,
            format!(
                "the sample rate {} Hz is far from any control loop",
                crate::error::sig(fs)
            ),
        ),
    };
    let base = time.map_or(1.0, |t| t.scale);
    let suggestion = if fs < lo {
        // time in ms or us read as s
        [1e-3, 1e-6]
            .iter()
            .find(|&&f| (lo..=hi).contains(&(fs * base / f)))
            .map_or("a time scale that gives the loop's rate".into(), |f| {
                format!(
                    "{} (time in {})",
                    crate::error::show(base * f),
                    if *f == 1e-3 { "ms" } else { "us" }
                )
            })
    } else {
        [1e3, 1e6]
            .iter()
            .find(|&&f| (lo..=hi).contains(&(fs * base / f)))
            .map_or("a time scale that gives the loop's rate".into(), |f| {
                format!(
                    "{} (time in {})",
                    crate::error::show(base * f),
                    if *f == 1e3 { "ks" } else { "Ms" }
                )
            })
    };
    Err(Error::RecordUnits {
        file: origin.to_string(),
        column,
        message,
        fix,
        suggestion,
    })
}

/// A command or output beyond [`CONVERTER_RANGE_V`] is an error naming the column and the
/// scale (mV or uV) that would bring it in range.
fn check_converter_range(columns: &[(Role, &ColumnUse, &Vec<f64>)], origin: &str) -> Result<()> {
    for &(role, cu, v) in columns {
        let peak = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        if peak > CONVERTER_RANGE_V {
            let fix = [1e-3, 1e-6]
                .iter()
                .find(|&&f| peak * f <= CONVERTER_RANGE_V)
                .map_or("the multiplier to volts".to_string(), |f| {
                    format!(
                        "{} (the column in {})",
                        crate::error::show(cu.scale * f),
                        if *f == 1e-3 { "mV" } else { "uV" }
                    )
                });
            return Err(Error::RecordUnits {
                file: origin.to_string(),
                column: cu.name.clone(),
                message: format!(
                    "the {} reaches {} V (x {} to V), beyond any data converter's range \
                     (|v| <= {CONVERTER_RANGE_V} V){}",
                    role.what(),
                    crate::error::sig(peak),
                    crate::error::show(cu.scale),
                    if role == Role::Command {
                        "; a record of the amplifier output is divided by the amplifier's gain"
                    } else {
                        ""
                    }
                ),
                fix: role.setting(),
                suggestion: fix,
            });
        }
    }
    Ok(())
}

/// Reading a record file: the layout [`RecordFormat::default`] finds.
impl Record {
    /// Read and check a record whose header names `t`, `u` and `y` (or their usual aliases),
    /// in s and V; any delimiter and layout [`RecordFormat`] reads.
    ///
    /// # Errors
    /// See [`RecordFormat::parse`].
    pub fn from_csv_file(path: &Path) -> Result<Self> {
        RecordFormat::default().read(path).map(|r| r.record)
    }

    /// [`Record::from_csv_file`] of text; `origin` names the source in errors.
    ///
    /// # Errors
    /// See [`RecordFormat::parse`].
    pub fn from_csv_str(text: &str, origin: &str) -> Result<Self> {
        RecordFormat::default()
            .parse(text, origin)
            .map(|r| r.record)
    }
}
