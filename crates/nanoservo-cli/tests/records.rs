//! Records as labs write them: delimiters, comments, BOM, line endings, headers and units,
//! columns by name or index, a sample rate instead of a time column, jitter, and errors that
//! name the column and the likely fix.

use crate::{run_cli, scratch_file};
use nanoservo::error::{Error, Setting};
use nanoservo::ident::{ColumnRef, Delimiter, Record, RecordFormat};

/// A record at 20 kHz whose command and output are distinct smooth signals (no value repeats).
fn sample_record(n: usize) -> Record {
    let fs = 20_000.0;
    Record {
        t0_s: 0.0,
        sample_period_s: 1.0 / fs,
        u: (0..n)
            .map(|k| 5.0 + 0.2 * (k as f64 * 0.013).sin())
            .collect(),
        y: (0..n)
            .map(|k| 2.7 + 0.1 * (k as f64 * 0.011 + 0.3).cos())
            .collect(),
    }
}

/// `rec` as text: `header`, one row per sample with time, command and output in the given
/// units (multipliers from s and V), joined by `sep`, lines ended by `eol`.
fn lab_text(
    rec: &Record,
    preamble: &str,
    header: &str,
    sep: &str,
    eol: &str,
    (t_unit, v_unit): (f64, f64),
    order: [usize; 3],
) -> String {
    let mut s = String::from(preamble);
    s.push_str(header);
    s.push_str(eol);
    for k in 0..rec.len() {
        let cols = [
            format!("{:.6}", k as f64 * rec.sample_period_s / t_unit),
            format!("{:.6}", rec.u[k] / v_unit),
            format!("{:.6}", rec.y[k] / v_unit),
        ];
        let row: Vec<&str> = order.iter().map(|&i| cols[i].as_str()).collect();
        s.push_str(&row.join(sep));
        s.push_str(eol);
    }
    s
}

fn assert_same(a: &Record, b: &Record, tol: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}");
    assert!(
        (a.sample_rate_hz() - b.sample_rate_hz()).abs() < 1e-6 * b.sample_rate_hz(),
        "{what}: {} Hz vs {} Hz",
        a.sample_rate_hz(),
        b.sample_rate_hz()
    );
    for k in 0..a.len() {
        assert!(
            (a.u[k] - b.u[k]).abs() <= tol && (a.y[k] - b.y[k]).abs() <= tol,
            "{what}: sample {k}: ({}, {}) vs ({}, {})",
            a.u[k],
            a.y[k],
            b.u[k],
            b.y[k]
        );
    }
}

#[test]
fn labview_tab_file_with_ms_mv_bom_crlf_and_preamble() {
    let rec = sample_record(400);
    let text = lab_text(
        &rec,
        "\u{feff}LabVIEW Measurement\t\r\nWriter_Version\t2\r\n***End_of_Header***\t\r\n% stage X, chirp\r\n",
        "Time [ms]\tCommand [mV]\tSensor (mV)",
        "\t",
        "\r\n",
        (1e-3, 1e-3),
        [0, 1, 2],
    );
    let r = RecordFormat::default().parse(&text, "lab.lvm").unwrap();
    // units from the header: ms and mV to s and V (6 decimals of mV: 1e-9 V)
    assert_same(&r.record, &rec, 1e-9, "header units");
    let s = &r.source;
    assert_eq!(s.delimiter, Delimiter::Tab);
    assert_eq!(s.header_line, Some(5));
    assert_eq!(s.command.scale_from, "header unit mV");
    assert_eq!(s.time.as_ref().unwrap().scale, 1e-3);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    // the same file with bare names and the scales given; CR line endings
    let bare = lab_text(
        &rec,
        "",
        "time\tcmd\tposition",
        "\t",
        "\r",
        (1e-3, 1e-3),
        [0, 1, 2],
    );
    let f = RecordFormat {
        time_scale: Some(1e-3),
        u_scale: Some(1e-3),
        y_scale: Some(1e-3),
        ..RecordFormat::default()
    };
    let r = f.parse(&bare, "bare.txt").unwrap();
    assert_same(&r.record, &rec, 1e-9, "given scales");
    assert_eq!(r.source.output.name, "position");
}

