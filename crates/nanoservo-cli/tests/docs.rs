//! The documentation, executed (docs/testing/README.md states the conventions).
//!
//! - Every line of a fenced `sh` block in README.md and docs/**/*.md that invokes
//!   `nanoservo ...` or `cargo run --release -- ...` runs the built binary, in a scratch
//!   directory of its own per document, the lines in order (a file written by one is read by
//!   the next). Words are split as a shell splits simple words and quotes; an unquoted shell
//!   operator (pipe, redirection, glob, `$`, `;`, `&`) is refused: examples stay simple. Each
//!   line must exit 0 unless its comment says `# exits N`. `reproduce` (the main command,
//!   without flags) runs once for the test binary, as `reproduce --out <scratch>`. A path into the repository
//!   (`crates/...`, `examples/...`) is read from the repository, so an example reads as run
//!   from its root. Any other line of an `sh` block must start with one of
//!   [`NOT_RUN`] (cargo test, pip install, scripts/...): those are not run here.
//! - Every inline `nanoservo ...` span outside the fenced blocks names a subcommand that exists,
//!   and every `--flag` in it appears in that subcommand's `--help`.
//! - `sh` is the only shell tag: a block tagged `bash`, `console` or `shell` fails.
//! - Every relative link resolves (file and heading), every repository path named in code
//!   spans exists, docs/SUMMARY.md lists every page, and the README starts with the two
//!   commands and stays a page.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use crate::{run_cli, run_cli_in, scratch_dir};

/// Lines of an `sh` block that are shown, not run by this test (each needs a toolchain, a
/// network or minutes: CI runs what it needs of them).
const NOT_RUN: &[&str] = &[
    "cargo test ",
    "cargo build ",
    "cargo bench ",
    "cargo clippy ",
    "cargo fmt",
    "cargo install ",
    "cargo mutants ",
    "cargo run --release --example ",
    "cargo run --release -p ",
    "cargo +nightly ",
    "cd ",
    "cc ",
    "cbindgen ",
    "nice -n ",
    "pip install ",
    "python ",
    "python3 ",
    "rustup ",
    "RUSTFLAGS=",
    "NANOSERVO_",
    "mdbook ",
    "scripts/",
    ".ci/run",
];

/// Fence tags a document may use (`sh` the only shell one).
const TAGS: &[&str] = &["sh", "text", "toml", "json", "rust", "c", "python", "csv"];

/// A fenced `sh` example that takes longer than this fails: examples are cheap (seconds on a
/// quiet machine; the bound is wide because the tests share two cores with each other).
const LINE_BUDGET: Duration = Duration::from_secs(300);

pub(crate) fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

/// README.md, then every docs/**/*.md, as (path relative to the root, text).
pub(crate) fn documents() -> Vec<(String, String)> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let mut entries: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|e| e == "md") {
                out.push(p);
            }
        }
    }
    let root = root();
    let mut paths = vec![root.join("README.md")];
    walk(&root.join("docs"), &mut paths);
    paths
        .into_iter()
        .map(|p| {
            let rel = p
                .strip_prefix(&root)
                .unwrap()
                .to_string_lossy()
                .into_owned();
            (rel, std::fs::read_to_string(&p).unwrap())
        })
        .collect()
}

/// A fenced code block: its tag, the 1-based line of its first content line, its lines.
pub(crate) struct Block {
    tag: String,
    line: usize,
    lines: Vec<String>,
}

/// The fenced blocks of a document, and its text outside them (fenced lines blanked, so
/// line numbers stay).
pub(crate) fn split_fences(text: &str) -> (Vec<Block>, String) {
    let mut blocks = Vec::new();
    let mut prose = String::new();
    let mut open: Option<(String, usize, usize, Vec<String>)> = None;
    for (i, line) in text.lines().enumerate() {
        let trimmed = line.trim_start();
        let indent = line.len() - trimmed.len();
        match open.take() {
            None if trimmed.starts_with("```") => {
                open = Some((
                    trimmed.trim_start_matches('`').trim().to_string(),
                    i + 2,
                    indent,
                    Vec::new(),
                ));
                prose.push('\n');
            }
            None => {
                prose.push_str(line);
                prose.push('\n');
            }
            Some((tag, first, _, lines)) if trimmed == "```" => {
                blocks.push(Block {
                    tag,
                    line: first,
                    lines,
                });
                prose.push('\n');
            }
            Some((tag, first, ind, mut lines)) => {
                let cut = line.len().min(ind);
                let body = if line[..cut].trim().is_empty() {
                    &line[cut..]
                } else {
                    line
                };
                lines.push(body.to_string());
                open = Some((tag, first, ind, lines));
                prose.push('\n');
            }
        }
    }
    assert!(open.is_none(), "a fenced block is not closed");
    (blocks, prose)
}

