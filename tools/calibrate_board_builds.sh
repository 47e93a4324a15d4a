#!/usr/bin/env bash
# suelo calibrate --squares on renders of robot builds whose true camera
# (focal length, principal point, distortion, height, tilt) differs from the
# nominal file, true and found side by side. Developer tool, not a test: it
# needs ../shared's make_dataset.py and Debian's python3-opencv,
# python3-numpy, python3-skimage.
#   tools/calibrate_board_builds.sh [--datasets DIR]
# Renders any missing build into DIR (default /tmp/suelo-calib-board, about
# a minute each: 10 fps, 196 frames): an 8x6 board of 4 mm squares at the
# middle of a 2 cm square of straight legs and turns in place (make_dataset's
# board option, sensor_yaml="nominal"), then runs `suelo calibrate DIR/NAME
# --squares 8x6 --square-mm 4` and prints one line per estimate. The m/px's
# truth is the true height over the true focal length.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
shared=${SUELO_SHARED:-$top/../shared}
datasets=/tmp/suelo-calib-board
[ "${1:-}" = --datasets ] && datasets=$2
[ "${1:-}" = -h ] || [ "${1:-}" = --help ] && { sed -n '2,13p' "$0"; exit 0; }
[ -x "$top/build/host/suelo" ] || { echo "build first: make host" >&2; exit 1; }
mkdir -p "$datasets"
# name  pitch  roll  height  fx  fy  cx  cy  k1  board_yaw  seed
builds=(
  "k1 1.5 -0.8 0.058 428 428 322 236 -0.08 10 9"
  "k2 -1.0 1.2 0.052 412 415 317 243 -0.05 20 7"
  "k3 2.2 0.4 0.061 430 430 324 238 -0.10 30 11"
)
row() { printf '%-4s %-24s %12s %22s\n' "$@"; }
row build estimate true found
for b in "${builds[@]}"; do
  read -r name pitch roll h fx fy cx cy k1 yaw seed <<<"$b"
  ds=$datasets/$name
  if [ ! -f "$ds/mav0/cam0/data.csv" ]; then
    /usr/bin/python3 "$shared/tools/make_dataset.py" --preset tiny --out "$ds" --set a=0.02 \
      --set cam_fps=10 --set "board=[8,6,4,0.01,0.01,$yaw]" --set cam_pitch_deg="$pitch" \
      --set cam_roll_deg="$roll" --set cam_height="$h" --set cam_fx="$fx" --set cam_fy="$fy" \
      --set cam_cx="$cx" --set cam_cy="$cy" --set cam_k1="$k1" --set cam_x=0.01 \
      --set cam_yaw_deg=2 --set 'sensor_yaml="nominal"' --set seed="$seed" >&2
  fi
  out=$("$top/build/host/suelo" calibrate "$ds" --squares 8x6 --square-mm 4 2>&1) || { echo "$out" >&2; continue; }
  get() { awk -v k="$1" '$1==k{print $2 ($3=="-" ? "" : " +- "$3)}' <<<"$out"; }
  mpp=$(awk '$1=="metres"{print $4}' <<<"$out")
  true_mpp=$(python3 -c "print('%.4e' % ($h * 2 / ($fx + $fy)))")
  row "$name" "m/px" "$true_mpp" "$mpp ($(python3 -c "print('%+.3f %%' % (100 * ($mpp / $true_mpp - 1)))"))"
  row "$name" mount_pitch_deg "$pitch" "$(get camera.mount_pitch_deg)"
  row "$name" mount_roll_deg "$roll" "$(get camera.mount_roll_deg)"
  row "$name" cx "$cx" "$(get camera.cx)"
  row "$name" cy "$cy" "$(get camera.cy)"
  row "$name" k1 "$k1" "$(get camera.k1)"
  row "$name" "reprojection RMS px" "-" "$(awk '$1=="board"{print $(NF-2)}' <<<"$out")"
done