#[test]
fn semicolons_with_decimal_commas_and_whitespace_by_index() {
    let rec = sample_record(300);
    let semi = lab_text(
        &rec,
        "# exported\n",
        "Zeit;Ausgang;Messwert",
        ";",
        "\n",
        (1.0, 1.0),
        [0, 1, 2],
    )
    .replace('.', ",");
    // names nobody guesses: chosen by name, case-insensitive
    let f = RecordFormat {
        columns: Some(vec![
            ColumnRef::parse("zeit"),
            ColumnRef::parse("AUSGANG"),
            ColumnRef::parse("messwert"),
        ]),
        ..RecordFormat::default()
    };
    let r = f.parse(&semi, "semi.csv").unwrap();
    assert_eq!(r.source.delimiter, Delimiter::Semicolon);
    assert!(r.source.decimal_comma);
    assert_same(&r.record, &rec, 1e-6, "semicolons");
    // whitespace-separated, columns in another order, chosen by 1-based index
    let ws = lab_text(&rec, "", "y   t   u", "   ", "\n", (1.0, 1.0), [2, 0, 1]);
    let f = RecordFormat {
        columns: Some(vec![
            ColumnRef::Index(2),
            ColumnRef::Index(3),
            ColumnRef::Index(1),
        ]),
        ..RecordFormat::default()
    };
    let r = f.parse(&ws, "ws.dat").unwrap();
    assert_eq!(r.source.delimiter, Delimiter::Whitespace);
    assert_same(&r.record, &rec, 1e-6, "whitespace by index");
    // and without --columns the header's y/t/u are found in any order
    let r = RecordFormat::default().parse(&ws, "ws.dat").unwrap();
    assert_same(&r.record, &rec, 1e-6, "whitespace by name");
}

