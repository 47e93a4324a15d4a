# Issue 24 item 7: error-surface --patch outside the image segfaulted (read
# before the bounds check); --frame 99999999999 was cut to 1215752191.
. "$PROBE_LIB"
make_recording rec 2
for p in -99999,-99999 100,2000 2147483647,2147483647; do
  expect_refused "$SUELO" error-surface rec --frame 5 --patch "$p" --out s.svg
  grep -q "must lie inside" "$WORK/err" || fail "--patch $p: $(cat "$WORK/err")"
done
expect_refused "$SUELO" error-surface rec --frame 99999999999 --out s.svg
grep -q 1215752191 "$WORK/err" && fail "--frame 99999999999 read as 1215752191"
expect_refused "$SUELO" error-surface rec --frame 5 --patch 99999999999,1 --out s.svg
exit 0
