#!/usr/bin/env bash
# The long reliability runs (tests/tests/soak.rs, ignored in the default suite): SIGKILL of
# each node kind 20 times, a killed statics server restarted 20 times, 100 launches back to
# back and 4 at once. Prints the figures docs/reliability.md reports.
# `scripts/reliability.sh N` runs the kill and restart soaks beside N busy-loop processes.
set -euo pipefail
cd "$(dirname "$0")/.."
VTT_SOAK_LOAD="${1:-0}" cargo test --release --workspace --test soak -- --ignored --nocapture --test-threads 1 2>&1 \
    | grep -E "^(kill|statics killed|100 launches|restart soak)|^test |test result"