/// The inline code spans of `prose` (which may wrap over lines), each with its line.
pub(crate) fn code_spans(prose: &str) -> Vec<(usize, String)> {
    let chars: Vec<char> = prose.chars().collect();
    let mut spans = Vec::new();
    let (mut i, mut line) = (0, 1);
    while i < chars.len() {
        if chars[i] == '\n' {
            line += 1;
            i += 1;
            continue;
        }
        if chars[i] != '`' {
            i += 1;
            continue;
        }
        let run = chars[i..].iter().take_while(|c| **c == '`').count();
        let start = i + run;
        // the closing run of exactly `run` backticks
        let mut j = start;
        let mut close = None;
        while j < chars.len() {
            if chars[j] == '`' {
                let r = chars[j..].iter().take_while(|c| **c == '`').count();
                if r == run {
                    close = Some(j);
                    break;
                }
                j += r;
            } else {
                j += 1;
            }
        }
        let Some(end) = close else {
            i = start;
            continue;
        };
        let text: String = chars[start..end].iter().collect();
        spans.push((line, text.replace('\n', " ").trim().to_string()));
        line += chars[start..end].iter().filter(|c| **c == '\n').count();
        i = end + run;
    }
    spans
}

/// A line split as a POSIX shell splits simple words: (words, comment). Quotes `'...'` and
/// `"..."` (with `\"` and `\\` inside double quotes); a word starting with `#` starts the
/// comment. Unquoted operators and globs are refused.
fn shell_words(line: &str) -> Result<(Vec<String>, Option<String>), String> {
    let mut words = Vec::new();
    let mut word: Option<String> = None;
    let mut chars = line.char_indices().peekable();
    while let Some((at, c)) = chars.next() {
        match c {
            c if c.is_whitespace() => {
                if let Some(w) = word.take() {
                    words.push(w);
                }
            }
            '#' if word.is_none() => return Ok((words, Some(line[at + 1..].trim().to_string()))),
            '\'' => {
                let w = word.get_or_insert_with(String::new);
                loop {
                    match chars.next() {
                        Some((_, '\'')) => break,
                        Some((_, c)) => w.push(c),
                        None => return Err("an unclosed '".into()),
                    }
                }
            }
            '"' => {
                let w = word.get_or_insert_with(String::new);
                loop {
                    match chars.next() {
                        Some((_, '"')) => break,
                        Some((_, '\\')) => match chars.next() {
                            Some((_, c @ ('"' | '\\'))) => w.push(c),
                            Some((_, c)) => {
                                w.push('\\');
                                w.push(c);
                            }
                            None => return Err("an unclosed \"".into()),
                        },
                        Some((_, '$' | '`')) => {
                            return Err("`$` or a backtick inside double quotes".into());
                        }
                        Some((_, c)) => w.push(c),
                        None => return Err("an unclosed \"".into()),
                    }
                }
            }
            '|' | '&' | ';' | '<' | '>' | '(' | ')' | '$' | '`' | '*' | '?' | '[' | ']' | '{'
            | '}' | '\\' | '~' => {
                return Err(format!(
                    "`{c}` unquoted: keep examples to plain words and quotes"
                ));
            }
            c => word.get_or_insert_with(String::new).push(c),
        }
    }
    if let Some(w) = word.take() {
        words.push(w);
    }
    Ok((words, None))
}

/// The arguments of a line that runs the binary: `nanoservo ARGS` or
/// `cargo run --release -- ARGS`.
fn binary_args(words: &[String]) -> Option<&[String]> {
    if words.first().is_some_and(|w| w == "nanoservo") {
        return Some(&words[1..]);
    }
    let run = ["cargo", "run", "--release", "--"];
    (words.len() >= run.len() && words.iter().zip(run).all(|(w, r)| w == r))
        .then(|| &words[run.len()..])
}

