#!/usr/bin/env bash
# Every program and script a user may run explains itself and refuses a bad option:
#   --help               exit 0, a usage text of 3 lines or more on stdout (naming the
#                        program), nothing on stderr, and nothing is run (20 s limit)
#   --no-such-option     exit 2, exactly one line on stderr naming the option, nothing
#                        on stdout
# Programs: every executable in BUILD_DIR/bin and the benchmarks in BUILD_DIR/tests/bench;
# scripts: the executables in tools/, tests/bench/*.sh and .ci/run. A list of known names
# must all be found, so that a broken discovery cannot pass with nothing tested.
# usage: test_help.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
BUILD=$1 SRC=$2
. "$SRC/tests/lib.sh"
W=$(mktemp -d "${TMPDIR:-/tmp}/vp-help.XXXXXX")
trap 'rm -rf "$W"' EXIT

progs=()
for f in "$BUILD"/bin/* "$BUILD"/tests/bench/bench_*; do
  [ -f "$f" ] && [ -x "$f" ] && progs+=("$f")
done
for f in "$SRC"/tools/* "$SRC"/tests/bench/*.sh "$SRC"/.ci/run; do
  [ -f "$f" ] && [ -x "$f" ] && progs+=("$f")
done
names=" "
for f in "${progs[@]}"; do names+="$(basename "$f") "; done
for want in vp-fw vp-plant vp-sim vp-loop vp-replay vpctl vp-busload vp-mon bench_fw bench_pingpong \
            demo test-all install-deps lint vcan-run vp-plot bench_bus.sh fw_callgrind.sh run; do
  [[ $names == *" $want "* ]] || fail "$want not found (found:$names)"
done

run() { # run OUT ERR CMD...: exit status, 124 after 20 s
  local out=$1 err=$2 rc
  shift 2
  set +e
  timeout -k 2 20 "$@" </dev/null >"$out" 2>"$err"
  rc=$?
  set -e
  return $rc
}
n=0
for f in "${progs[@]}"; do
  name=$(basename "$f")
  rc=0; run "$W/o" "$W/e" "$f" --help || rc=$?
  [ "$rc" -eq 0 ] || fail "$name --help: exit $rc (want 0): $(head -c 300 "$W/o" "$W/e")"
  lines=$(grep -c . "$W/o" || true)
  [ "$lines" -ge 3 ] || fail "$name --help: $lines lines on stdout (want a usage text): $(cat "$W/o")"
  grep -qi "usage" "$W/o" || fail "$name --help: no 'usage' line: $(head -3 "$W/o")"
  grep -q -- "${name%.sh}" "$W/o" || fail "$name --help: does not name the program: $(head -3 "$W/o")"
  [ ! -s "$W/e" ] || fail "$name --help: wrote to stderr: $(head -3 "$W/e")"

  rc=0; run "$W/o" "$W/e" "$f" --no-such-option || rc=$?
  [ "$rc" -eq 2 ] || fail "$name --no-such-option: exit $rc (want 2): $(head -c 300 "$W/o" "$W/e")"
  [ ! -s "$W/o" ] || fail "$name --no-such-option: wrote to stdout: $(head -3 "$W/o")"
  lines=$(wc -l <"$W/e")
  [ "$lines" -eq 1 ] || fail "$name --no-such-option: $lines lines on stderr (want 1): $(cat "$W/e")"
  grep -q -- "--no-such-option" "$W/e" || fail "$name --no-such-option: the message does not name it: $(cat "$W/e")"
  printf 'ok: %-18s --help %3d lines; bad option: %s\n' "$name" "$(grep -c . <(timeout 20 "$f" --help))" "$(cat "$W/e")"
  n=$((n + 1))
done
echo "ok: $n programs and scripts: --help exit 0, a bad option exit 2 with one line"
