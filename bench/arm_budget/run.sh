#!/usr/bin/env bash
# make bench-arm-budget: what a frame costs the robot, in ARM instructions.
#
# Runs the static ARM binary under qemu-arm-static with `-d
# in_asm,nochain,exec` (every translated block's instructions once, a line
# per block execution, no chaining) and counts the guest instructions by
# stage of the frame path with build/host/tools/qemu_icount: the exact number
# of ARM instructions executed, whatever the machine is doing meanwhile.
#   bench/arm_budget/run.sh [FRAMES] [CONFIG]    (default 24 frames, default config)
# BUDGET_MAP=1: with the floor map (--map-out): its floor samples in the
# frame loop, and its own work, which the replay runs in step (on the robot
# its own thread), as stages of their own.
# The sequence is the project's own: `suelo sim` records the rectangle
# circuit (build/budget/sim) and the replay takes FRAMES consecutive frames
# from 3.33 s on, while the robot drives. Numbers only, never pass/fail.
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
cd "$top"
frames=${1:-24}
config=()
[ -n "${2:-}" ] && config=(--config "$2")
out=build/budget
host=build/host/suelo
arm=build/armhf/suelo
icount=build/host/tools/qemu_icount
kernels=build/armhf/bench/bench_kernels
for f in "$host" "$arm" "$icount" "$kernels"; do
  [ -x "$f" ] || { echo "bench-arm-budget: $f missing (make bench-arm-budget builds it)" >&2; exit 1; }
done
mkdir -p "$out"

# 1. The sequence: 4.5 s of the simulated robot, recorded, then a slice.
if [ ! -f "$out/sim/mav0/cam0/data.csv" ]; then
  echo "bench-arm-budget: recording 4.5 s of the simulated rectangle circuit into $out/sim" >&2
  rm -rf "$out/sim"
  "$host" sim --route rect --duration 4.5 --record "$out/sim" >/dev/null
fi
slice=$out/slice
rm -rf "$slice"
mkdir -p "$slice/mav0/cam0"
for d in imu0 mag0; do ln -s "$top/$out/sim/mav0/$d" "$slice/mav0/$d"; done
ln -s "$top/$out/sim/mav0/cam0/data" "$slice/mav0/cam0/data"
cp "$out/sim/mav0/cam0/sensor.yaml" "$slice/mav0/cam0/"
{ head -1 "$out/sim/mav0/cam0/data.csv"; sed -n "302,$((301 + frames))p" "$out/sim/mav0/cam0/data.csv"; } \
  > "$slice/mav0/cam0/data.csv"

# 2. Which symbols are whose: libjpeg-turbo is the decode stage; libc, libm,
# libgcc and libstdc++ are charged to whichever stage called them.
syms=$out/symbols
mkdir -p "$syms"
arm-linux-gnueabihf-nm -n --defined-only "$arm" > "$syms/suelo.nm"
arm-linux-gnueabihf-nm -n --defined-only "$kernels" > "$syms/kernels.nm"
libdir=/usr/lib/arm-linux-gnueabihf
gcc_dir=$(dirname "$(arm-linux-gnueabihf-g++ -print-libgcc-file-name)")
nm --defined-only "$libdir/libturbojpeg.a" 2>/dev/null | awk 'NF == 3 {print $3}' | sort -u > "$syms/jpeg.txt"
{ for l in /usr/arm-linux-gnueabihf/lib/libc.a /usr/arm-linux-gnueabihf/lib/libm.a \
           "$gcc_dir/libstdc++.a" "$gcc_dir/libgcc.a" "$gcc_dir/libgcc_eh.a"; do
    [ -f "$l" ] && nm --defined-only "$l" 2>/dev/null | awk 'NF == 3 {print $3}'
  done; echo _init; } | sort -u > "$syms/leaf.txt"
# The linker's Thumb/ARM interworking veneers call whatever they front.
grep -oE ' __[A-Za-z0-9_]+_from_(thumb|arm)$' "$syms/suelo.nm" "$syms/kernels.nm" 2>/dev/null |
  awk -F: '{print substr($2, 2)}' >> "$syms/leaf.txt"
marker=$(awk '$3 == "_ZN5suelo8Pipeline13process_frameERKNS_3hal5FrameE" {print $1}' "$syms/suelo.nm")
[ -n "$marker" ] || { echo "bench-arm-budget: Pipeline::process_frame not in $arm" >&2; exit 1; }