/// The exit status a line's comment asks for (`# exits 1`, `# exits 3: ...`), else 0.
fn expected_status(comment: Option<&str>) -> Result<i32, String> {
    let Some(c) = comment else { return Ok(0) };
    let Some(rest) = c.strip_prefix("exits ") else {
        return Ok(0);
    };
    let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
    digits
        .parse()
        .map_err(|_| format!("`# exits {rest}`: expected a status"))
}

/// One executable example line.
struct Example {
    line: usize,
    text: String,
    args: Vec<String>,
    status: i32,
}

/// A document's examples, in order, and the problems found in its `sh` blocks.
fn examples(text: &str) -> (Vec<Example>, Vec<String>) {
    let (blocks, _) = split_fences(text);
    let mut out = Vec::new();
    let mut problems = Vec::new();
    let root = root();
    for b in &blocks {
        if !TAGS.contains(&b.tag.as_str()) {
            problems.push(format!(
                "line {}: fence tag `{}`: use one of {TAGS:?} (`sh` for commands)",
                b.line - 1,
                b.tag
            ));
        }
        if b.tag != "sh" {
            continue;
        }
        for (k, raw) in b.lines.iter().enumerate() {
            let line = b.line + k;
            let trimmed = raw.trim();
            if trimmed.is_empty() || trimmed.starts_with('#') {
                continue;
            }
            let runs_binary =
                trimmed.starts_with("nanoservo ") || trimmed.starts_with("cargo run --release -- ");
            if !runs_binary {
                if !NOT_RUN.iter().any(|p| trimmed.starts_with(p)) {
                    problems.push(format!(
                        "line {line}: `{trimmed}` neither runs nanoservo nor starts with one of \
                         the prefixes shown but not run (NOT_RUN in tests/docs.rs)"
                    ));
                }
                continue;
            }
            let (words, comment) = match shell_words(trimmed) {
                Ok(w) => w,
                Err(e) => {
                    problems.push(format!("line {line}: `{trimmed}`: {e}"));
                    continue;
                }
            };
            let status = match expected_status(comment.as_deref()) {
                Ok(s) => s,
                Err(e) => {
                    problems.push(format!("line {line}: {e}"));
                    continue;
                }
            };
            let args: Vec<String> = binary_args(&words)
                .unwrap()
                .iter()
                .map(|a| {
                    // a path into the repository is read from it
                    let in_repo = ["crates/", "examples/", "include/", "docs/", "fuzz/"]
                        .iter()
                        .any(|p| a.starts_with(p));
                    if in_repo && root.join(a).exists() {
                        root.join(a).to_string_lossy().into_owned()
                    } else {
                        a.clone()
                    }
                })
                .collect();
            if args.iter().any(|a| a == "--retune") {
                problems.push(format!(
                    "line {line}: `--retune` takes minutes: show it inline, with its cost"
                ));
                continue;
            }
            out.push(Example {
                line,
                text: trimmed.to_string(),
                args,
                status,
            });
        }
    }
    (out, problems)
}

