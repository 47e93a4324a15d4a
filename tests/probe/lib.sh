# Helpers for tests/probe/attacks/*.sh (sourced).
set -uo pipefail
fail() { echo "came back: $*" >&2; exit 1; }
# run_bounded SECONDS CMD...: runs CMD with a hard time limit; its exit
# status, or 124 when it had to be killed (a hang is an attack that came back).
run_bounded() {
  local s=$1; shift
  timeout -k 5 "$s" "$@"
}
# expect_refused CMD...: CMD must exit non-zero (not by a signal, not hang)
# and say why on stderr (kept in $WORK/err).
expect_refused() {
  run_bounded "$PROBE_TIMEOUT" "$@" >"$WORK/out" 2>"$WORK/err"
  local rc=$?
  [ $rc -eq 124 ] && fail "hung: $*"
  [ $rc -ge 128 ] && fail "killed by signal $((rc - 128)): $*"
  [ $rc -eq 0 ] && fail "accepted: $*"
  [ -s "$WORK/err" ] || fail "refused without a reason: $*"
  return 0
}
# A small simulator recording to attack (made once per attack that asks).
make_recording() {
  local dir=$1 secs=${2:-3}
  run_bounded 120 "$SUELO" sim --route rect --duration "$secs" --record "$dir" >/dev/null 2>&1 ||
    fail "could not make a recording in $dir"
}
