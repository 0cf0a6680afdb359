//! The numbers the documentation shows are the program's (docs/testing/README.md):
//!
//! - the README's headline table is byte for byte the table `reproduce` writes into
//!   `out/report.md` (a stale README fails here; `reproduce` takes seconds, the slow results
//!   being shipped in crates/nanoservo-paper/data/tuned/);
//! - every figure kept in docs/ (`*.png`) is the one `reproduce` writes;
//! - every value quoted as `params: field = value` or `stage: field = value` is that field's
//!   value in crates/nanoservo/data/default_parameters.toml or reference_stage.toml.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use crate::docs::{code_spans, documents, root, split_fences};
use crate::{run_cli, scratch_dir};

/// `reproduce --out DIR`, run once for this module: its output directory.
pub(crate) fn reproduced() -> &'static Path {
    static OUT: OnceLock<PathBuf> = OnceLock::new();
    OUT.get_or_init(|| {
        let dir = scratch_dir().join("docs-numbers-reproduce");
        let (code, _, err) = run_cli(&["reproduce", "--out", dir.to_str().unwrap()]);
        assert_eq!(code, 0, "nanoservo reproduce: {err}");
        dir
    })
}

/// The report `reproduce` wrote.
fn report() -> &'static str {
    static REPORT: OnceLock<String> = OnceLock::new();
    REPORT.get_or_init(|| std::fs::read_to_string(reproduced().join("report.md")).unwrap())
}

/// The lines of the first Markdown table after the heading `heading` (a whole line).
fn table_under(text: &str, heading: &str, what: &str) -> Vec<String> {
    let lines: Vec<&str> = text.lines().collect();
    let at = lines
        .iter()
        .position(|l| l.trim() == heading)
        .unwrap_or_else(|| panic!("{what} has no heading `{heading}`"));
    let rest = &lines[at + 1..];
    let start = rest
        .iter()
        .position(|l| l.starts_with('|'))
        .unwrap_or_else(|| panic!("{what}: no table under `{heading}`"));
    // the table must come before the next heading
    assert!(
        !rest[..start].iter().any(|l| l.starts_with('#')),
        "{what}: no table under `{heading}` before the next heading"
    );
    rest[start..]
        .iter()
        .take_while(|l| l.starts_with('|'))
        .map(|l| l.to_string())
        .collect()
}

/// The README's headline is the report's: the robust-tuned table with the ensemble columns,
/// header, separator and every row, byte for byte.
#[test]
fn the_readme_headline_table_is_the_report_s() {
    let heading = "## Headline: the fair comparison";
    let want = table_under(report(), heading, "out/report.md");
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let got = table_under(&readme, heading, "README.md");
    assert!(want.len() >= 3, "the report's headline table: {want:?}");
    assert_eq!(
        got,
        want,
        "README.md's headline table is not the one `reproduce` writes: copy it from \
         out/report.md (`cargo run --release -- reproduce`), section `{heading}`:\n{}",
        want.join("\n")
    );
}

/// Every figure kept in docs/ is byte for byte the one `reproduce` writes under the same name.
#[test]
fn the_figures_in_docs_are_the_ones_reproduce_writes() {
    let mut checked = 0;
    for entry in std::fs::read_dir(root().join("docs")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "png") {
            continue;
        }
        let name = path.file_name().unwrap();
        let written = reproduced().join(name);
        assert!(
            written.exists(),
            "docs/{}: `reproduce` writes no figure of that name",
            name.display()
        );
        assert!(
            std::fs::read(&path).unwrap() == std::fs::read(&written).unwrap(),
            "docs/{0} is not the figure `reproduce` writes: copy out/{0} over it",
            name.display()
        );
        checked += 1;
    }
    assert!(checked >= 1, "no figure in docs/");
}

/// The value at a dotted path (`a.b`, `a.b[0].c`) of a TOML document.
fn at<'a>(doc: &'a toml::Value, path: &str) -> Option<&'a toml::Value> {
    let mut v = doc;
    for part in path.split('.') {
        let (key, index) = match part.split_once('[') {
            Some((k, i)) => (k, Some(i.trim_end_matches(']').parse::<usize>().ok()?)),
            None => (part, None),
        };
        v = v.get(key)?;
        if let Some(i) = index {
            v = v.get(i)?;
        }
    }
    Some(v)
}

/// Two TOML values are the same value (an integer and a float of the same number are).
fn same(a: &toml::Value, b: &toml::Value) -> bool {
    use toml::Value::{Array, Float, Integer};
    match (a, b) {
        (Integer(x), Float(y)) | (Float(y), Integer(x)) => (*x as f64) == *y,
        (Array(x), Array(y)) => x.len() == y.len() && x.iter().zip(y).all(|(p, q)| same(p, q)),
        _ => a == b,
    }
}

/// Every `params: field = value` and `stage: field = value` span in README.md and docs/ is
/// the value of that field in the shipped file: a page cannot drift from the files.
#[test]
fn every_value_quoted_from_a_shipped_file_is_the_file_s() {
    let files = [
        ("params", "crates/nanoservo/data/default_parameters.toml"),
        ("stage", "crates/nanoservo/data/reference_stage.toml"),
    ];
    let parsed: Vec<(&str, &str, toml::Value)> = files
        .iter()
        .map(|(tag, file)| {
            let text = std::fs::read_to_string(root().join(file)).unwrap();
            (*tag, *file, toml::from_str(&text).unwrap())
        })
        .collect();
    let mut failures = Vec::new();
    let mut checked = 0;
    for (path, text) in documents() {
        let (_, prose) = split_fences(&text);
        for (line, span) in code_spans(&prose) {
            let Some((tag, rest)) = span.split_once(": ") else {
                continue;
            };
            let Some((_, file, doc)) = parsed.iter().find(|(t, _, _)| *t == tag) else {
                continue;
            };
            if rest.contains('<') {
                continue; // `params: <field> = <value>`, the convention itself
            }
            let Some((field, value)) = rest.split_once(" = ") else {
                failures.push(format!(
                    "{path}:{line}: `{span}`: expected `{tag}: field = value`"
                ));
                continue;
            };
            checked += 1;
            let quoted: toml::Table = match toml::from_str(&format!("v = {value}")) {
                Ok(t) => t,
                Err(e) => {
                    failures.push(format!(
                        "{path}:{line}: `{span}`: the value is not TOML: {e}"
                    ));
                    continue;
                }
            };
            match at(doc, field) {
                None => failures.push(format!("{path}:{line}: `{span}`: {file} has no `{field}`")),
                Some(v) if !same(v, &quoted["v"]) => failures.push(format!(
                    "{path}:{line}: `{span}`: {file} has `{field} = {v}`"
                )),
                Some(_) => {}
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(checked >= 10, "only {checked} quoted values found");
}

#[test]
fn toml_paths_and_values_compare_as_numbers() {
    let doc: toml::Value =
        toml::from_str("[a]\nb = 5000.0\nm = [{ f = 716.0 }, { f = 4500.0 }]\nx = [1.0, 2]")
            .unwrap();
    assert!(same(at(&doc, "a.b").unwrap(), &toml::Value::Integer(5000)));
    assert_eq!(at(&doc, "a.m[1].f"), Some(&toml::Value::Float(4500.0)));
    assert!(at(&doc, "a.c").is_none());
    let quoted: toml::Table = toml::from_str("v = [1, 2.0]").unwrap();
    assert!(same(at(&doc, "a.x").unwrap(), &quoted["v"]));
}