/// Runs every document's examples, each document in a scratch directory of its own (the
/// documents in parallel, their lines in order).
#[test]
fn every_fenced_command_runs_as_documented() {
    let docs = documents();
    let failures = Mutex::new(Vec::<String>::new());
    let ran = Mutex::new(BTreeMap::<String, usize>::new());
    std::thread::scope(|s| {
        for (path, text) in &docs {
            let (failures, ran) = (&failures, &ran);
            s.spawn(move || {
                let (examples, problems) = examples(text);
                let mut fail: Vec<String> =
                    problems.into_iter().map(|p| format!("{path}:{p}")).collect();
                let dir = scratch_dir().join("docs").join(path.replace(['/', '.'], "_"));
                let _ = std::fs::remove_dir_all(&dir);
                std::fs::create_dir_all(&dir).unwrap();
                for ex in &examples {
                    let args: Vec<&str> = ex.args.iter().map(String::as_str).collect();
                    let start = Instant::now();
                    let (code, out, err) = if args == ["reproduce"] {
                        // the main command runs once for the test binary (docs_numbers reads
                        // what it writes): `reproduce --out <scratch>`
                        crate::docs_numbers::reproduced();
                        (0, String::new(), String::new())
                    } else {
                        run_cli_in(&dir, &args)
                    };
                    let took = start.elapsed();
                    if code != ex.status {
                        fail.push(format!(
                            "{path}:{}: `{}` exited {code}, the document says {}\n--- stdout\n{}\n--- stderr\n{}",
                            ex.line,
                            ex.text,
                            ex.status,
                            tail(&out),
                            tail(&err)
                        ));
                    }
                    if took > LINE_BUDGET {
                        fail.push(format!(
                            "{path}:{}: `{}` took {took:.1?}: examples must be cheap (show it inline with its cost)",
                            ex.line, ex.text
                        ));
                    }
                }
                ran.lock().unwrap().insert(path.clone(), examples.len());
                failures.lock().unwrap().extend(fail);
            });
        }
    });
    let failures = failures.into_inner().unwrap();
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    let ran = ran.into_inner().unwrap();
    let total: usize = ran.values().sum();
    // an extraction that finds nothing (a renamed tag, a broken fence) must not pass
    assert!(total >= 20, "only {total} fenced commands found: {ran:?}");
    assert!(ran["README.md"] >= 2, "{ran:?}");
}

fn tail(s: &str) -> String {
    let lines: Vec<&str> = s.lines().collect();
    lines[lines.len().saturating_sub(15)..].join("\n")
}

/// `nanoservo <path...> --help`, cached.
fn help(path: &[String], cache: &mut BTreeMap<Vec<String>, String>) -> String {
    cache
        .entry(path.to_vec())
        .or_insert_with(|| {
            let mut args: Vec<&str> = path.iter().map(String::as_str).collect();
            args.push("--help");
            let (code, out, err) = run_cli(&args);
            assert_eq!(code, 0, "nanoservo {}: {err}", args.join(" "));
            out
        })
        .clone()
}

/// The subcommands a help text lists under `Commands:`.
fn subcommands(help: &str) -> BTreeSet<String> {
    help.lines()
        .skip_while(|l| l.trim() != "Commands:")
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .filter(|w| w != "help")
        .collect()
}

/// The `--flags` named in a span.
fn flags(span: &str) -> Vec<String> {
    let b = span.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i + 2 < b.len() {
        let starts = b[i] == b'-'
            && b[i + 1] == b'-'
            && b[i + 2].is_ascii_alphanumeric()
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'-'));
        if starts {
            let end = (i + 2..b.len())
                .find(|&k| !(b[k].is_ascii_alphanumeric() || b[k] == b'-'))
                .unwrap_or(b.len());
            out.push(span[i..end].to_string());
            i = end;
        } else {
            i += 1;
        }
    }
    out
}

fn help_has_flag(help: &str, flag: &str) -> bool {
    help.match_indices(flag).any(|(at, _)| {
        let next = help[at + flag.len()..].chars().next();
        let prev = help[..at].chars().next_back();
        !next.is_some_and(|c| c.is_ascii_alphanumeric() || c == '-')
            && !prev.is_some_and(|c| c.is_ascii_alphanumeric() || c == '-')
    })
}

