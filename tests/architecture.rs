//! The shape of `src/` that issue 19 asks for, read off the source text: no import cycle among
//! its files, no file over [`MAX_FILE_LINES`] lines, no function over [`MAX_FN_LINES`] lines
//! (test modules left out).
//!
//! An edge runs from a file to each file whose module it names: `use` trees and inline paths
//! that start with `crate::`, `super::` or `self::` (the binary's `tethermc::` paths cross to the
//! library, which never names the binary, so they cannot close a cycle). What `src/` breaks today
//! is listed in [`KNOWN`], a list that may only shrink: a new violation fails, and so does a
//! listed one that is gone, so that the list says exactly what is left to do.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const MAX_FILE_LINES: usize = 700;
const MAX_FN_LINES: usize = 80;

/// The violations `src/` still has, as [`violations`] words them.
const KNOWN: &[&str] = &[];

/// One source file: its path under `src/`, its crate (`lib` or `bin`) and module path.
struct Source {
    rel: String,
    krate: &'static str,
    module: Vec<String>,
    /// The text with comments, strings and characters blanked (newlines kept) and its test
    /// module cut.
    code: String,
    lines: usize,
}

fn sources() -> Vec<Source> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    walk(&src, &mut files);
    files.sort();
    files
        .into_iter()
        .map(|path| {
            let rel = path
                .strip_prefix(&src)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            let text = std::fs::read_to_string(&path).unwrap();
            let mut module: Vec<String> = rel
                .trim_end_matches(".rs")
                .split('/')
                .map(String::from)
                .collect();
            if matches!(
                module.last().map(String::as_str),
                Some("mod" | "lib" | "main")
            ) {
                module.pop();
            }
            let krate = if rel == "main.rs" || rel.starts_with("cli/") {
                "bin"
            } else {
                "lib"
            };
            Source {
                lines: text.lines().count(),
                code: cut_tests(&blank(&text)),
                rel,
                krate,
                module,
            }
        })
        .collect()
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            walk(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// `text` with comments, string and character literals replaced by spaces, newlines kept.
fn blank(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = b.to_vec();
    let mut i = 0;
    let clear = |out: &mut Vec<u8>, from: usize, to: usize| {
        for c in &mut out[from..to.min(b.len())] {
            if *c != b'\n' {
                *c = b' ';
            }
        }
    };
    while i < b.len() {
        let start = i;
        if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i..].starts_with(b"/*") {
            i = text[i..].find("*/").map_or(b.len(), |e| i + e + 2);
        } else if b[i] == b'r'
            && matches!(b.get(i + 1), Some(b'"' | b'#'))
            && (i == 0 || !ident(b[i - 1]))
        {
            let hashes = b[i + 1..].iter().take_while(|&&c| c == b'#').count();
            let close = format!("\"{}", "#".repeat(hashes));
            let body = i + 2 + hashes;
            i = text[body..]
                .find(&close)
                .map_or(b.len(), |e| body + e + close.len());
        } else if b[i] == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
        } else if b[i] == b'\'' && (b.get(i + 2) == Some(&b'\'') || b.get(i + 1) == Some(&b'\\')) {
            i += 2;
            while i < b.len() && b[i] != b'\'' {
                i += 1;
            }
            i += 1;
        } else {
            i += 1;
            continue;
        }
        clear(&mut out, start, i);
    }
    String::from_utf8_lossy(&out).into_owned()
}

fn ident(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

/// `code` without its `#[cfg(test)]` items (blanked, lines kept): test modules may use what
/// they test from anywhere.
fn cut_tests(code: &str) -> String {
    let mut out = code.to_string();
    let mut from = 0;
    while let Some(at) = out[from..].find("#[cfg(test)]").map(|a| from + a) {
        let open = out[at..].find('{').map(|o| at + o);
        let semi = out[at..].find(';').map(|o| at + o);
        // An item without a body (`#[cfg(test)] use ...;`) ends at its semicolon.
        let end = match (open, semi) {
            (_, Some(semi)) if open.is_none_or(|open| semi < open) => semi + 1,
            (Some(open), _) => matching(&out, open).map_or(out.len(), |e| e + 1),
            _ => break,
        };
        let blank: String = out[at..end]
            .chars()
            .map(|c| if c == '\n' { '\n' } else { ' ' })
            .collect();
        out.replace_range(at..end, &blank);
        from = end;
    }
    out
}

/// The index of the `}` that closes the `{` at `open`.
fn matching(code: &str, open: usize) -> Option<usize> {
    let mut depth = 0usize;
    for (i, c) in code[open..].char_indices() {
        match c {
            '{' => depth += 1,
            '}' => {
                depth -= 1;
                if depth == 0 {
                    return Some(open + i);
                }
            }
            _ => {}
        }
    }
    None
}

/// The tokens of `code`: identifiers, `::` and single punctuation characters.
fn tokens(code: &str) -> Vec<&str> {
    let b = code.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if ident(b[i]) {
            let start = i;
            while i < b.len() && ident(b[i]) {
                i += 1;
            }
            out.push(&code[start..i]);
        } else if b[i..].starts_with(b"::") {
            out.push("::");
            i += 2;
        } else {
            if !b[i].is_ascii_whitespace() {
                out.push(&code[i..i + 1]);
            }
            i += 1;
        }
    }
    out
}