#[test]
fn a_sample_rate_replaces_the_time_column() {
    let rec = sample_record(200);
    let text: String = std::iter::once("u,y\n".to_string())
        .chain((0..rec.len()).map(|k| format!("{:.9},{:.9}\n", rec.u[k], rec.y[k])))
        .collect();
    let f = RecordFormat {
        sample_rate_hz: Some(20_000.0),
        ..RecordFormat::default()
    };
    let r = f.parse(&text, "norate.csv").unwrap();
    assert_same(&r.record, &rec, 1e-9, "sample rate");
    assert!(r.source.time.is_none());
    // without it the time column is missing, and the message says what to do
    let e = RecordFormat::default()
        .parse(&text, "norate.csv")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("missing column `t`") && e.contains("time"),
        "{e}"
    );
    // a time scale and a sample rate together are contradictory
    let e = RecordFormat {
        sample_rate_hz: Some(20_000.0),
        time_scale: Some(1e-3),
        ..RecordFormat::default()
    }
    .parse(&text, "x")
    .unwrap_err();
    assert!(
        matches!(
            e,
            Error::Argument {
                setting: Setting::TimeScale,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn jittered_timestamps_give_the_rate_and_a_warning() {
    let rec = sample_record(2000);
    // deterministic jitter of +-8 % of a period (a software timestamp), rate from the slope
    let text: String = std::iter::once("t,u,y\n".to_string())
        .chain((0..rec.len()).map(|k| {
            let j = 0.08 * ((k as f64 * 1.7).sin());
            let t = (k as f64 + j) / 20_000.0;
            format!("{t:.9},{:.9},{:.9}\n", rec.u[k], rec.y[k])
        }))
        .collect();
    let r = RecordFormat::default().parse(&text, "jitter.csv").unwrap();
    assert!((r.record.sample_rate_hz() / 20_000.0 - 1.0).abs() < 1e-5);
    assert!(r.source.jitter_max > 0.07 && r.source.jitter_max <= 0.081);
    assert!(
        r.source
            .warnings
            .iter()
            .any(|w| w.starts_with("timestamps:")),
        "{:?}",
        r.source.warnings
    );
    // a dropped sample is a gap of two periods: an error naming the line
    let gap: String = std::iter::once("t,u,y\n".to_string())
        .chain((0..rec.len()).filter(|k| *k != 700).map(|k| {
            format!(
                "{:.9},{:.9},{:.9}\n",
                k as f64 / 20_000.0,
                rec.u[k],
                rec.y[k]
            )
        }))
        .collect();
    let e = RecordFormat::default()
        .parse(&gap, "gap.csv")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("gap of 2.00 periods") && e.contains("line 702"),
        "{e}"
    );
}

#[test]
fn impossible_units_name_the_column_and_the_likely_fix() {
    let rec = sample_record(300);
    // time in ms read as s: 20 Hz
    let ms = lab_text(&rec, "", "t,u,y", ",", "\n", (1e-3, 1.0), [0, 1, 2]);
    let e = RecordFormat::default().parse(&ms, "ms.csv").unwrap_err();
    match &e {
        Error::RecordUnits {
            column,
            fix,
            suggestion,
            ..
        } => {
            assert_eq!(column, "t");
            assert_eq!(*fix, Setting::TimeScale);
            assert!(suggestion.starts_with("0.001"), "{suggestion}");
        }
        other => panic!("{other}"),
    }
    // mV read as V: beyond any converter
    let mv = lab_text(&rec, "", "t,u,y", ",", "\n", (1.0, 1e-3), [0, 1, 2]);
    let e = RecordFormat::default().parse(&mv, "mv.csv").unwrap_err();
    assert!(
        matches!(&e, Error::RecordUnits { column, fix: Setting::CommandScale, suggestion, .. }
            if column == "u" && suggestion.starts_with("0.001")),
        "{e}"
    );
    // a length unit in the header needs the sensor's volts per unit
    let um = lab_text(
        &rec,
        "",
        "t,u,position [um]",
        ",",
        "\n",
        (1.0, 1.0),
        [0, 1, 2],
    );
    let e = RecordFormat::default().parse(&um, "um.csv").unwrap_err();
    assert!(
        matches!(
            &e,
            Error::RecordUnits {
                fix: Setting::OutputScale,
                ..
            }
        ),
        "{e}"
    );
    // the CLI names the flag
    let p = scratch_file("records_ms.csv", &ms);
    let (code, out, err) = run_cli(&["identify", "--data", p.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(out.is_empty());
    assert!(
        err.contains("column `t`") && err.contains("--time-scale 0.001"),
        "{err}"
    );
}

#[test]
fn ambiguous_missing_and_bad_columns_are_errors() {
    let rec = sample_record(50);
    let two_commands = lab_text(&rec, "", "t,u,cmd", ",", "\n", (1.0, 1.0), [0, 1, 2]);
    let e = RecordFormat::default()
        .parse(&two_commands, "two.csv")
        .unwrap_err()
        .to_string();
    assert!(e.contains("several columns") && e.contains("`cmd`"), "{e}");
    for (cols, needle) in [
        (
            vec![ColumnRef::Index(1), ColumnRef::Index(2)],
            "three columns",
        ),
        (
            vec![
                ColumnRef::Index(1),
                ColumnRef::Index(2),
                ColumnRef::Index(9),
            ],
            "has 3 columns",
        ),
        (
            vec![
                ColumnRef::Index(1),
                ColumnRef::Index(2),
                ColumnRef::Index(2),
            ],
            "same column",
        ),
        (
            vec![
                ColumnRef::parse("t"),
                ColumnRef::parse("u"),
                ColumnRef::parse("volts"),
            ],
            "no output (y) column",
        ),
    ] {
        let e = RecordFormat {
            columns: Some(cols),
            ..RecordFormat::default()
        }
        .parse(&two_commands, "two.csv")
        .unwrap_err();
        assert!(
            matches!(
                e,
                Error::Argument {
                    setting: Setting::RecordColumns,
                    ..
                }
            ) && e.to_string().contains(needle),
            "{e}"
        );
    }
    // a constant command: refused by identify as unusable (exit 3)
    let flat = scratch_file(
        "records_flat.csv",
        &(0..5000)
            .map(|k| format!("{},5,{}\n", k as f64 / 2e4, 2.0 + (k as f64 * 0.01).sin()))
            .fold("t,u,y\n".to_string(), |a, b| a + &b),
    );
    let (code, _, err) = run_cli(&["identify", "--data", flat.to_str().unwrap()]);
    assert_eq!(code, 3, "{err}");
    assert!(
        err.contains("command column is constant") && err.contains("Record instead"),
        "{err}"
    );
}