/// Every inline `nanoservo ...` (or `cargo run --release -- ...`) span names a subcommand
/// that exists and only flags that its `--help` lists.
#[test]
fn every_inline_command_names_a_subcommand_and_its_flags() {
    let mut cache = BTreeMap::new();
    let mut failures = Vec::new();
    let mut checked = 0;
    for (path, text) in documents() {
        let (_, prose) = split_fences(&text);
        for (line, span) in code_spans(&prose) {
            let rest = if let Some(r) = span.strip_prefix("nanoservo ") {
                r
            } else if let Some(r) = span.strip_prefix("cargo run --release -- ") {
                r
            } else {
                continue;
            };
            checked += 1;
            let words: Vec<String> = rest.split_whitespace().map(str::to_string).collect();
            let mut cmd: Vec<String> = Vec::new();
            // `nanoservo <command> --help`, `nanoservo ...`
            let placeholder = words
                .first()
                .is_some_and(|w| w.starts_with('<') || w.starts_with("..."));
            for w in &words {
                if subcommands(&help(&cmd, &mut cache)).contains(w) {
                    cmd.push(w.clone());
                } else {
                    break;
                }
            }
            if cmd.is_empty() && !placeholder && !words.first().is_some_and(|w| w.starts_with("--"))
            {
                failures.push(format!(
                    "{path}:{line}: `{span}`: `{}` is not a subcommand",
                    words.first().map_or("", String::as_str)
                ));
                continue;
            }
            // `experiment chirp|hysteresis`: a flag of either subcommand
            let mut helps = vec![help(&cmd, &mut cache)];
            if let Some(alts) = words.get(cmd.len()).filter(|w| w.contains('|')) {
                let subs = subcommands(&helps[0]);
                for a in alts.split('|') {
                    if subs.contains(a) {
                        let mut p = cmd.clone();
                        p.push(a.to_string());
                        helps.push(help(&p, &mut cache));
                    }
                }
            }
            for f in flags(rest) {
                if f == "--help" {
                    continue;
                }
                if !helps.iter().any(|h| help_has_flag(h, &f)) {
                    failures.push(format!(
                        "{path}:{line}: `{span}`: `{f}` is not in `nanoservo {} --help`",
                        cmd.join(" ")
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(checked >= 20, "only {checked} inline commands found");
}

/// GitHub's anchor of a heading.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            _ => None,
        })
        .collect()
}

fn anchors(text: &str) -> BTreeSet<String> {
    let (_, prose) = split_fences(text);
    prose
        .lines()
        .filter(|l| l.starts_with('#'))
        .map(|l| slug(l.trim_start_matches('#').replace('`', "").as_str()))
        .collect()
}

/// The targets of the Markdown links `[text](target)` and images of a document's prose.
fn links(prose: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (n, line) in prose.lines().enumerate() {
        let mut rest = line;
        while let Some(at) = rest.find("](") {
            let after = &rest[at + 2..];
            let Some(end) = after.find(')') else { break };
            out.push((n + 1, after[..end].to_string()));
            rest = &after[end..];
        }
    }
    out
}

/// Every relative link of README.md and docs/ resolves: the file exists, and a `#heading`
/// is a heading of it.
#[test]
fn every_relative_link_resolves() {
    let root = root();
    let mut failures = Vec::new();
    for (path, text) in documents() {
        let (_, prose) = split_fences(&text);
        let dir = root.join(&path).parent().unwrap().to_path_buf();
        for (line, target) in links(&prose) {
            if target.starts_with("http://") || target.starts_with("https://") {
                continue;
            }
            let (file, anchor) = match target.split_once('#') {
                Some((f, a)) => (f, Some(a)),
                None => (target.as_str(), None),
            };
            let resolved = if file.is_empty() {
                root.join(&path)
            } else {
                dir.join(file)
            };
            if !resolved.exists() {
                failures.push(format!("{path}:{line}: `{target}` does not exist"));
                continue;
            }
            if let Some(a) = anchor {
                let t = std::fs::read_to_string(&resolved).unwrap_or_default();
                if !anchors(&t).contains(a) {
                    failures.push(format!("{path}:{line}: `{target}`: no heading `#{a}`"));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Every repository path named in a code span (`crates/...`, `scripts/...`, ...) exists:
/// the documentation names no file that has moved.
#[test]
fn every_path_named_in_the_docs_exists() {
    let root = root();
    let prefixes = [
        "crates/",
        "examples/",
        "scripts/",
        "include/",
        "fuzz/",
        "docs/",
        ".ci/",
        ".cargo/",
    ];
    let mut failures = Vec::new();
    for (path, text) in documents() {
        let (blocks, prose) = split_fences(&text);
        let mut candidates: Vec<(usize, String)> = code_spans(&prose);
        for b in &blocks {
            for (k, l) in b.lines.iter().enumerate() {
                for w in l.split_whitespace() {
                    candidates.push((b.line + k, w.to_string()));
                }
            }
        }
        for (line, span) in candidates {
            for word in span.split_whitespace() {
                let word = word.trim_matches(|c: char| "\"'(),;".contains(c));
                let word = word.strip_prefix("./").unwrap_or(word);
                if !prefixes.iter().any(|p| word.starts_with(p)) {
                    continue;
                }
                // up to a glob, a brace list, a placeholder (`<name>`, `...`) or a `:line:col`
                let cut = word
                    .find(['*', '{', '<', ':', '[', '|'])
                    .into_iter()
                    .chain(word.find("..."))
                    .min()
                    .unwrap_or(word.len());
                let p = &word[..cut];
                let p = if cut < word.len() {
                    &p[..p.rfind('/').map_or(0, |i| i + 1)]
                } else {
                    p
                };
                if !p.is_empty() && !root.join(p).exists() {
                    failures.push(format!("{path}:{line}: `{word}` does not exist"));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// docs/SUMMARY.md (the book's table of contents) lists every page under docs/, and every
/// page it lists exists.
#[test]
fn the_summary_lists_every_page() {
    let root = root();
    let summary = std::fs::read_to_string(root.join("docs/SUMMARY.md")).unwrap();
    let listed: BTreeSet<String> = links(&summary)
        .into_iter()
        .map(|(_, t)| t.split('#').next().unwrap().to_string())
        .collect();
    let pages: BTreeSet<String> = documents()
        .into_iter()
        .filter_map(|(p, _)| p.strip_prefix("docs/").map(str::to_string))
        .filter(|p| p != "SUMMARY.md")
        .collect();
    let missing: Vec<_> = pages.difference(&listed).collect();
    assert!(missing.is_empty(), "docs/SUMMARY.md misses {missing:?}");
    let absent: Vec<_> = listed.difference(&pages).collect();
    assert!(
        absent.is_empty(),
        "docs/SUMMARY.md lists {absent:?}, which do not exist"
    );
}

/// The README opens with the two commands a newcomer runs, the second exactly the first
/// thing `.ci/run` runs, and stays a page.
#[test]
fn the_readme_starts_with_the_two_commands_and_is_a_page() {
    let root = root();
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let (blocks, _) = split_fences(&readme);
    let first = &blocks[0];
    assert_eq!(first.tag, "sh");
    let command = |l: &str| l.split(" #").next().unwrap().trim().to_string();
    assert_eq!(command(&first.lines[0]), "cargo run --release -- reproduce");
    assert_eq!(command(&first.lines[1]), "cargo test --release --workspace");
    let before: Vec<&str> = readme.lines().take(first.line - 2).collect();
    assert!(
        before
            .iter()
            .all(|l| l.trim().is_empty() || l.starts_with("# ")),
        "only the title comes before the two commands: {before:?}"
    );
    let ci = std::fs::read_to_string(root.join(".ci/run")).unwrap();
    let first_ci = ci
        .lines()
        .map(str::trim)
        .find(|l| l.starts_with("cargo "))
        .unwrap();
    assert_eq!(first_ci, command(&first.lines[1]), ".ci/run runs first");
    let n = readme.lines().count();
    assert!(
        n <= 250,
        "README.md has {n} lines: at most 250, the rest in docs/"
    );
}

/// The shell splitting the examples rely on.
#[test]
fn lines_split_as_a_shell_splits_simple_words() {
    let (w, c) =
        shell_words(r#"nanoservo track --controller pid 'a b' "c \"d\"" # exits 1"#).unwrap();
    assert_eq!(
        w,
        [
            "nanoservo",
            "track",
            "--controller",
            "pid",
            "a b",
            "c \"d\""
        ]
    );
    assert_eq!(c.as_deref(), Some("exits 1"));
    assert_eq!(expected_status(c.as_deref()), Ok(1));
    assert_eq!(expected_status(Some("exits 3: diverged")), Ok(3));
    assert_eq!(expected_status(Some("the tuned set")), Ok(0));
    assert!(shell_words("nanoservo table1 | head -1").is_err());
    assert!(shell_words("nanoservo track > x").is_err());
    assert!(shell_words("nanoservo a#b").unwrap().1.is_none());
    let spans = code_spans("a `nanoservo track\n--freq 50` and ``x ` y`` `z`");
    assert_eq!(
        spans,
        [
            (1, "nanoservo track --freq 50".to_string()),
            (2, "x ` y".to_string()),
            (2, "z".to_string())
        ]
    );
    assert_eq!(
        flags("tune [--robust N] --freq HZ|--x-y"),
        ["--robust", "--freq", "--x-y"]
    );
    assert_eq!(
        slug("The command line's `--json` (1/2)"),
        "the-command-lines---json-12"
    );
}