/// Every path that `tokens` names from `crate`, `super` or `self`: the expanded `use` trees and
/// the paths written inline.
fn paths(tokens: &[&str]) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < tokens.len() {
        if tokens[i] == "use" {
            i = use_tree(tokens, i + 1, &[], &mut out);
        } else if matches!(tokens[i], "crate" | "super" | "self")
            && tokens.get(i + 1) == Some(&"::")
        {
            let mut path = vec![tokens[i].to_string()];
            i += 1;
            while tokens.get(i) == Some(&"::")
                && tokens.get(i + 1).is_some_and(|t| ident(t.as_bytes()[0]))
            {
                path.push(tokens[i + 1].to_string());
                i += 2;
            }
            out.push(path);
        } else {
            i += 1;
        }
    }
    out.retain(|p| matches!(p[0].as_str(), "crate" | "super" | "self"));
    out
}

/// Expands the `use` tree at `i` under `prefix` into `out`; returns the index after it.
fn use_tree(tokens: &[&str], mut i: usize, prefix: &[String], out: &mut Vec<Vec<String>>) -> usize {
    let mut path = prefix.to_vec();
    while i < tokens.len() {
        match tokens[i] {
            "::" => i += 1,
            "{" => {
                i += 1;
                while i < tokens.len() && tokens[i] != "}" {
                    i = use_tree(tokens, i, &path, out);
                    if tokens.get(i) == Some(&",") {
                        i += 1;
                    }
                }
                return i + 1;
            }
            "as" => i += 2,
            "," | "}" | ";" => {
                out.push(path);
                return i;
            }
            t => {
                path.push(t.to_string());
                i += 1;
            }
        }
    }
    i
}

/// The file edges of `src/`: from each file to the files whose modules it names.
fn edges(sources: &[Source]) -> BTreeMap<String, BTreeSet<String>> {
    let modules: BTreeMap<(&str, Vec<String>), &str> = sources
        .iter()
        .map(|s| ((s.krate, s.module.clone()), s.rel.as_str()))
        .collect();
    let mut edges = BTreeMap::new();
    for s in sources {
        let named: &mut BTreeSet<String> = edges.entry(s.rel.clone()).or_default();
        for path in paths(&tokens(&s.code)) {
            let mut at = s.module.clone();
            let mut rest = path.as_slice();
            while let Some((first, tail)) = rest.split_first() {
                match first.as_str() {
                    "crate" => at.clear(),
                    "super" => {
                        at.pop();
                    }
                    "self" => {}
                    _ => break,
                }
                rest = tail;
            }
            at.extend(rest.iter().cloned());
            while !at.is_empty() && !modules.contains_key(&(s.krate, at.clone())) {
                at.pop();
            }
            if let Some(file) = modules.get(&(s.krate, at)) {
                if *file != s.rel {
                    named.insert(file.to_string());
                }
            }
        }
    }
    edges
}

/// The strongly connected components of more than one file (Tarjan's algorithm).
fn cycles(edges: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    struct State<'a> {
        edges: &'a BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on_stack: BTreeSet<&'a str>,
        found: Vec<Vec<String>>,
    }
    fn visit<'a>(st: &mut State<'a>, v: &'a str) {
        let n = st.index.len();
        st.index.insert(v, n);
        st.low.insert(v, n);
        st.stack.push(v);
        st.on_stack.insert(v);
        for w in st.edges.get(v).into_iter().flatten() {
            let w = w.as_str();
            if !st.index.contains_key(w) {
                visit(st, w);
                let lw = st.low[w];
                st.low.entry(v).and_modify(|l| *l = (*l).min(lw));
            } else if st.on_stack.contains(w) {
                let iw = st.index[w];
                st.low.entry(v).and_modify(|l| *l = (*l).min(iw));
            }
        }
        if st.low[v] == st.index[v] {
            let mut component = Vec::new();
            while let Some(w) = st.stack.pop() {
                st.on_stack.remove(w);
                component.push(w.to_string());
                if w == v {
                    break;
                }
            }
            if component.len() > 1 {
                component.sort();
                st.found.push(component);
            }
        }
    }
    let mut st = State {
        edges,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on_stack: BTreeSet::new(),
        found: Vec::new(),
    };
    for v in edges.keys() {
        if !st.index.contains_key(v.as_str()) {
            visit(&mut st, v);
        }
    }
    st.found.sort();
    st.found
}

