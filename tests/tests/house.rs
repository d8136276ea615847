//! The house rules a newcomer relies on, checked on the tree itself: every relative link of
//! the README and `docs/` resolves, no function in the product's code is longer than a
//! screen, the model libraries need no transport and no plugin crate depends on another.

use std::path::{Path, PathBuf};

/// The repository root (this crate is `tests/`).
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .into()
}

/// Files under `dir` (recursively, `target/` left out) whose name ends with `ext`.
fn files(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return out;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() && p.file_name().is_some_and(|n| n != "target") {
            out.extend(files(&p, ext));
        } else if p.to_string_lossy().ends_with(ext) {
            out.push(p);
        }
    }
    out.sort();
    out
}

/// The targets of the markdown links `[text](target)` in `text`.
fn link_targets(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find("](") {
        rest = &rest[i + 2..];
        if let Some(end) = rest.find(')') {
            out.push(rest[..end].trim().to_string());
            rest = &rest[end..];
        }
    }
    out
}

#[test]
fn every_relative_link_in_the_readme_and_docs_resolves() {
    let root = root();
    let mut pages = vec![root.join("README.md")];
    pages.extend(files(&root.join("docs"), ".md"));
    assert!(pages.len() > 5, "docs/ has its pages: {pages:?}");
    let mut broken = Vec::new();
    let mut checked = 0;
    for page in &pages {
        let text = std::fs::read_to_string(page).unwrap();
        for target in link_targets(&text) {
            let path = target.split('#').next().unwrap_or_default();
            if path.is_empty() || path.contains("://") || path.starts_with("mailto:") {
                continue;
            }
            checked += 1;
            let resolved = page.parent().unwrap().join(path);
            if !resolved.exists() {
                broken.push(format!("{}: {target}", page.display()));
            }
        }
    }
    assert!(checked > 20, "only {checked} relative links found");
    assert!(
        broken.is_empty(),
        "links that resolve to nothing:\n{}",
        broken.join("\n")
    );
}

#[test]
fn the_front_page_fits_in_two_hundred_lines() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let lines = readme.lines().count();
    assert!(lines <= 200, "README.md has {lines} lines");
}

/// Longest a function may be, lines from its signature to its closing brace.
const MAX_FUNCTION_LINES: usize = 80;

/// (first line, lines, name) of each function in Rust source `text` longer than `max`.
fn long_functions(text: &str, max: usize) -> Vec<(usize, usize, String)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let Some(name) = fn_name(line) else { continue };
        let (mut depth, mut opened) = (0i32, false);
        for (j, l) in lines[i..].iter().enumerate() {
            let code = strip_literals(l);
            if !opened && code.trim_end().ends_with(';') {
                break;
            }
            for c in code.chars() {
                match c {
                    '{' => (depth, opened) = (depth + 1, true),
                    '}' => depth -= 1,
                    _ => {}
                }
            }
            if opened && depth == 0 {
                if j + 1 > max {
                    out.push((i + 1, j + 1, name.clone()));
                }
                break;
            }
        }
    }
    out
}

/// The name of the function `line` declares, if it declares one.
fn fn_name(line: &str) -> Option<String> {
    let words: Vec<&str> = line.split_whitespace().collect();
    let k = words.iter().position(|w| *w == "fn")?;
    let lead = ["pub", "const", "async", "unsafe", "extern", "\"C\""];
    let is_lead = |w: &&str| lead.contains(w) || w.starts_with("pub(");
    if !words[..k].iter().all(is_lead) {
        return None;
    }
    let name = words.get(k + 1)?;
    Some(name.split(['(', '<']).next().unwrap_or(name).to_string())
}

/// `line` without its comment and with string and char literals emptied.
fn strip_literals(line: &str) -> String {
    let mut out = String::new();
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '/' if chars.peek() == Some(&'/') => break,
            '"' => {
                while let Some(d) = chars.next() {
                    match d {
                        '\\' => {
                            chars.next();
                        }
                        '"' => break,
                        _ => {}
                    }
                }
            }
            '\'' => {
                // A char literal ('{', '\n'); a lifetime ('a) has no closing quote nearby.
                let ahead: String = chars.clone().take(3).collect();
                if let Some(end) = ahead.find('\'') {
                    for _ in 0..=end {
                        chars.next();
                    }
                }
            }
            _ => out.push(c),
        }
    }
    out
}

#[test]
fn the_length_check_finds_a_long_function_and_passes_a_short_one() {
    let body = |n: usize| (0..n).map(|_| "    x += 1; // }\n").collect::<String>();
    let long = format!("pub fn long() {{\n{}}}\n", body(80));
    let short = format!(
        "fn short<'a>(s: &'a str) {{\n    let c = '{{';\n{}}}\n",
        body(70)
    );
    assert_eq!(long_functions(&long, 80), vec![(1, 82, "long".to_string())]);
    assert!(long_functions(&short, 80).is_empty());
}

#[test]
fn no_function_in_the_product_is_longer_than_a_screen() {
    let root = root();
    let mut long = Vec::new();
    for dir in ["schemas", "runtime", "model", "plugins", "tools"] {
        for file in files(&root.join(dir), ".rs") {
            let text = std::fs::read_to_string(&file).unwrap();
            for (line, n, name) in long_functions(&text, MAX_FUNCTION_LINES) {
                let file = file.strip_prefix(&root).unwrap().display();
                long.push(format!("{file}:{line}: fn {name}, {n} lines"));
            }
        }
    }
    assert!(
        long.is_empty(),
        "longer than {MAX_FUNCTION_LINES} lines:\n{}",
        long.join("\n")
    );
}

/// The crates `manifest` depends on (normal dependencies, by name).
fn dependencies(manifest: &Path) -> Vec<String> {
    let doc: toml::Table = std::fs::read_to_string(manifest).unwrap().parse().unwrap();
    let deps = doc.get("dependencies").and_then(|d| d.as_table());
    deps.map(|d| d.keys().cloned().collect())
        .unwrap_or_default()
}

#[test]
fn model_libraries_need_no_transport_and_plugins_depend_on_no_plugin() {
    let root = root();
    let plugin_crates: Vec<String> = files(&root.join("plugins"), "Cargo.toml")
        .iter()
        .map(|m| {
            let doc: toml::Table = std::fs::read_to_string(m).unwrap().parse().unwrap();
            doc["package"]["name"].as_str().unwrap().to_string()
        })
        .collect();
    assert!(plugin_crates.contains(&"vtt-planner".to_string()));
    for manifest in files(&root.join("model"), "Cargo.toml") {
        let deps = dependencies(&manifest);
        assert!(!deps.is_empty(), "{}", manifest.display());
        for d in &deps {
            let transport = d == "vtt-node" || d == "iceoryx2";
            assert!(!transport, "{} depends on {d}", manifest.display());
            assert!(
                !plugin_crates.contains(d),
                "{} depends on {d}",
                manifest.display()
            );
        }
    }
    for manifest in files(&root.join("plugins"), "Cargo.toml") {
        for d in dependencies(&manifest) {
            assert!(
                !plugin_crates.contains(&d),
                "{} depends on {d}",
                manifest.display()
            );
        }
    }
    for manifest in files(&root.join("runtime"), "Cargo.toml") {
        for d in dependencies(&manifest) {
            assert!(
                !plugin_crates.contains(&d),
                "{} depends on {d}",
                manifest.display()
            );
        }
    }
}
