# helpers for the test scripts outside tests/hil (sourced)
fail() { echo "FAIL: $*" >&2; exit 1; }
# expect_exit RC REGEX CMD [ARGS...]: CMD exits with RC and its output (stdout and stderr)
# matches the extended regex REGEX
expect_exit() {
  local want=$1 re=$2 msg rc
  shift 2
  set +e; msg=$("$@" 2>&1); rc=$?; set -e
  [ "$rc" -eq "$want" ] || fail "exit $rc (want $want): $*: $msg"
  grep -Eq -- "$re" <<<"$msg" || fail "message '$msg' does not match '$re'"
  echo "ok: $msg"
}
