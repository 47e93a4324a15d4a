#!/usr/bin/env bash
# make test-kernel: the Linux backends against the robot's own kernel
# (Debian's linux-image-armmp, 6.1) under qemu-system-arm, with real drivers:
# vivid for the camera, the USB ACM gadget pair on dummy_hcd for the serial
# link, the virt machine's PL061 for the GPIO lines (README: The kernel in
# the loop). One boot; the checks inside print "KT:" lines on the console,
# read here. Closes with "kernel: N passed, N failed".
#   tests/kernel/run.sh HOST_SUELO ARM_HELPER_DIR
set -euo pipefail
cd "$(dirname "$0")/../.."
host_suelo=$1 helpers=$2
out=build/kernel-test
tree=$(bash tests/kernel/kernel_tree.sh)
for f in "$host_suelo" "$helpers/kt_camera" build/armhf/suelo; do
  [ -x "$f" ] || { echo "kernel: $f is missing (build it first)" >&2; exit 1; }
done
command -v qemu-system-arm >/dev/null || { echo "kernel: no qemu-system-arm (toolchain/setup.sh)" >&2; exit 1; }
t0=$(date +%s)
rm -rf "$out" && mkdir -p "$out/stage"

# The dataset: a second of the simulated rectangle circuit (90 frames at
# 90 Hz, 40 mm of its first straight), made here, by the project, every run;
# the IMU calibrates on 10 samples (run.conf's, as in the VM) so that the
# robot drives off after 0.17 s.
printf '[telemetry]\nudp_peer =\n[imu]\ncalibration_samples = 10\n' > "$out/sim.conf"
"$host_suelo" sim --config "$out/sim.conf" --route rect --duration 1 --record "$out/dataset" \
  > "$out/sim.log" 2>&1 || { cat "$out/sim.log" >&2; echo "kernel: suelo sim --record failed" >&2; exit 1; }
mkdir -p "$out/stage/dataset/mav0"
cp -r "$out/dataset/mav0/cam0" "$out/stage/dataset/mav0/"
cp build/armhf/suelo "$helpers"/kt_* tests/kernel/inside.sh tests/kernel/motors.conf tests/kernel/run.conf "$out/stage/"
bash tests/kernel/build_initramfs.sh "$out/initramfs.cpio.gz" "$tree" "$out/stage"

# KT_I2C_READS (default 200): how many register reads in a row kt_i2c
# checks; KT_PARTS (default camera,serial,gpio,i2c; run is not in it yet,
# README): the sections of inside.sh to run. The kernel hands an unknown NAME=VALUE argument to
# /init's environment.
# -nic none: the VM's network is its loopback alone. Two CPUs: the firmware's
# loops and vivid's capture and output threads, as on the robot's four cores.
set +e
timeout $((300 + ${KT_I2C_READS:-200} / 8)) qemu-system-arm -M virt -cpu cortex-a15 -smp 2 -m 512 -nic none -nographic -no-reboot \
  -kernel "$tree"/boot/vmlinuz-* -initrd "$out/initramfs.cpio.gz" \
  -append "console=ttyAMA0 quiet loglevel=3 panic=-1 rdinit=/init KT_I2C_READS=${KT_I2C_READS:-200} KT_PARTS=${KT_PARTS:-camera,serial,gpio,i2c}" < /dev/null > "$out/console.log" 2>&1
qrc=$?
set -e
tr -d '\r' < "$out/console.log" | grep -a '^KT: ' > "$out/results.txt" || true
# The run inside against the replay here (tests/kernel/compare_run.sh).
if [[ ",${KT_PARTS:-}," == *,run,* ]]; then
  sed -n 's/^KT: traj //p' "$out/results.txt" > "$out/vm.tum"
  bash tests/kernel/compare_run.sh "$host_suelo" "$out/dataset" "$out/vm.tum" "$out" 5 >> "$out/results.txt"
fi
grep -E '^KT: (pass|fail|info) ' "$out/results.txt" || true
pass=$(grep -c '^KT: pass ' "$out/results.txt" || true)
fail=$(grep -c '^KT: fail ' "$out/results.txt" || true)
if ! grep -q '^KT: done' "$out/results.txt"; then
  echo "kernel: the VM did not finish (qemu exit $qrc); its console: $out/console.log" >&2
  fail=$((fail + 1))
fi
echo "kernel: took $(( $(date +%s) - t0 )) s (console: $out/console.log)"
echo "kernel: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
