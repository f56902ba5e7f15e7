#!/usr/bin/env bash
# robofish against an independent NumPy implementation of the same model (fish_model.py), in
# the same run on the same machine:
#
# * the speed U of the defaults at the same step (10 ms, the batch step): they must agree;
# * the whole `robofish sim --headless --duration 600 --no-record` process (median of 5) against
#   the NumPy model's seconds per simulated second (measured on 40 s), and robofish's factor
#   over real time.
#
#   benches/reference/compare.sh          (needs the release build and python3 with numpy)
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN=${ROBOFISH_BIN:-target/release/robofish}
python3 -c 'import numpy' 2>/dev/null || python3 -m pip install -q numpy

numpy_json=$(python3 benches/reference/fish_model.py --duration 40 --dt 0.01 --json)
rust_u=$("$BIN" sim --headless --no-record --duration 40 --dt 0.01 --servo lag --json |
  python3 -c 'import json,sys; print(json.load(sys.stdin)["swim"]["speed_m_s"])')

times=()
for _ in 1 2 3 4 5; do
  start=$(date +%s.%N)
  "$BIN" sim --headless --duration 600 --no-record >/dev/null
  end=$(date +%s.%N)
  times+=("$(python3 -c "print($end - $start)")")
done

python3 - "$numpy_json" "$rust_u" "${times[@]}" <<'EOF'
import json, statistics, sys
numpy = json.loads(sys.argv[1])
rust_u = float(sys.argv[2])
times = sorted(float(t) for t in sys.argv[3:])
median = statistics.median(times)
numpy_per_s = numpy["wall_s"] / numpy["simulated_s"]
rust_per_s = median / 600.0
print(f"U at dt 10 ms: robofish {rust_u:.7f} m/s, NumPy {numpy['speed_m_s']:.7f} m/s "
      f"(relative difference {abs(rust_u - numpy['speed_m_s']) / numpy['speed_m_s']:.1e})")
print(f"robofish sim --headless --duration 600: median {median:.3f} s of 5 "
      f"({min(times):.3f} to {max(times):.3f}), {600.0 / median:.0f} times real time")
print(f"NumPy model: {numpy_per_s:.3f} s per simulated second "
      f"({numpy['simulated_s']:.0f} s in {numpy['wall_s']:.1f} s), {1 / numpy_per_s:.2f} times real time")
print(f"robofish / NumPy: {numpy_per_s / rust_per_s:.0f} times faster")
EOF
