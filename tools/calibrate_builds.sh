#!/usr/bin/env bash
# suelo calibrate on renders of robot builds whose true camera differs from
# the nominal file, true and found side by side. Developer tool, not a test:
# it needs ../shared's make_dataset.py and Debian's python3-opencv,
# python3-numpy, python3-skimage.
#   tools/calibrate_builds.sh [--datasets DIR]
# Renders any missing build into DIR (default /tmp/suelo-calib, 10-30
# minutes each on a loaded machine): a square of straight legs and turns in
# place at 1 rad/s, sensor_yaml="nominal"; runs `suelo calibrate --distance`
# (the legs' length) on it and prints one line per estimate.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
shared=${SUELO_SHARED:-$top/../shared}
datasets=/tmp/suelo-calib
[ "${1:-}" = --datasets ] && datasets=$2
[ "${1:-}" = -h ] || [ "${1:-}" = --help ] && { sed -n '2,10p' "$0"; exit 0; }
[ -x "$top/build/host/suelo" ] || { echo "build first: make" >&2; exit 1; }
mkdir -p "$datasets"
# name  side_m  cam_x  cam_y  yaw_deg  delay_ms  height_m  seed
builds=(
  "b1 0.12 0.030 -0.008 3.0 12 0.057 3"
  "b2 0.08 -0.020 0.012 -2.0 25 0.053 7"
  "b3 0.10 0.045 0.000 1.2 8 0.060 11"
)
printf '%-4s %-22s %12s %12s\n' build estimate true found
for b in "${builds[@]}"; do
  read -r name side x y yaw delay h seed <<<"$b"
  ds=$datasets/$name
  if [ ! -f "$ds/mav0/cam0/data.csv" ]; then
    /usr/bin/python3 "$shared/tools/make_dataset.py" --preset square-concrete --out "$ds" \
      --set a="$side" --set w=1.0 --set cam_x="$x" --set cam_y="$y" --set cam_yaw_deg="$yaw" \
      --set imu_delay_ms="$delay" --set cam_height="$h" --set 'sensor_yaml="nominal"' \
      --set seed="$seed" >&2
  fi
  dist=$(python3 -c "print(4 * $side)")
  out=$("$top/build/host/suelo" calibrate "$ds" --distance "$dist" 2>&1) || { echo "$out" >&2; continue; }
  printf '%-4s %-22s %12s %12s\n' "$name" mount_yaw_deg "$yaw" "$(awk '$1=="camera.mount_yaw_deg"{print $2" +- "$3}' <<<"$out")"
  printf '%-4s %-22s %12s %12s\n' "$name" offset_x_mm "$(python3 -c "print($x*1e3)")" "$(awk '$1=="camera.offset_x_m"{print $3" +- "$4}' <<<"$out")"
  printf '%-4s %-22s %12s %12s\n' "$name" offset_y_mm "$(python3 -c "print($y*1e3)")" "$(awk '$1=="camera.offset_y_m"{print $3" +- "$4}' <<<"$out")"
  printf '%-4s %-22s %12s %12s\n' "$name" imu.time_offset_ms "$delay" "$(awk '$1=="imu.time_offset_ms"{print $2" +- "$3}' <<<"$out")"
  printf '%-4s %-22s %12s %12s\n' "$name" height_above_floor_m "$h" "$(awk '$1=="camera.height_above_floor_m"{print $2}' <<<"$out")"
  grep -E '^(before|after)' <<<"$out" | sed "s/^/$name /"
done
