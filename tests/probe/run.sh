#!/usr/bin/env bash
# make probe: replays the attacks found by probing suelo from outside
# (issue 24) against the built binaries and fails if any comes back.
# Each attack is one file in tests/probe/attacks/, a bash script that is
# given SUELO (the host binary), WORK (an empty directory of its own) and
# the helpers below; it exits 0 when the attack is refused as it should be.
# Loopback only, every command bounded in time (PROBE_TIMEOUT seconds).
set -uo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
export SUELO=${SUELO:-$root/build/host/suelo}
export PROBE_TIMEOUT=${PROBE_TIMEOUT:-60}
export PROBE_LIB=$here/lib.sh
[ -x "$SUELO" ] || { echo "probe: $SUELO is not built (make host)" >&2; exit 2; }

base=$(mktemp -d /tmp/suelo-probe.XXXXXX)
trap 'rm -rf "$base"' EXIT
passed=0 failed=0
for attack in "$here"/attacks/${PROBE_ONLY:-*}.sh; do
  name=$(basename "$attack" .sh)
  export WORK=$base/$name
  mkdir -p "$WORK"
  start=$(date +%s)
  if (cd "$WORK" && bash "$attack") >"$WORK.log" 2>&1; then
    passed=$((passed + 1))
    printf '  ok     %-40s %3d s\n' "$name" $(( $(date +%s) - start ))
  else
    failed=$((failed + 1))
    printf '  BACK   %-40s %3d s\n' "$name" $(( $(date +%s) - start ))
    sed 's/^/         | /' "$WORK.log" | tail -20
  fi
done
echo "probe: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
