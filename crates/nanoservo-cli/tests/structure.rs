//! The structure checks, run on the sources themselves: no function over 80 lines without a
//! stated reason, no flag name in the library, no import cycle between the library's modules,
//! and a curated public surface (under 400 public items). Each checker is tested on both
//! sides of its threshold on small made-up sources first.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Longest a function may be (lines from its `fn` to its closing brace).
const MAX_FN_LINES: usize = 80;

/// Most public items the library may have (see [`public_items`] for what counts).
const MAX_PUBLIC_ITEMS: usize = 400;

/// The workspace root.
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Every `.rs` file under `dir`, sorted.
fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() && p.file_name().is_some_and(|n| n != "target") {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// `line` without its string and char literals' contents and without a `//` comment.
fn code_of(line: &str) -> String {
    let mut out = String::new();
    let mut chars = line.chars().peekable();
    let mut in_str = false;
    while let Some(c) = chars.next() {
        if in_str {
            match c {
                '\\' => {
                    chars.next();
                }
                '"' => {
                    in_str = false;
                    out.push('"');
                }
                _ => {}
            }
            continue;
        }
        match c {
            '"' => {
                in_str = true;
                out.push('"');
            }
            '\'' if chars.clone().nth(1) == Some('\'') => {
                // a char literal 'x'
                chars.next();
                chars.next();
                out.push_str("''");
            }
            '/' if chars.peek() == Some(&'/') => break,
            _ => out.push(c),
        }
    }
    out
}

/// The name of the function a line declares, if it does (`pub(crate) const fn name(`).
fn fn_name(line: &str) -> Option<&str> {
    let mut words = line.split_whitespace().peekable();
    while let Some(w) = words.next() {
        match w {
            "pub" | "const" | "async" | "unsafe" | "extern" | "\"C\"" => continue,
            _ if w.starts_with("pub(") => continue,
            "fn" => {
                let name = words.next()?;
                let end = name.find(|c: char| !(c.is_alphanumeric() || c == '_'))?;
                return Some(&name[..end]);
            }
            _ => return None,
        }
    }
    None
}

/// Functions of `text` longer than `max` lines without a `// long: ` reason on one of the four
/// lines above them: `(first line, lines, name)`.
fn long_functions(text: &str, max: usize) -> Vec<(usize, usize, String)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let Some(name) = fn_name(lines[i]) else {
            i += 1;
            continue;
        };
        let (mut depth, mut opened, mut j) = (0i64, false, i);
        while j < lines.len() {
            let code = code_of(lines[j]);
            if !opened && depth == 0 && code.trim_end().ends_with(';') {
                break; // a declaration without a body
            }
            for c in code.chars() {
                match c {
                    '{' => {
                        depth += 1;
                        opened = true;
                    }
                    '}' => depth -= 1,
                    _ => {}
                }
            }
            if opened && depth == 0 {
                break;
            }
            j += 1;
        }
        if opened {
            let n = j - i + 1;
            let reason = lines[i.saturating_sub(4)..i]
                .iter()
                .any(|l| l.trim_start().starts_with("// long: "));
            if n > max && !reason {
                out.push((i + 1, n, name.to_string()));
            }
            i = j + 1;
        } else {
            i += 1;
        }
    }
    out
}

#[test]
fn the_function_checker_counts_lines_and_reads_reasons() {
    let body = |n: usize| format!("fn f() {{\n{}}}\n", "    x();\n".repeat(n - 2));
    assert!(long_functions(&body(80), 80).is_empty());
    assert_eq!(long_functions(&body(81), 80), [(1, 81, "f".to_string())]);
    let reasoned = format!("// long: one numerical kernel\n{}", body(81));
    assert!(long_functions(&reasoned, 80).is_empty());
    // braces inside strings and comments do not count; declarations have no body
    let tricky = "pub(crate) fn g(x: u8) -> u8 {\n    let s = \"}}}\"; // }\n    x\n}\n\
                  fn h();\n";
    assert!(
        long_functions(tricky, 2)
            .iter()
            .any(|f| f.2 == "g" && f.1 == 4)
    );
    assert!(long_functions(tricky, 2).iter().all(|f| f.2 != "h"));
}

