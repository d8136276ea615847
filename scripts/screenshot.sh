#!/usr/bin/env bash
# Reproduces docs/viz.png: a real run of graphs/holes.toml, its recording opened in the native
# Rerun viewer under a virtual X display (software rendering), one screenshot.
# Needs: apt-get install xvfb mesa-vulkan-drivers; pip install rerun-sdk==0.36.3.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-docs/viz.png}"
cargo build --release --workspace --bins
./target/release/vtt launch graphs/holes.toml --out out/screenshot --quiet
python3 scripts/blueprint.py out/screenshot/vtt.rbl >/dev/null
rm -f out/screenshot/raw.png
# The viewer writes the picture, then exits non-zero on its way out (Rerun 0.36 with
# --screenshot-to); the picture is what counts.
timeout 180 xvfb-run -a -s "-screen 0 1600x1000x24" \
    rerun out/screenshot/recording.rrd out/screenshot/vtt.rbl \
    --window-size 1600x1000 --screenshot-to out/screenshot/raw.png \
    >out/screenshot/viewer.log 2>&1 || true
test -s out/screenshot/raw.png || { echo "no screenshot; see out/screenshot/viewer.log" >&2; exit 1; }
mkdir -p "$(dirname "$out")"
python3 -c "
from PIL import Image
import sys
Image.open(sys.argv[1]).resize((1600, 1000), Image.LANCZOS).save(sys.argv[2], optimize=True)
" out/screenshot/raw.png "$out"
echo "$out"
