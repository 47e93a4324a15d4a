#!/usr/bin/env bash
# The floor map's unknown start in ARM instructions, against the map's size:
# bench_map --arm-trial (bench/bench_map.cpp) under qemu-arm-static, every
# instruction of ArmTrial::run (what the map does from the first frame
# until localized: the index's scan, the search at any yaw of its
# candidates, the verification and confirmation) counted by
# build/host/tools/qemu_icount as `make bench-arm-budget` counts a frame.
#   bench/arm_budget/map_search.sh [KEYFRAMES...]   (default 1250 12500 125000:
#                                                    10, 100, 1000 m of path)
# ARM_BENCH: the ARM bench_map (default build/armhf/bench/bench_map, from
# `make bench-arm`). Numbers only, never pass/fail.
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
cd "$top"
arm=${ARM_BENCH:-build/armhf/bench/bench_map}
host=build/host/bench/bench_map
icount=build/host/tools/qemu_icount
for f in "$arm" "$host" "$icount"; do
  [ -x "$f" ] || { echo "map_search: $f missing" >&2; exit 1; }
done
out=build/budget/map
mkdir -p "$out"
"$host" --arm-prepare "$out"
syms=$out/symbols
arm-linux-gnueabihf-nm -n --defined-only "$arm" > "$syms.nm"
gcc_dir=$(dirname "$(arm-linux-gnueabihf-g++ -print-libgcc-file-name)")
{ for l in /usr/arm-linux-gnueabihf/lib/libc.a /usr/arm-linux-gnueabihf/lib/libm.a \
           "$gcc_dir/libstdc++.a" "$gcc_dir/libgcc.a" "$gcc_dir/libgcc_eh.a"; do
    [ -f "$l" ] && nm --defined-only "$l" 2>/dev/null | awk 'NF == 3 {print $3}'
  done; echo _init
  grep -oE ' __[A-Za-z0-9_]+_from_(thumb|arm)$' "$syms.nm" | sed 's/^ //'; } | sort -u > "$syms.leaf"
printf "%10s %16s %12s  %s\n" keyframes "ARM instructions" "ms at 1.8G" "(one instruction a cycle)"
sizes=("$@")
[ ${#sizes[@]} -gt 0 ] || sizes=(1250 12500 125000)
for n in "${sizes[@]}"; do
  log=$out/qemu.fifo
  rm -f "$log"
  mkfifo "$log"
  # Every suelo function is charged to ArmTrial::run, its caller.
  "$icount" "$log" --symbols "$syms.nm" --lib "leaf=$syms.leaf" --leaf "suelo::" \
    --per-call 1 --only "ArmTrial::run" > "$out/count.$n" &
  pid=$!
  qemu-arm-static -d in_asm,nochain,exec -D "$log" "$arm" --arm-trial "$out" "$n" > "$out/trial.$n" 2>&1 || true
  wait "$pid"
  rm -f "$log"
  insns=$(awk '/ArmTrial::run/ {print $1; exit}' "$out/count.$n")
  printf "%10s %16s %12.0f  %s\n" "$n" "$insns" "$(awk -v i="$insns" 'BEGIN {print i / 1.8e6}')" \
    "$(cat "$out/trial.$n")"
done
