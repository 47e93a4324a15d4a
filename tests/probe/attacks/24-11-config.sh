# Issue 24 item 11: CR-only line ends made every setting silently ignored
# ("valid"), "[camera] junk" was accepted, "90 # comment" refused where
# "90 ; comment" was taken, float keys took hex.
. "$PROBE_LIB"
printf '[camera]\rfps = 30\r' > cr.conf
expect_refused "$SUELO" config --config cr.conf
grep -q "carriage return" "$WORK/err" || fail "CR-only: $(cat "$WORK/err")"
printf '[camera] junk\nfps = 30\n' > junk.conf
expect_refused "$SUELO" config --config junk.conf
for v in 0x10 0x1p-3; do
  printf '[camera]\nheight_above_floor_m = %s\n' "$v" > hex.conf
  expect_refused "$SUELO" config --config hex.conf
  grep -q "not a decimal number" "$WORK/err" || fail "$v: $(cat "$WORK/err")"
done
printf '[camera]\nfps = 60 ; a comment\n' > semi.conf
printf '[camera]\nfps = 60 # a comment\n' > hash.conf
for f in semi.conf hash.conf; do
  run_bounded 20 "$SUELO" config --config $f --print > p.txt 2>"$WORK/err" || fail "$f refused: $(cat "$WORK/err")"
  grep -q '^fps = 60' p.txt || fail "$f: fps not 60"
done
exit 0
