#!/usr/bin/env bash
# soak_vcan.sh: the closed loop over vcan (vp-fw + vp-plant, lockstep) for a long simulated
# time, locked at 15 Hz, gamma 0. Prints the true gamma every simulated minute (drift: the last
# minutes against the first), the frame counters of both nodes (every frame one node sent
# accepted by the other, nothing rejected, no lockstep timeout) and the resident memory of both
# processes at the start and at the end.
#   tools/vcan-run -i vcan0 -t SECONDS -- tests/bench/soak_vcan.sh BIN_DIR [HOURS]
set -euo pipefail
case "${1:-}" in
  -h|--help)
    cat <<'TXT'
Usage: tools/vcan-run -i vcan0 -t SECONDS -- tests/bench/soak_vcan.sh BIN_DIR [HOURS]

The closed loop over vcan0 (vp-fw + vp-plant in lockstep, locked at 15 Hz, gamma 0)
for HOURS simulated hours (default 1): the true gamma every simulated minute
(EVERY ticks, default 60000), both nodes' frame counters and the resident memory of
both processes at the start and at the end. Runs inside tools/vcan-run.
Exit status: 0 done, 2 bad argument.
TXT
    exit 0 ;;
  -*|"") echo "soak_vcan.sh: unknown option or no BIN_DIR '${1:-}' (see --help)" >&2; exit 2 ;;
esac
BIN=$1 HOURS=${2:-1}
[ -x "$BIN/vp-fw" ] && [ -x "$BIN/vp-plant" ] || { echo "soak_vcan.sh: no vp-fw/vp-plant in '$BIN'" >&2; exit 2; }
[[ $HOURS =~ ^[0-9]+(\.[0-9]+)?$ ]] || { echo "soak_vcan.sh: HOURS '$HOURS' is not a number" >&2; exit 2; }
TICKS=$(awk -v h="$HOURS" 'BEGIN { printf "%d", h * 3600000 }')
W=$(mktemp -d /tmp/vp-soak-vcan.XXXXXX)
trap 'kill $FW $PL 2>/dev/null || true; rm -rf "$W"' EXIT
rss() { awk '/^VmRSS/ { print $2 }' "/proc/$1/status" 2>/dev/null || echo -1; }
"$BIN/vp-fw" -i vcan0 --autostart 15,0 --summary "$W/fw.json" -q 2>"$W/fw.err" & FW=$!
sleep 1
"$BIN/vp-plant" -i vcan0 -n "$TICKS" --csv "$W/truth.csv" --csv-every "${EVERY:-60000}" \
  --summary "$W/plant.json" -q 2>"$W/plant.err" & PL=$!
sleep 20
r0f=$(rss $FW) r0p=$(rss $PL)
t0=$(date +%s)
while kill -0 $PL 2>/dev/null; do
  r1f=$(rss $FW) r1p=$(rss $PL)
  sleep 5
done
wait $PL || true
kill -TERM $FW; wait $FW || true
echo "wall $(( $(date +%s) - t0 )) s after the first 20 s"
echo "memory (VmRSS kB): vp-fw $r0f -> $r1f, vp-plant $r0p -> $r1p"
echo "gamma_true_deg every ${EVERY:-60000} ticks (t_s, gamma):"
awk -F, 'NR > 1 { printf "  %8.0f %+9.4f\n", $1, $4 }' "$W/truth.csv"
awk -F, 'NR > 1 { g[++n] = $4 } END {
  k = int(n / 4); if (k < 1) exit
  for (i = 1; i <= k; i++) { a += g[i + 1]; b += g[n - k + i] }
  printf "gamma drift: mean of the last %d samples - mean of the first %d (after the first) = %+.5f deg\n", k, k, (b - a) / k }' "$W/truth.csv"
cat "$W/plant.json" "$W/fw.json"
