#!/usr/bin/env bash
# vp-tune throughput: RUNS closed-loop runs of 5 s simulated (start at 15 Hz, a 90 deg gamma
# step at 3 s; plant node + controller core in process, lockstep) on every core; prints runs/s,
# simulated s per wall s per core, and the load average beside them (a shared machine's figure
# means little without it). Issue 15's goal: 10 000 runs in < 60 s on a quiet 2-core machine.
set -euo pipefail
case "${1:-}" in
  -h|--help)
    cat <<'TXT'
Usage: tests/bench/bench_tune.sh [BUILD_DIR [RUNS]]

RUNS (default 10000) closed-loop vp-tune runs of 5 s simulated each on every core
this process may use; prints runs/s, simulated seconds per wall second per core and
the load average before and after. BUILD_DIR defaults to build/release.
Exit status: 0 ok, 1 vp-tune failed, 2 bad argument.
TXT
    exit 0 ;;
  -*) echo "bench_tune.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
esac
B=${1:-build/release}; RUNS=${2:-10000}
[ -x "$B/bin/vp-tune" ] || { echo "bench_tune.sh: no vp-tune in '$B/bin' (a build directory?)" >&2; exit 2; }
[[ $RUNS =~ ^[1-9][0-9]*$ ]] && [ "$RUNS" -le 100000 ] || { echo "bench_tune.sh: RUNS '$RUNS' is not a count 1..100000" >&2; exit 2; }
W=$(mktemp -d /tmp/vp-bench-tune.XXXXXX); trap 'rm -rf "$W"' EXIT
cat >"$W/bench.ini" <<INI
[run]
duration = 5
seeds = 1:$RUNS
[command]
start = 0, 15, 0
gamma = 3, 90
INI
load0=$(cut -d' ' -f1-3 /proc/loadavg)
"$B/bin/vp-tune" -o "$W/b.csv" -s "$W/b.json" "$W/bench.ini" 2>"$W/err" || { cat "$W/err" >&2; exit 1; }
load1=$(cut -d' ' -f1-3 /proc/loadavg)
grep -v '^\[' "$W/err" | tr '\r' '\n' | grep '^vp-tune: [0-9]* runs' || { cat "$W/err" >&2; exit 1; }
ok=$(grep -c ',ok,' "$W/b.csv" || true)
locked=$(awk -F, 'NR > 1 && $5 == "ok" && $6 < 5 { n++ } END { print n + 0 }' "$W/b.csv")
echo "bench_tune: $ok of $RUNS runs ok, $locked locked; cores $(nproc); load average before $load0, after $load1"