/// No function of the workspace's sources (`crates/*/src`, the examples) is longer than
/// [`MAX_FN_LINES`] without a comment above it starting `// long: ` that says why.
#[test]
fn no_function_over_80_lines_without_a_stated_reason() {
    let mut long = Vec::new();
    let crates = std::fs::read_dir(root().join("crates")).unwrap();
    let mut dirs: Vec<PathBuf> = crates.flatten().map(|e| e.path().join("src")).collect();
    dirs.push(root().join("examples"));
    for dir in dirs {
        for f in rust_files(&dir) {
            let text = std::fs::read_to_string(&f).unwrap();
            for (line, n, name) in long_functions(&text, MAX_FN_LINES) {
                long.push(format!("{}:{line} {name}: {n} lines", f.display()));
            }
        }
    }
    assert!(
        long.is_empty(),
        "functions over {MAX_FN_LINES} lines without a `// long: ` reason:\n{}",
        long.join("\n")
    );
}

/// `--word` in a string literal of `line` (a flag name), outside comments.
fn flag_in(line: &str) -> Option<String> {
    let t = line.trim_start();
    if t.starts_with("//") {
        return None;
    }
    // the literals of the line, with the comment cut off
    let mut literals = Vec::new();
    let (mut in_str, mut cur, mut prev) = (false, String::new(), ' ');
    for c in line.chars() {
        if !in_str && c == '/' && prev == '/' {
            break;
        }
        if c == '"' && prev != '\\' {
            if in_str {
                literals.push(std::mem::take(&mut cur));
            }
            in_str = !in_str;
        } else if in_str {
            cur.push(c);
        }
        prev = c;
    }
    literals.into_iter().find_map(|s| {
        let i = s.find("--")?;
        let rest = &s[i + 2..];
        rest.starts_with(|c: char| c.is_ascii_lowercase()).then(|| {
            format!(
                "--{}",
                rest.split(|c: char| !(c.is_ascii_alphanumeric() || c == '-'))
                    .next()
                    .unwrap_or("")
            )
        })
    })
}

