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
# final_yaw_error TUM DATASET: degrees between the trajectory's last pose
# and the ground truth at its time (both start at the identity).
final_yaw_error() {
  python3 - "$1" "$2" <<'PY'
import sys, math
def yaw(qw, qx, qy, qz): return math.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
tum = [l.split() for l in open(sys.argv[1]) if l.strip() and not l.startswith('#')]
gt = [l.split(',') for l in open(sys.argv[2] + '/mav0/state_groundtruth_estimate0/data.csv') if not l.startswith('#')]
t, x, y, z, qx, qy, qz, qw = map(float, tum[-1])
g = min(gt, key=lambda r: abs(int(r[0]) * 1e-9 - t))
e = yaw(qw, qx, qy, qz) - yaw(*map(float, g[4:8]))
print('%.3f' % math.degrees((e + math.pi) % (2 * math.pi) - math.pi))
PY
}
# abs_below VALUE LIMIT: true when |VALUE| < LIMIT.
abs_below() { python3 -c "import sys; sys.exit(0 if abs(float('$1')) < float('$2') else 1)"; }
