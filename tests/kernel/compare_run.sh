#!/usr/bin/env bash
# The kernel test's run against the host (tests/kernel/run.sh): the poses
# `suelo run` wrote inside the VM (its --trajectory, off the console) beside
# `suelo replay` of the same dataset here. Both start at the origin; the
# dataset is driven once in the VM and then held still, so the comparison is
# the whole travel: the end position and heading of each, and their
# difference. Prints "KT: pass|fail run-vs-replay ..." and an info line.
#   compare_run.sh HOST_SUELO DATASET VM.tum OUT_DIR TOLERANCE_MM
set -euo pipefail
host_suelo=$1 dataset=$2 vm=$3 out=$4 tol_mm=$5
printf '[telemetry]\nudp_peer =\n[imu]\ncalibration_samples = 10\n' > "$out/replay.conf"
if ! "$host_suelo" replay "$dataset" --config "$out/replay.conf" --trajectory "$out/replay.tum" \
  > "$out/replay.log" 2>&1; then
  echo "KT: fail run-vs-replay suelo replay failed ($out/replay.log)"
  exit 0
fi
# The last pose of a TUM file: x y (mm) and yaw (deg), and the pose count.
end_pose() {
  awk '!/^#/ && NF >= 8 { n++; x = $2; y = $3; qx = $5; qy = $6; qz = $7; qw = $8 }
       END { if (n == 0) { print "none"; exit }
             yaw = atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz)) * 45 / atan2(1, 1)
             printf "%.3f %.3f %.3f %d\n", x * 1000, y * 1000, yaw, n }' "$1"
}
read -r rx ry ryaw rn <<< "$(end_pose "$out/replay.tum")"
read -r vx vy vyaw vn <<< "$(end_pose "$vm")"
if [ "$vx" = none ] || [ "$rx" = none ]; then
  echo "KT: fail run-vs-replay no poses (VM: ${vn:-0}, replay: ${rn:-0})"
  exit 0
fi
awk -v rx="$rx" -v ry="$ry" -v ryaw="$ryaw" -v rn="$rn" -v vx="$vx" -v vy="$vy" -v vyaw="$vyaw" \
    -v vn="$vn" -v tol="$tol_mm" 'BEGIN {
  d = sqrt((vx - rx) ^ 2 + (vy - ry) ^ 2); travel = sqrt(rx ^ 2 + ry ^ 2)
  printf "KT: %s run-vs-replay end %.2f mm apart (%.2f %% of the %.2f mm travelled; tolerance %s mm), heading %.3f deg apart: VM (%.2f, %.2f) mm %.3f deg over %d poses, replay (%.2f, %.2f) mm %.3f deg over %d poses\n",
    d <= tol ? "pass" : "fail", d, travel > 0 ? 100 * d / travel : 0, travel, tol, vyaw - ryaw,
    vx, vy, vyaw, vn, rx, ry, ryaw, rn }'
