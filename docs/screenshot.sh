#!/usr/bin/env bash
# Makes docs/images/recording-sim.png: a headless playback of profiles/turn.toml, opened in the
# real Rerun viewer 0.36.3 under Xvfb with Mesa's software Vulkan, as `tests/viewer.rs` does.
# Needs what .ci/test-deps installs (xvfb, mesa-vulkan-drivers, pip install rerun-sdk==0.36.3).
set -euo pipefail
cd "$(dirname "$0")/.."
tmp=$(mktemp -d)
trap 'kill "$xvfb" 2>/dev/null || true; rm -rf "$tmp"' EXIT
cargo run --release --quiet -- play profiles/turn.toml --headless --record "$tmp/turn.rrd" >/dev/null
Xvfb :77 -screen 0 1600x1000x24 >/dev/null 2>&1 &
xvfb=$!
sleep 1
# The viewer 0.36.3 panics on its way out after a screenshot; the picture is written first.
DISPLAY=:77 rerun "$tmp/turn.rrd" --screenshot-to "$tmp/shot.png" --window-size 1600x1000 \
  --port 9877 >/dev/null 2>&1 || true
test -s "$tmp/shot.png"
python3 -c "
from PIL import Image
Image.open('$tmp/shot.png').resize((1600, 1000), Image.LANCZOS).save('docs/images/recording-sim.png', optimize=True)
"
echo "docs/images/recording-sim.png"