/// The functions of `s` longer than [`MAX_FN_LINES`], as `(name, lines)`.
fn long_functions(s: &Source) -> Vec<(String, usize)> {
    let code = &s.code;
    let mut found = Vec::new();
    let mut search = 0;
    while let Some(at) = code[search..].find("fn ").map(|a| search + a) {
        search = at + 3;
        if at > 0 && ident(code.as_bytes()[at - 1]) {
            continue;
        }
        let name: String = code[at + 3..]
            .chars()
            .take_while(|&c| ident(c as u8))
            .collect();
        let (Some(open), semi) = (code[at..].find('{'), code[at..].find(';')) else {
            continue;
        };
        if name.is_empty() || semi.is_some_and(|semi| semi < open) {
            continue;
        }
        let Some(close) = matching(code, at + open) else {
            continue;
        };
        let lines = code[at..=close].lines().count();
        if lines > MAX_FN_LINES {
            found.push((name, lines));
        }
    }
    found
}

/// What `src/` breaks, one line each.
fn violations() -> BTreeSet<String> {
    let sources = sources();
    let mut found = BTreeSet::new();
    for cycle in cycles(&edges(&sources)) {
        found.insert(format!("cycle: {}", cycle.join(" ")));
    }
    for s in &sources {
        if s.lines > MAX_FILE_LINES {
            found.insert(format!("long file: {}", s.rel));
        }
        for (name, _) in long_functions(s) {
            found.insert(format!("long fn: {}::{name}", s.rel));
        }
    }
    found
}

#[test]
fn src_has_no_new_cycle_long_file_or_long_function() {
    let found = violations();
    let known: BTreeSet<String> = KNOWN.iter().map(|k| k.to_string()).collect();
    let new: Vec<&String> = found.difference(&known).collect();
    let gone: Vec<&String> = known.difference(&found).collect();
    assert!(new.is_empty(), "new violations:\n{}", lines(&new));
    assert!(
        gone.is_empty(),
        "fixed, so take them off KNOWN:\n{}",
        lines(&gone)
    );
}

fn lines(items: &[&String]) -> String {
    items.iter().map(|s| format!("    \"{s}\",\n")).collect()
}

#[test]
fn the_checks_see_what_they_check() {
    // A cycle, a long function and a short one, in files the checks read as they read src/.
    let make = |rel: &str, krate: &'static str, module: &[&str], text: &str| Source {
        rel: rel.into(),
        krate,
        module: module.iter().map(|m| m.to_string()).collect(),
        code: cut_tests(&blank(text)),
        lines: text.lines().count(),
    };
    let body = "    let x = 1;\n".repeat(MAX_FN_LINES);
    let a = make(
        "a.rs",
        "lib",
        &["a"],
        &format!("use super::b::{{B, c::C}};\n// use crate::z;\nfn long() {{\n{body}}}\nfn short() {{}}\n#[cfg(test)]\nmod tests {{ use crate::c; }}\n#[cfg(test)]\nuse crate::c::X;\nfn after() {{}}\n#[cfg(test)]\nmod more {{ use crate::c; }}\n"),
    );
    let b = make(
        "b.rs",
        "lib",
        &["b"],
        "pub struct B;\nfn f() { let s = \"crate::a\"; crate::a::long(); }\n",
    );
    let c = make("c.rs", "lib", &["c"], "");
    let e = edges(&[a, b, c]);
    assert_eq!(e["a.rs"], BTreeSet::from(["b.rs".to_string()]), "{e:?}");
    assert_eq!(e["b.rs"], BTreeSet::from(["a.rs".to_string()]), "{e:?}");
    assert!(e["c.rs"].is_empty());
    assert_eq!(
        cycles(&e),
        vec![vec!["a.rs".to_string(), "b.rs".to_string()]]
    );
    let a = make(
        "a.rs",
        "lib",
        &["a"],
        &format!("fn long() {{\n{body}}}\nfn short() {{}}\ntrait T {{ fn decl(); }}\n"),
    );
    assert_eq!(
        long_functions(&a),
        vec![("long".to_string(), MAX_FN_LINES + 2)]
    );
}
