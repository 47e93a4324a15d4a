# Issue 24 item 4: --map-out and mosaic --out renamed over whatever was
# there (a FIFO, a character device became regular files, rc 0); a
# directory as --map-out was refused only after the whole run.
. "$PROBE_LIB"
make_recording rec 2
mkfifo fifo
mkdir dir
for out in fifo dir; do
  expect_refused "$SUELO" replay rec --trajectory t.tum --map-out "$out"
  grep -q "cannot write" "$WORK/err" || fail "--map-out $out: no reason: $(cat "$WORK/err")"
  grep -q '^frames ' "$WORK/out" && fail "--map-out $out refused only after the run"
  expect_refused "$SUELO" mosaic rec --out "$out"
  grep -q "cannot write" "$WORK/err" || fail "mosaic --out $out: no reason"
done
[ -p fifo ] || fail "the FIFO was replaced"
[ -d dir ] || fail "the directory was replaced"
# /dev/null: only checked to be refused (never written as a test).
expect_refused "$SUELO" replay rec --trajectory t.tum --map-out /dev/null
[ -c /dev/null ] || fail "/dev/null is no longer a character device"
exit 0
