#!/usr/bin/env bash
# Runs CMocka test binaries, one after another, and sums their results.
#   tests/run.sh VARIANT "WRAPPER" BIN...
# WRAPPER (e.g. "qemu-arm-static -L /usr/arm-linux-gnueabihf") may be empty.
# Prints each binary's verdict, then one closing line "N passed, N failed".
set -u
variant=$1; wrapper=$2; shift 2
passed=0; failed=0; broken=()
log_dir=build/$variant/test-logs
export SUELO_NODE_DIR=${SUELO_NODE_DIR:-$(pwd)/tests/node}
mkdir -p "$log_dir"
for bin in "$@"; do
  name=$(basename "$bin")
  log=$log_dir/$name.log
  # shellcheck disable=SC2086
  $wrapper "$bin" >"$log" 2>&1
  rc=$?
  # stdout and stderr interleave in the log, so match anywhere on a line.
  p=$(grep -o '\[  PASSED  \] [0-9]* test(s)' "$log" | tail -1 | tr -dc '0-9')
  f=$(grep -o '\[  FAILED  \] [0-9]* test(s), listed below' "$log" | tail -1 | tr -dc '0-9')
  p=${p:-0}; f=${f:-0}
  if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then f=1; fi   # crashed or aborted
  passed=$((passed + p)); failed=$((failed + f))
  if [ "$rc" -eq 0 ]; then
    printf '  ok    %-28s %3d tests\n' "$name" "$p"
  else
    printf '  FAIL  %-28s (exit %d, log %s)\n' "$name" "$rc" "$log"
    broken+=("$log")
  fi
done
for log in "${broken[@]+"${broken[@]}"}"; do
  echo "---- $log"; tail -40 "$log"
done
echo "$variant: $passed passed, $failed failed"
[ "$failed" -eq 0 ] && [ "${#broken[@]}" -eq 0 ]
