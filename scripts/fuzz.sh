#!/usr/bin/env bash
# Runs each cargo fuzz target for a bounded time (default 60 s each) from the small seed
# corpora in fuzz/corpus/. A crash leaves its input in fuzz/artifacts/<target>/: add it to the
# matching property test (plugins/terrain/tests/fuzz_loaders.rs, plugins/statics/tests/
# fuzz_decoder.rs, runtime/vtt/tests/hostile_graphs.rs) as a regression case.
# Needs `cargo install cargo-fuzz`; RUSTC_BOOTSTRAP lets the stable toolchain take the
# sanitizer flags libFuzzer needs.
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
seconds="${1:-60}"
status=0
for target in graph_toml terrain_file statics_request; do
    mkdir -p "corpus/$target"
    # Run on a scratch copy so the committed seed corpora stay small.
    work="$(mktemp -d)"
    cp "corpus/$target/"* "$work/"
    echo "== $target, ${seconds} s"
    if RUSTC_BOOTSTRAP=1 cargo fuzz run "$target" "$work" -- -max_total_time="$seconds" \
        >"$work.log" 2>&1; then
        grep -E "Done [0-9]+ runs" "$work.log" || tail -n 2 "$work.log"
    else
        echo "== $target FAILED: see fuzz/artifacts/$target/"; tail -n 20 "$work.log"; status=1
    fi
    rm -rf "$work" "$work.log"
done
exit $status