# The log is gigabytes: a file in /dev/shm when it has room (fastest), else
# a FIFO read as it is written.
log_path() {
  local free_kb
  free_kb=$(df -Pk /dev/shm 2>/dev/null | awk 'NR == 2 {print $4}')
  if [ -n "$free_kb" ] && [ "$free_kb" -gt $((12 * 1024 * 1024)) ]; then
    echo "/dev/shm/suelo-budget.$$.log"
  else
    echo "$top/$out/qemu.fifo"
  fi
}
# count LOG_ARGS... -- PROGRAM ARGS...: qemu under the logger, then the count.
count() {
  local args=() log
  while [ "$1" != "--" ]; do args+=("$1"); shift; done
  shift
  log=$(log_path)
  rm -f "$log"
  if [[ $log == *.fifo ]]; then
    mkfifo "$log"
    "$icount" "$log" "${args[@]}" &
    local pid=$!
    JSIMD_FORCENEON=1 qemu-arm-static -d in_asm,nochain,exec -D "$log" "$@" >/dev/null 2>&1 || true
    wait "$pid"
  else
    JSIMD_FORCENEON=1 qemu-arm-static -d in_asm,nochain,exec -D "$log" "$@" >/dev/null 2>&1 || true
    "$icount" "$log" "${args[@]}"
  fi
  rm -f "$log"
}

libs=(--lib "jpeg decode=$syms/jpeg.txt" --lib "leaf=$syms/leaf.txt")
echo "== suelo replay under qemu-arm-static, $frames frames of $out/sim (JSIMD_FORCENEON=1)"
t0=$(date +%s)
count --symbols "$syms/suelo.nm" --marker "$marker" "${libs[@]}" --top 30 -- \
  "$arm" replay "$slice" --trajectory "$out/slice.tum" "${config[@]}" \
  ${BUDGET_MAP:+--map-out "$out/slice.map"} | tee "$out/report.txt"
echo "(counted in $(( $(date +%s) - t0 )) s)"

# 3. The kernels alone: NEON against the scalar references, per call.
calls=$(qemu-arm-static "$kernels" --calls)
echo
echo "== NEON kernels against their scalar references (ARM instructions per call; the"
echo "   references are built with -O3 like the rest of vo/, so GCC vectorizes some of them)"
printf "%-22s %12s %12s %7s\n" "kernel (bench wrapper)" "NEON" "scalar" "ratio"
count --symbols "$syms/kernels.nm" --per-call "$calls" --only "(anonymous namespace)::" "${libs[@]}" \
  --leaf "suelo::vo::" -- "$kernels" --run |
  awk '{ n = $0; sub(/^ *[0-9]+ +(void )?\(anonymous namespace\)::/, "", n); sub(/\(\(anonymous.*$/, "", n);
         fast = (n ~ /true>$/); key = n; sub(/(, )?(true|false)>$/, ">", key); sub(/<>$/, "", key);
         if (fast) f[key] = $1; else sc[key] = $1 }
       END { for (k in f) printf "%-22s %12d %12d %7.2f\n", k, f[k], sc[k], sc[k] / f[k] }' | sort

# 4. Time on one Cortex-A17 core at 1.8 GHz.
per=$(awk '/^per frame/ {print $3}' "$out/report.txt")
echo
echo "== on the robot: $per M instructions per frame, one Cortex-A17 core at 1.8 GHz"
awk -v m="$per" 'BEGIN {
  printf "%-6s %10s %10s %14s\n", "IPC", "ms/frame", "frames/s", "headroom@90fps";
  n = split("0.8 1.0 1.5", ipc, " ");
  for (i = 1; i <= n; ++i) {
    ms = m * 1e6 / (ipc[i] * 1.8e9) * 1e3;
    printf "%-6s %10.2f %10.0f %13.0f%%\n", ipc[i], ms, 1000 / ms, 100 * (1 - ms / 11.111);
  }
}'
echo "IPC: the A17 issues 2 instructions per cycle at best; 0.8 is a JPEG Huffman decoder's"
echo "branchy, load-bound code, 1.0 a typical mix, 1.5 dense NEON loops that dual-issue."
echo "Budget: 10 M instructions per frame (2x real time at IPC 1)."
