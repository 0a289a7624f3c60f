#!/usr/bin/env bash
# run.sh: the libFuzzer harnesses of tests/fuzz (clang, ASan+UBSan, preset "fuzz").
# See tests/fuzz/README.md and `run.sh --help`.
set -euo pipefail
readonly PROG=fuzz/run.sh

usage() {
  cat <<'EOT'
Usage: tests/fuzz/run.sh [-t SECONDS] [-j JOBS] [--merge] [--nice] [-o DIR] [NAME...]

Builds the fuzz harnesses (cmake preset "fuzz": clang, libFuzzer, ASan+UBSan; build/fuzz) and
runs each one for SECONDS (default 25), JOBS of them at a time, starting from its corpus in
tests/fuzz/corpus/NAME. New inputs go to a scratch corpus (DIR/NAME, default a temporary
directory), so the repository is not touched unless --merge is given.
Names: proto canlog fw_core fw_params replay plant_params (default: all that are built).

  -t SECONDS   time per harness (libFuzzer -max_total_time)
  -j JOBS      harnesses run side by side (default: the number of cores, nproc); each is one
               libFuzzer process, so the whole run takes about SECONDS x harnesses / JOBS
  --merge      afterwards, merge the new inputs that add coverage into tests/fuzz/corpus/NAME
               (libFuzzer -merge=1: the corpus stays small)
  --nice       run the fuzzers with nice -n 19 (long runs on a shared machine)
  -o DIR       keep the scratch corpora, logs and crash files in DIR
  -h, --help   this text

Output: one line per harness: executions, exec/s, coverage (edges "cov" and features "ft" as
libFuzzer counts them), corpus entries/bytes at the end; a crash or broken invariant stops that
harness, prints the reproducer path and makes the exit status 1.
Long runs: tests/fuzz/run.sh --nice -t 600 -o out/fuzz   (10 minutes per harness)
EOT
}

secs=25 jobs=$(nproc 2>/dev/null || echo 1) merge=0 nice_cmd=() out=""
names=()
while [ $# -gt 0 ]; do
  case "$1" in
    -t) [[ "${2:-}" =~ ^[1-9][0-9]*$ ]] || { echo "$PROG: -t needs a positive number of seconds" >&2; exit 2; }
        secs=$2; shift 2 ;;
    -j) [[ "${2:-}" =~ ^[1-9][0-9]*$ ]] || { echo "$PROG: -j needs a positive number of jobs" >&2; exit 2; }
        jobs=$2; shift 2 ;;
    --merge) merge=1; shift ;;
    --nice) nice_cmd=(nice -n 19); shift ;;
    -o) [ -n "${2:-}" ] || { echo "$PROG: -o needs a directory" >&2; exit 2; }
        out=$2; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    -*) echo "$PROG: unknown option '$1' (see --help)" >&2; exit 2 ;;
    *) names+=("$1"); shift ;;
  esac
done

cd "$(dirname "$0")/../.."
root=$PWD
command -v clang >/dev/null || { echo "$PROG: clang not found (Debian packages clang, libclang-rt-14-dev; tools/install-deps)" >&2; exit 2; }
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz >/dev/null
bin=$root/build/fuzz/fuzz
if [ ${#names[@]} -eq 0 ]; then
  for h in proto canlog fw_core fw_params replay plant_params; do
    [ -x "$bin/fuzz_$h" ] && names+=("$h")
  done
fi
if [ -z "$out" ]; then
  out=$(mktemp -d)
  trap 'rm -rf "$out"' EXIT
fi
mkdir -p "$out"
# fuzz_one NAME: one harness for SECONDS, its output in DIR/NAME.log, its status in DIR/NAME.rc
fuzz_one() {
  local h=$1 hrc=0
  mkdir -p "$out/$h" "$out/$h.crash"
  # the fuzzer's working directory holds its crash-* files; -close_fd_mask=1: quiet harness stdout
  (cd "$out/$h.crash" && "${nice_cmd[@]}" "$bin/fuzz_$h" -max_total_time="$secs" -print_final_stats=1 \
     -close_fd_mask=1 -max_len=4096 -timeout=30 -rss_limit_mb=1024 \
     "$out/$h" "$root/tests/fuzz/corpus/$h") >"$out/$h.log" 2>&1 || hrc=$?
  echo "$hrc" >"$out/$h.rc"
}
for h in "${names[@]}"; do
  [ -x "$bin/fuzz_$h" ] || { echo "$PROG: no harness fuzz_$h (see --help)" >&2; exit 2; }
done
running=0
for h in "${names[@]}"; do
  if [ "$running" -ge "$jobs" ]; then
    wait -n || true
    running=$((running - 1))
  fi
  fuzz_one "$h" &
  running=$((running + 1))
done
wait
rc=0
printf '%-13s %10s %8s %6s %7s %14s %s\n' harness execs exec/s cov ft corpus result
for h in "${names[@]}"; do
  log=$out/$h.log
  hrc=$(cat "$out/$h.rc" 2>/dev/null || echo 1)
  done_line=$(grep -E '^#[0-9]+[[:space:]]+DONE' "$log" | tail -1 || true)
  execs=$(grep -Eo 'stat::number_of_executed_units: [0-9]+' "$log" | awk '{print $2}' | tail -1 || true)
  eps=$(sed -nE 's/.* exec\/s: ([0-9]+).*/\1/p' <<<"$done_line")
  cov=$(sed -E 's/.* cov: ([0-9]+).*/\1/' <<<"$done_line")
  ft=$(sed -E 's/.* ft: ([0-9]+).*/\1/' <<<"$done_line")
  corp=$(sed -E 's/.* corp: ([0-9]+\/[0-9]+[a-zA-Z]*).*/\1/' <<<"$done_line")
  if [ "$hrc" -ne 0 ] || [ -z "$done_line" ]; then
    rc=1
    crash=$(ls "$out/$h.crash"/crash-* "$out/$h.crash"/leak-* "$out/$h.crash"/timeout-* 2>/dev/null | head -1 || true)
    printf '%-13s %10s %8s %6s %7s %14s %s\n' "$h" "${execs:-?}" "${eps:-?}" "-" "-" "-" "FAILED: ${crash:-see $log}"
    grep -E 'invariant broken|ERROR: |SUMMARY' "$log" | head -3 | sed 's/^/    /'
    continue
  fi
  printf '%-13s %10s %8s %6s %7s %14s %s\n' "$h" "$execs" "$eps" "$cov" "$ft" "$corp" ok
  if [ $merge -eq 1 ]; then
    "$bin/fuzz_$h" -merge=1 -close_fd_mask=1 "$root/tests/fuzz/corpus/$h" "$out/$h" >>"$log" 2>&1
  fi
done
exit $rc