#[test]
fn the_flag_checker_finds_flags_in_literals_only() {
    assert_eq!(
        flag_in(r#"reason: "use --freq 50".into(),"#),
        Some("--freq".into())
    );
    assert_eq!(flag_in("// see --freq"), None);
    assert_eq!(flag_in(r#"let x = a--b; // "--freq""#), None);
    assert_eq!(flag_in(r#""a -- b""#), None);
}

/// The library (and the core) never name a command-line flag: its errors name settings in
/// words ([`nanoservo::Setting`]), and the CLI maps them to its flags.
#[test]
fn the_library_names_no_flag() {
    let mut found = Vec::new();
    for krate in ["nanoservo", "nanoservo-core"] {
        for f in rust_files(&root().join("crates").join(krate).join("src")) {
            let text = std::fs::read_to_string(&f).unwrap();
            for (i, line) in text.lines().enumerate() {
                if let Some(flag) = flag_in(line) {
                    found.push(format!("{}:{}: {flag}", f.display(), i + 1));
                }
            }
        }
    }
    assert!(
        found.is_empty(),
        "flag names in the library:\n{}",
        found.join("\n")
    );
}

/// The library's modules (the top-level ones of `src/`) and the modules each uses
/// (`crate::name` anywhere in its files' code).
fn module_graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let files = rust_files(src);
    let module_of = |f: &Path| -> Option<String> {
        let rel = f.strip_prefix(src).ok()?;
        let first = rel.components().next()?.as_os_str().to_str()?;
        let name = first.trim_end_matches(".rs");
        (name != "lib").then(|| name.to_string())
    };
    let names: BTreeSet<String> = files.iter().filter_map(|f| module_of(f)).collect();
    for f in &files {
        let Some(m) = module_of(f) else { continue };
        let text = std::fs::read_to_string(f).unwrap();
        let uses = graph.entry(m.clone()).or_default();
        for line in text.lines() {
            let code = code_of(line);
            for (i, _) in code.match_indices("crate::") {
                let rest = &code[i + 7..];
                let dep: String = rest
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                if dep != m && names.contains(&dep) {
                    uses.insert(dep);
                }
            }
            // `use crate::{a, b::c}`
            if let Some(group) = code.trim_start().strip_prefix("use crate::{") {
                for part in group.split([',', '}']) {
                    let dep = part.trim().split("::").next().unwrap_or("").to_string();
                    if dep != m && names.contains(&dep) {
                        uses.insert(dep);
                    }
                }
            }
        }
    }
    graph
}

/// A cycle of `graph`, if it has one.
fn cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        g: &BTreeMap<String, BTreeSet<String>>,
        n: &str,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(at) = path.iter().position(|p| p == n) {
            let mut c = path[at..].to_vec();
            c.push(n.to_string());
            return Some(c);
        }
        if done.contains(n) {
            return None;
        }
        path.push(n.to_string());
        for d in g.get(n).into_iter().flatten() {
            if let Some(c) = visit(g, d, path, done) {
                return Some(c);
            }
        }
        path.pop();
        done.insert(n.to_string());
        None
    }
    let mut done = BTreeSet::new();
    graph
        .keys()
        .find_map(|n| visit(graph, n, &mut Vec::new(), &mut done))
}

#[test]
fn the_cycle_checker_finds_a_cycle_and_only_one() {
    let g = |edges: &[(&str, &str)]| {
        let mut m: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for (a, b) in edges {
            m.entry(a.to_string()).or_default().insert(b.to_string());
            m.entry(b.to_string()).or_default();
        }
        m
    };
    assert_eq!(cycle(&g(&[("a", "b"), ("b", "c"), ("a", "c")])), None);
    let c = cycle(&g(&[("a", "b"), ("b", "c"), ("c", "a")])).unwrap();
    assert_eq!(c.first(), c.last());
    assert_eq!(c.len(), 4);
}

/// No import cycle between the library's (and the paper crate's) modules: its layers run one
/// way.
#[test]
fn no_import_cycle_between_modules() {
    for krate in ["nanoservo", "nanoservo-paper", "nanoservo-core"] {
        let g = module_graph(&root().join("crates").join(krate).join("src"));
        assert!(g.len() > 3, "{krate}: {g:?}");
        assert_eq!(cycle(&g), None, "{krate}: an import cycle: {g:?}");
    }
}

/// Public items of a crate reachable from outside: `pub` fns (methods included), structs,
/// enums, traits, consts, statics and type aliases in the modules that `pub mod` chains reach
/// from `lib.rs`, plus the items of private modules that a `pub use` names; tests excluded.
/// An approximation from the text (a `pub` method of a private type in a public module is
/// counted), so it errs high.
fn public_items(src: &Path) -> Vec<String> {
    let mut files: Vec<(PathBuf, bool)> = Vec::new();
    let mut stack = vec![(src.join("lib.rs"), true)];
    while let Some((f, public)) = stack.pop() {
        let text = std::fs::read_to_string(&f).unwrap();
        let dir = if f.ends_with("lib.rs") || f.ends_with("mod.rs") {
            f.parent().unwrap().to_path_buf()
        } else {
            f.with_extension("")
        };
        for line in text.lines() {
            let t = line.trim_start();
            let (is_pub, rest) = match t.strip_prefix("pub mod ") {
                Some(r) => (true, r),
                None => match t.split_once("mod ") {
                    Some((vis, r)) if vis.is_empty() || vis.starts_with("pub(") => (false, r),
                    _ => continue,
                },
            };
            let Some(name) = rest.strip_suffix(';') else {
                continue;
            };
            if name == "tests" {
                continue;
            }
            for cand in [
                dir.join(format!("{name}.rs")),
                dir.join(name).join("mod.rs"),
            ] {
                if cand.exists() {
                    stack.push((cand, public && is_pub));
                }
            }
        }
        files.push((f, public));
    }
    let mut reexported = BTreeSet::new();
    for (f, _) in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for part in text.split("pub use ").skip(1) {
            let stmt = part.split(';').next().unwrap_or("");
            for w in stmt.split(|c: char| !(c.is_alphanumeric() || c == '_')) {
                reexported.insert(w.to_string());
            }
        }
    }
    let kinds = ["fn", "struct", "enum", "trait", "const", "static", "type"];
    let mut items = Vec::new();
    for (f, public) in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for line in text.lines() {
            if line.trim_start().starts_with("#[cfg(test)]") {
                break;
            }
            let Some(rest) = line.trim_start().strip_prefix("pub ") else {
                continue;
            };
            let mut words = rest.split_whitespace();
            let mut kind = words.next().unwrap_or("");
            while matches!(kind, "const" | "unsafe" | "async")
                && words
                    .clone()
                    .next()
                    .is_some_and(|w| kinds.contains(&w) || w == "unsafe")
            {
                kind = words.next().unwrap_or("");
            }
            if !kinds.contains(&kind) {
                continue;
            }
            let name: String = words
                .next()
                .unwrap_or("")
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            if *public || reexported.contains(&name) {
                items.push(format!("{}: {kind} {name}", f.display()));
            }
        }
    }
    items
}

