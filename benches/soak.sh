#!/usr/bin/env bash
# The soak: what hours at the tank do to a run, measured.
#
#   benches/soak.sh [HEADLESS_S] [LIVE_S] [RESTART_EVERY_S]     (defaults: 7200 1800 300)
#
# 1. A headless run in real time at the tank (a profile looping on the emulator) for HEADLESS_S,
#    recording.
# 2. Beside it, the live interface in tmux on the simulator for LIVE_S, armed, recording and
#    streaming (--connect) to a Rerun receiver (`rerun --port P --save FILE`) that is killed with
#    SIGKILL and started again every RESTART_EVERY_S; at the end the terminal is closed under it
#    (tmux kill-server: SIGHUP).
#
# Every 10 minutes it prints each process's resident memory. At the end each recording must be
# complete (Rerun's own `rerun rrd verify`), compacted (`rerun rrd stats`: chunks per entity),
# with every tick present (robofish inspect: ticks = duration x 50 + 1). Needs the release
# build, tmux and the viewer (`.ci/test-deps`).
set -euo pipefail
cd "$(dirname "$0")/.."
HEADLESS_S=${1:-7200}
LIVE_S=${2:-1800}
RESTART_EVERY_S=${3:-300}
BIN=${ROBOFISH_BIN:-$PWD/target/release/robofish}
OUT=$(mktemp -d /tmp/robofish-soak.XXXXXX)
echo "soak in $OUT: headless ${HEADLESS_S} s, live ${LIVE_S} s, viewer restarted every ${RESTART_EVERY_S} s"

PORT_FILE=$OUT/board
"$BIN" emulate --path "$PORT_FILE" >"$OUT/emulate.out" 2>"$OUT/emulate.err" &
EMU=$!
while [ ! -e "$PORT_FILE" ]; do sleep 0.1; done

"$BIN" play profiles/turn.toml --on tank --port "$PORT_FILE" --headless --loop \
  --duration "$HEADLESS_S" --record "$OUT/headless.rrd" >"$OUT/headless.out" 2>"$OUT/headless.err" &
HEADLESS=$!

VIEWER_PORT=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
# The viewer in a session (and process group) of its own: `rerun` is Python's wrapper around the
# viewer's binary, and a kill must reach both.
start_viewer() {
  setsid rerun --port "$VIEWER_PORT" --save "$OUT/received-$1.rrd" >/dev/null 2>&1 &
  VIEWER=$!
}
kill_viewer() { kill "-$1" -- "-$VIEWER" 2>/dev/null || true; }
start_viewer 0
sleep 2
TMUX_SERVER=robofish-soak-$$
tmux -L "$TMUX_SERVER" -f /dev/null new-session -d -s soak -x 120 -y 40 \
  "exec $BIN sim --record $OUT/live.rrd --connect rerun+http://127.0.0.1:$VIEWER_PORT/proxy"
sleep 3
tmux -L "$TMUX_SERVER" send-keys -t soak a
sleep 1
tmux -L "$TMUX_SERVER" send-keys -t soak y
LIVE=$(tmux -L "$TMUX_SERVER" display-message -p -t soak '#{pane_pid}')

rss() { ps -o rss= -p "$1" 2>/dev/null | awk '{printf "%.1f MB", $1/1024}'; }
started=$(date +%s)
restarts=0
next_restart=$RESTART_EVERY_S
next_report=0
live_ended=0
while kill -0 "$HEADLESS" 2>/dev/null; do
  t=$(( $(date +%s) - started ))
  if [ "$t" -ge "$next_report" ]; then
    printf '%6d s  headless %s   live %s\n' "$t" "$(rss "$HEADLESS")" \
      "$( [ $live_ended = 0 ] && rss "$LIVE" || echo ended)"
    next_report=$(( next_report + 600 ))
  fi
  if [ $live_ended = 0 ] && [ "$t" -ge "$next_restart" ] && [ "$t" -lt "$LIVE_S" ]; then
    kill_viewer KILL
    sleep 5
    restarts=$(( restarts + 1 ))
    start_viewer "$restarts"
    next_restart=$(( next_restart + RESTART_EVERY_S ))
  fi
  if [ $live_ended = 0 ] && [ "$t" -ge "$LIVE_S" ]; then
    printf '%6d s  live session: closing its terminal (SIGHUP), memory %s\n' "$t" "$(rss "$LIVE")"
    tmux -L "$TMUX_SERVER" kill-server
    while kill -0 "$LIVE" 2>/dev/null; do sleep 0.5; done
    kill_viewer TERM
    live_ended=1
  fi
  sleep 5
done
wait "$HEADLESS"
kill "$EMU" 2>/dev/null || true
wait "$EMU" 2>/dev/null || true
echo "headless run: $(tail -1 "$OUT/headless.out")"
cat "$OUT/headless.err"

status=0
for f in headless live; do
  rrd=$OUT/$f.rrd
  echo "== $f.rrd: $(du -h "$rrd" | cut -f1)"
  rerun rrd verify "$rrd" 2>&1 | tail -1 || status=1
  rerun rrd stats "$rrd" 2>/dev/null | grep -E '^num_chunks =|^num_entity_paths =' || true
  "$BIN" inspect "$rrd" | sed -n '1,12p' | grep -E 'duration|dropped|CUT|CORRUPT|LEFTOVER' || true
  line=$("$BIN" inspect "$rrd" | grep -E 'duration .* ticks')
  if echo "$line" | grep -q ' 0 missing'; then
    echo "   every tick present: $line"
  else
    echo "   TICKS MISSING: $line"
    status=1
  fi
done
echo "viewer restarts: $restarts; the live stream's files: $(ls "$OUT"/received-*.rrd 2>/dev/null | wc -l)"
exit $status
