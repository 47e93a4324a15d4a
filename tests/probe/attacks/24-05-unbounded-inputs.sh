# Issue 24 item 5: dataset files read without a bound (/dev/zero as
# imu0/data.csv grew to 8.4 GB), a FIFO as cam0/data.csv blocked for ever,
# a 20 GB sparse file and a 300 MB yaml line were taken.
. "$PROBE_LIB"
make_recording rec 2
m=rec/mav0
attack() {  # FILE: replaced by what the caller made at FILE, then put back
  expect_refused "$SUELO" replay rec --trajectory t.tum
  grep -q "$1" "$WORK/err" || fail "$1: not named: $(cat "$WORK/err")"
}
for f in imu0/data.csv cam0/sensor.yaml cam0/data.csv mag0/data.csv state_groundtruth_estimate0/data.csv; do
  [ -e "$m/$f" ] || continue
  mv "$m/$f" "$m/$f.keep"
  ln -s /dev/zero "$m/$f"; attack "$f"; rm "$m/$f"
  mkfifo "$m/$f"; attack "$f"; rm "$m/$f"
  truncate -s 20G "$m/$f"; attack "$f"; rm "$m/$f"
  mv "$m/$f.keep" "$m/$f"
done
# A 300 MB line, sparse (holes read as NULs, no disk used): refused by size.
cp $m/cam0/sensor.yaml yaml.keep
{ cat yaml.keep; printf 'note: '; } > $m/cam0/sensor.yaml
truncate -s +300M $m/cam0/sensor.yaml
attack cam0/sensor.yaml
cp yaml.keep $m/cam0/sensor.yaml
run_bounded 60 "$SUELO" replay rec --trajectory t.tum >/dev/null 2>&1 || fail "the whole recording no longer replays"
exit 0
