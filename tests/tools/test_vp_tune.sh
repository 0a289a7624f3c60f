#!/usr/bin/env bash
# vp-tune: bad scenario files and bounds refused with file:line (exit 2); a tiny Latin
# hypercube + NLopt search over a two-plant family, refused candidates recorded, the best gains'
# INI loaded by vp-fw; shards (run directly and through GNU parallel) merge byte-identically to
# the single run; the Slurm array script (generated, syntax-checked, its array tasks run by hand
# with the variables Slurm would set; test_vp_tune_slurm.sh runs it on a real slurmd); SIGINT keeps the finished rows, says
# how to resume, and the resumed result equals an uninterrupted one.
# usage: test_vp_tune.sh BIN_DIR
set -euo pipefail
BIN=$1
. "$(dirname "$0")/../lib.sh"
T="$BIN/vp-tune"
BASE=$(cd "$(dirname "$0")" && pwd)/tune_base.ini
W=$(mktemp -d "${TMPDIR:-/tmp}/vp-tune.XXXXXX")
trap 'rm -rf "$W"' EXIT
cd "$W"

cp "$BASE" base.ini

# --- bad files: one line, file:line, exit 2
bad() { # bad LINE REGEX TEXT...
  local ln=$1 re=$2
  shift 2
  printf '%s\n' "$@" >bad.ini
  expect_exit 2 "^vp-tune: bad\.ini:$ln: .*$re" "$T" -q -o x.csv -s x.json bad.ini
  [ "$("$T" -q bad.ini 2>&1 | wc -l)" -eq 1 ] || fail "more than one line"
}
bad 3 "unknown key 'durashun'" '[run]' 'duration = 1' 'durashun = 2'
bad 3 "unknown section" '; c' '[runn]' 'x = 1'
bad 2 "refused by the plant" '[vary]' 'drive.J = 0.05,-1'
bad 2 "is not a number" '[run]' 'duration = fast'
bad 3 "not before the previous" '[command]' 'start = 1, 15, 0' 'gamma = 0.5, 10'
bad 2 "unknown controller parameter" '[search]' 'gain = no_such_gain, 1, 2'
bad 2 "bounds refused" '[search]' 'gain = phase_kp, 900, 100'
bad 2 "bounds refused" '[search]' 'gain = phase_kp, -5, 100'
bad 2 "unknown parameter" '[plant]' 'no.such = 1'
bad 3 "want bobyqa" '[search]' 'method = nlopt' 'algo = simplex'
expect_exit 2 "no-such-file.ini: cannot open" "$T" no-such-file.ini
expect_exit 2 "--shard" "$T" --shard 3/3 base.ini

# --- tiny LHS + optimizer, a refused region, the INI loads in vp-fw
cat base.ini - >opt.ini <<'INI'
[search]
method = nlopt
gain = phase_kp, 400, 2000
gain = pll_bw, 150, 700
samples = 4
maxeval = 4
robust = max
INI
"$T" -q -j 2 -o opt.csv -s opt.json -i best.ini opt.ini
grep -q '"defaults":{"cand":0' opt.json || fail "no defaults in the summary"
grep -q '"best":{"cand":' opt.json || fail "no best candidate"
grep -q ',refused:pll_bw,' opt.csv || fail "no candidate refused by the controller's check"
grep -q '^; gamma_rms_deg' best.ini || fail "no figures in the INI"
if [ -x "$BIN/vp-fw" ]; then
  "$BIN/vp-fw" --config best.ini --print-ini >loaded.ini || fail "vp-fw refuses best.ini"
  kp=$(sed -n 's/^phase_kp *= *//p' best.ini)
  grep -Eq "^phase_kp += $kp\$" loaded.ini || fail "phase_kp not loaded ($kp)"
fi
echo "ok: search: $(grep -c ',ok,' opt.csv) runs, $(grep -c refused opt.csv) refused"

# --- shards merge byte-identically (directly, through GNU parallel, and the Slurm script)
cp "${BASE%/*}/tune_set.ini" set.ini
"$T" -q -j 2 -o one.csv -s one.json set.ini
for i in 0 1 2; do "$T" -q -j 1 --shard $i/3 -o d$i.csv -s d$i.json set.ini; done
"$T" -q --merge -o m.csv -s m.json set.ini d0.csv d1.csv d2.csv
cmp one.csv m.csv && cmp one.json m.json || fail "direct shards differ from the single run"
expect_exit 1 "runs missing" "$T" -q --merge -o m2.csv -s m2.json set.ini d0.csv d2.csv
if command -v parallel >/dev/null; then
  parallel --will-cite -j 2 "$T" -q -j 1 --shard {}/4 -o g{}.csv -s g{}.json set.ini ::: 0 1 2 3
  "$T" -q --merge -o gm.csv -s gm.json set.ini g0.csv g1.csv g2.csv g3.csv
  cmp one.csv gm.csv && cmp one.json gm.json || fail "GNU parallel shards differ"
  echo "ok: GNU parallel shards merge byte-identically"
else
  echo "SKIP: GNU parallel not installed"
fi
"$T" --sbatch job.sbatch --shard-count 2 set.ini
bash -n job.sbatch || fail "sbatch script: syntax"
grep -q '^#SBATCH --array=0-1$' job.sbatch || fail "sbatch: no array line"
for i in 0 1; do SLURM_ARRAY_TASK_ID=$i SLURM_CPUS_PER_TASK=1 bash job.sbatch; done
"$T" -q --merge -o sm.csv -s sm.json set.ini shard-0.csv shard-1.csv
cmp one.csv sm.csv && cmp one.json sm.json || fail "Slurm-script shards differ"
echo "ok: shards merge byte-identically (direct, sbatch script tasks run by hand)"

# --- SIGINT: finished rows kept, resume hint, resumed = uninterrupted
sed 's/^seeds = 1$/seeds = 1:3/' set.ini >big.ini
# VP_TUNE_SIGINT_AFTER: vp-tune sends itself a real SIGINT once that many runs are done
set +e; VP_TUNE_SIGINT_AFTER=5 "$T" -j 2 -o big.csv -s big.json big.ini 2>int.err; rc=$?; set -e
[ $rc -eq 130 ] || { cat int.err; fail "interrupted run: exit $rc (want 130)"; }
grep -q 'resume with:' int.err || fail "no resume hint"
rows=$(($(wc -l <big.csv) - 1))
[ $rows -ge 5 ] && [ $rows -lt 24 ] || fail "interrupted CSV has $rows rows (want 5..23)"
"$T" -q -j 2 --resume -o big.csv -s big.json big.ini
"$T" -q -j 2 -o ref.csv -s ref.json big.ini
cmp big.csv ref.csv && cmp big.json ref.json || fail "resumed result differs"
echo "ok: SIGINT kept $rows rows, said: $(sed -n 1p int.err)"
echo "ok: resumed = uninterrupted"
