#!/usr/bin/env bash
# The floor map's unknown start in ARM instructions: whole-program counts of
# the ARM bench_map under qemu-arm-static (`-d in_asm,nochain,exec`, summed
# by qemu_icount as `make bench-arm-budget` does), no call tree needed.
#   bench/arm_budget/map_localize.sh [KEYFRAMES...]   (default 1250 12500 125000)
# For each map size (`bench_map --arm-trial DIR KEYFRAMES`: 1 m of path,
# filled with keyframes up to KEYFRAMES, 125 a metre), three runs:
#   full     the map loaded, the robot put down, localized
#   no-run   the same with an empty frames file: loaded, never searched
#            (arm_load fails on the frames before set_lost), so
#            full - no-run is what the localization costs;
#   windows  the full run's totals at each entry of clock_gettime (cpu_ms,
#            either side of ArmTrial::run) and of FloorMap::confirm (the
#            frames after the search), to split the search from the rest.
# At 1 instruction a cycle on one 1.8 GHz core. Numbers only, never pass/fail.
# Needs build/host/bench/bench_map, build/host/tools/qemu_icount and
# build/armhf/bench/bench_map (make -f mk/build.mk VARIANT=armhf build/armhf/bench/bench_map).
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
cd "$top"
sizes=("$@")
[ ${#sizes[@]} -gt 0 ] || sizes=(1250 12500 125000)
host=build/host/bench/bench_map arm=build/armhf/bench/bench_map icount=build/host/tools/qemu_icount
for f in "$host" "$arm" "$icount"; do
  [ -x "$f" ] || { echo "map_localize: $f missing" >&2; exit 1; }
done
out=build/budget/map
mkdir -p "$out/full" "$out/norun"
[ -f "$out/full/trial.map" ] || "$host" --arm-prepare "$out/full"
cp "$out/full/trial.map" "$out/norun/trial.map"
: > "$out/norun/frames"
addr() { arm-linux-gnueabihf-nm --defined-only "$arm" | awk -v s="$1" '$3 == s && !done {print $1; done = 1}'; }
clock=$(addr __clock_gettime)
confirm=$(addr _ZN5suelo3map8FloorMap7confirmExRKNS_3Se2ERKNS0_10FloorImageE)
[ -n "$clock" ] && [ -n "$confirm" ] || { echo "map_localize: symbols not found" >&2; exit 1; }

# count MARKER DIR KEYFRAMES: qemu_icount's report (program output to $out/last.txt).
count() {
  local fifo=$out/qemu.fifo
  rm -f "$fifo" && mkfifo "$fifo"
  "$icount" "$fifo" --marker "$1" --skip 1 --top 0 > "$out/count.txt" &
  local pid=$!
  qemu-arm-static -d in_asm,nochain,exec -D "$fifo" "$arm" --arm-trial "$2" "$3" > "$out/last.txt" 2>&1 || true
  wait "$pid"
  rm -f "$fifo"
  cat "$out/count.txt"
}
total() { awk '/in all/ {print $2}'; }
startup() { awk '/^start-up/ {print $2 * 1e6}'; }
window() { awk '/^per frame/ {print $3 * 1e6}'; }

printf "%-9s %14s %14s %14s %14s %12s %9s  %s\n" keyframes "full" "no search" "localization" \
  "ArmTrial::run" "search frame" "s@1.8GHz" "bench_map says"
for n in "${sizes[@]}"; do
  t0=$(date +%s)
  a=$(count "$clock" "$out/full" "$n"); said=$(cat "$out/last.txt")
  b=$(count "$clock" "$out/norun" "$n")
  c=$(count "$confirm" "$out/full" "$n")
  full=$(total <<< "$a") norun=$(total <<< "$b") run=$(window <<< "$a")
  search=$(awk -v c="$(startup <<< "$c")" -v a="$(startup <<< "$a")" 'BEGIN {printf "%.0f", c - a}')
  awk -v n="$n" -v f="$full" -v z="$norun" -v r="$run" -v s="$search" -v said="$said" \
    -v secs=$(( $(date +%s) - t0 )) 'BEGIN {
    printf "%-9s %14.0f %14.0f %14.0f %14.0f %12.0f %9.3f  %s (counted in %d s)\n",
           n, f, z, f - z, r, s, (f - z) / 1.8e9, said, secs }'
done
