# Issue 24 item 6: suelo mosaic --trajectory with one pose at x = 1e6 or
# 1e300 aborted (std::length_error after a negative grid size).
. "$PROBE_LIB"
make_recording rec 2
t0=$(awk -F, 'NR==2 {print $1}' rec/mav0/cam0/data.csv)
for far in 1000000 1e300; do
  awk -v t0="$t0" -v far="$far" 'BEGIN {
    for (i = 0; i < 200; i++) printf "%.9f %s 0 0 0 0 0 1\n", t0 / 1e9 + i * 0.01, (i == 100 ? far : i * 0.0005) }' > far.tum
  expect_refused "$SUELO" mosaic rec --trajectory far.tum --out m.png
  grep -q "more than a mosaic covers" "$WORK/err" || fail "x = $far: $(cat "$WORK/err")"
done
exit 0
