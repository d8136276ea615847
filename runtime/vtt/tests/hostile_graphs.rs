//! Hostile graph files and `--set` overrides: whatever the bytes, loading and checking returns
//! a located error or a graph, never a panic.

use std::path::Path;

use proptest::prelude::*;
use vtt::graph::Graph;

const GOOD: &str = "[terrain]\ngenerator = \"flat\"\n\n[[node]]\nid = \"terrain\"\nplugin = \"terrain-slope\"\nparams = { keep_band_fraction = 0.3 }\n";

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, .. ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,400}") {
        let _ = Graph::parse(Path::new("g.toml"), text, &[]);
    }

    #[test]
    fn mutated_good_graphs_never_panic(cut in 0usize..GOOD.len(), insert in "[\\[\\]=\"{}.,a-z0-9 \\n]{0,12}") {
        let mut text = GOOD.to_string();
        let at = (0..=cut).rev().find(|&i| text.is_char_boundary(i)).unwrap_or(0);
        text.insert_str(at, &insert);
        if let Ok(g) = Graph::parse(Path::new("g.toml"), text, &[]) {
            // Locating any field of a parsed graph never panics either.
            let _ = g.error(&[vtt::graph::Step::Key("node".into()), vtt::graph::Step::Index(7)], "x");
        }
    }

    #[test]
    fn arbitrary_overrides_never_panic(key in "[a-z_.]{0,30}", value in "\\PC{0,30}") {
        let set = vec![format!("{key}={value}")];
        let _ = Graph::parse(Path::new("g.toml"), GOOD.to_string(), &set);
        let _ = Graph::parse(Path::new("g.toml"), GOOD.to_string(), std::slice::from_ref(&key));
    }
}