#[test]
fn the_surface_counter_follows_pub_mod_and_pub_use() {
    let dir = crate::scratch_dir().join("surface");
    std::fs::create_dir_all(dir.join("inner")).unwrap();
    let write = |p: &str, t: &str| std::fs::write(dir.join(p), t).unwrap();
    write(
        "lib.rs",
        "pub mod open;\nmod inner;\npub use inner::Shown;\n",
    );
    write(
        "open.rs",
        "pub fn a() {}\npub(crate) fn b() {}\npub struct C;\nfn d() {}\n",
    );
    write("inner/mod.rs", "pub struct Shown;\npub struct Hidden;\n");
    let items = public_items(&dir);
    let names: Vec<&str> = items
        .iter()
        .map(|i| i.rsplit(' ').next().unwrap())
        .collect();
    assert_eq!(names.len(), 3, "{items:?}");
    for n in ["a", "C", "Shown"] {
        assert!(names.contains(&n), "{n}: {items:?}");
    }
}

/// The library's public surface is curated: under [`MAX_PUBLIC_ITEMS`] items reachable from
/// outside (see [`public_items`]).
#[test]
fn the_library_has_fewer_than_400_public_items() {
    let items = public_items(&root().join("crates/nanoservo/src"));
    if std::env::var_os("NANOSERVO_SURFACE_REPORT").is_some() {
        eprintln!("{}", items.join("\n"));
    }
    assert!(
        items.len() < MAX_PUBLIC_ITEMS,
        "{} public items (limit {MAX_PUBLIC_ITEMS}); NANOSERVO_SURFACE_REPORT=1 lists them",
        items.len()
    );
}

/// The names of `items` ([`public_items`]) declared at the top of their file (`pub` in column
/// 0: types, free functions, constants; methods are their types').
fn top_level_names(src: &Path, items: &[String]) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for it in items {
        let (file, decl) = it.split_once(": ").unwrap();
        let name = decl.split_whitespace().nth(1).unwrap_or("");
        let text = std::fs::read_to_string(src.join(file).as_path())
            .or_else(|_| std::fs::read_to_string(file))
            .unwrap();
        let top = text.lines().any(|l| {
            l.starts_with("pub ")
                && l.split(|c: char| !(c.is_alphanumeric() || c == '_'))
                    .any(|w| w == name)
        });
        if top && !file.contains("fuzz_checks") {
            out.insert(name.to_string());
        }
    }
    out
}

/// The library's `lib.rs` documentation lists every public item (the curated surface is
/// written down, and a new public item must be added there on purpose).
#[test]
fn the_library_docs_list_every_public_item() {
    let src = root().join("crates/nanoservo/src");
    let items = public_items(&src);
    let names = top_level_names(&src, &items);
    assert!(names.len() > 100, "{}", names.len());
    let lib = std::fs::read_to_string(src.join("lib.rs")).unwrap();
    let docs: String = lib
        .lines()
        .filter(|l| l.starts_with("//!"))
        .collect::<Vec<_>>()
        .join("\n");
    let missing: Vec<&String> = names
        .iter()
        .filter(|n| !docs.contains(&format!("`{n}`")))
        .collect();
    assert!(
        missing.is_empty(),
        "public items not listed in crates/nanoservo/src/lib.rs: {missing:?}"
    );
}
