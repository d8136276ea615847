//! Graph text and `--set` overrides: the first line of the input is split on `;` into
//! overrides, the rest is the graph file. Parsing must never panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let (first, rest) = text.split_once('\n').unwrap_or(("", text));
    let overrides: Vec<String> = first
        .split(';')
        .filter(|s| !s.is_empty())
        .map(String::from)
        .collect();
    // Parsing only: `check` would start every plugin to read its descriptor.
    let _ = vtt::graph::Graph::parse(
        std::path::Path::new("fuzz.toml"),
        rest.to_string(),
        &overrides,
    );
});
