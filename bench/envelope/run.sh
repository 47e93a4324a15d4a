#!/usr/bin/env bash
# make envelope: where suelo's odometry holds, on the simulator's floor zoo.
#
# One `suelo sim` run per row (the square circuit unless a row says
# otherwise), each a condition of hal/sim at one magnitude, printed as a
# table: loop error (thesis Eq. 6.1), ATE, final yaw error, frames without a
# pose (the VO failed and nothing stood in), frames the motion model bridged
# (flagged `predicted`), VO ms/frame on this machine. Then the speed search:
# the fastest of 0.1 ... 1.0 m/s (turning at 400 deg/s per m/s, at most
# 360) at which tracking holds, i.e. loop error <= 0.5 % and no frame
# without a pose. A benchmark: numbers, never pass/fail.
#   bench/envelope/run.sh [ROUTE]          (default square)
# ENVELOPE_ONLY=REGEX: only the rows whose condition matches (no speed
# search); ENVELOPE_SET="[vo] frame_align = weak": settings added to every
# row, to compare a configuration row by row.
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
cd "$top"
route=${1:-square}
bin=${SUELO_BIN:-build/host/suelo}  # SUELO_BIN: another build to measure (an absolute path)
[ -x "$bin" ] || { echo "envelope: $bin missing (make envelope builds it)" >&2; exit 1; }
out=${ENVELOPE_OUT:-build/envelope}  # ENVELOPE_OUT: another directory for the configs and logs
mkdir -p "$out"

# name | magnitude | [section] key = value; ... (the condition's settings)
rows=(
  "clean floor|-|"
  "light step|x0.55 every 3 s|[sim] light_step_every_s = 3; light_step_gain = 0.55"
  "light step|x1.6 every 3 s|[sim] light_step_every_s = 3; light_step_gain = 1.6"
  "brightness offset|+20 grey levels, 25 % contrast|[sim] light_step_every_s = 3; light_step_offset = 20; contrast = 0.25"
  "low texture|contrast 0.25|[sim] contrast = 0.25"
  "low texture|contrast 0.12|[sim] contrast = 0.12"
  "dim floor|60 % contrast, 80 % light|[sim] contrast = 0.6; light = 0.8"
  "specular reflection|+60 grey levels, fixed|[sim] specular = 60"
  "chassis shadow|bottom rows x0.5|[sim] shadow = 0.5"
  "glare + shadow, low contrast|+60, x0.5, contrast 0.3|[sim] specular = 60; shadow = 0.5; contrast = 0.3"
  "camera stalls|0.25 s every 4 s|[sim] stall_every_s = 4; stall_s = 0.25"
  "camera stalls|0.3 s every 2.5 s|[sim] stall_every_s = 2.5; stall_s = 0.3"
  "dropped frames|1 %|[sim] drop_rate = 0.01"
  "dropped frames|10 %|[sim] drop_rate = 0.1"
  "exposure blur|6 ms, 45 deg/s turns|[sim] exposure_us = 6000; route_turn_rate_dps = 45"
  "sensor noise|4 grey levels RMS|[sim] noise = 4"
  "floor relief|+-1.5 mm bumps, 15 mm apart|[sim] relief_mm = 1.5; relief_wavelength_mm = 15"
  "floor relief|+-3 mm bumps, 30 mm apart|[sim] relief_mm = 3; relief_wavelength_mm = 30"
  "tiles|20 mm period|[sim] tile_mm = 20"
  "tiles|10 mm period|[sim] tile_mm = 10"
  "polished tiles, 90 fps|marble, 205 mm joints, lamp|[sim] floor = marble; grout_mm = 204.8; grout_width_mm = 3; grout_darkness = 0.5; specular = 40; specular_px = 120"
  "polished tiles, 30 fps|marble, 205 mm joints, lamp|[camera] fps = 30; [sim] floor = marble; grout_mm = 204.8; grout_width_mm = 3; grout_darkness = 0.5; specular = 40; specular_px = 120"
  "faint marble, no joints|veins 35 grey levels deep|[sim] floor = marble"
)

# run NAME MAGNITUDE SETTINGS: one row of the table; sets $holds.
run() {
  local name=$1 mag=$2 settings="${ENVELOPE_SET:+$ENVELOPE_SET; }$3" cfg
  cfg=$out/$(echo "$name $mag" | tr -c 'A-Za-z0-9' '_').ini
  # No UDP: the bench must not collide with a station or robot on this host.
  { printf '[telemetry]\nudp_bind =\nudp_peer =\n'
    echo "$settings" | tr ';' '\n' | sed 's/^ *//'; } | awk '
    /^\[/ { split($0, a, "]"); sec = a[1] "]"; line = substr($0, length(a[1]) + 2); sub(/^ */, "", line) }
    !/^\[/ { line = $0 }
    line != "" { if (sec != cur) { print sec; cur = sec } print line }' > "$cfg"
  log=${cfg%.ini}.log
  if ! "$bin" sim --route "$route" --config "$cfg" > "$log" 2>&1; then
    if grep -q "NOT COMPLETED" "$log"; then
      # The route follower (driving on the estimate) gave up, not the
      # odometry: say so, with what the odometry measured meanwhile.
      printf "%-30s %-32s %s\n" "$name" "$mag" \
        "route not completed by the follower; $(awk '/^ATE/ {print "ATE " $2 " mm"}' "$log") over $(awk '/^route/ {print $6}' "$log") m driven"
    else
      printf "%-30s %-32s %s\n" "$name" "$mag" "sim failed: $(tail -1 "$log")"
    fi
    holds=0
    return
  fi
  awk -v name="$name" -v mag="$mag" '
    /^frames / { frames = $2; gsub(/[(,]/, "", $0); for (i = 1; i <= NF; ++i) { if ($i == "motion") nomo = $(i + 1); if ($i == "predicted") pred = $(i + 1) } }
    /^loop error/ { loop = $3 }
    /^ATE/ { ate = $2 }
    /^final yaw/ { yaw = $3 }
    /^ms\/frame/ { vo = $5 }
    END { printf "%-30s %-32s %7.3f %7.2f %7.2f %7d %7d %7.3f\n", name, mag, loop, ate, yaw, nomo, pred, vo;
          exit !(loop != "" && loop <= 0.5 && nomo == 0) }' "$log" && holds=1 || holds=0
}

header() {
  printf "%-30s %-32s %7s %7s %7s %7s %7s %7s\n" "condition" "magnitude" "loop%" "ATE mm" "yaw deg" \
    "no pose" "bridged" "VO ms"
}

echo "== suelo sim, route $route, one condition per row (configs and logs in $out)"
header
for r in "${rows[@]}"; do
  IFS='|' read -r name mag settings <<< "$r"
  [ -n "${ENVELOPE_ONLY:-}" ] && ! [[ $name =~ $ENVELOPE_ONLY ]] && continue
  run "$name" "$mag" "$settings"
done
[ -n "${ENVELOPE_ONLY:-}" ] && exit 0

echo
echo "== speed envelope (turn rate 400 deg/s per m/s, at most 360; exposure 2 ms; the"
echo "   motors' limits raised to match, reaching the speed in 0.25 s; 'peak' is what the"
echo "   robot really reached on the 25 cm sides)"
header
fastest=none
for v in 0.1 0.2 0.35 0.5 0.7 1.0; do
  read -r w wheel acc wacc < <(awk -v v="$v" 'BEGIN { w = 400 * v; if (w > 360) w = 360;
    printf "%.0f %.3f %.2f %.0f\n", w, 1.2 * (v + w * 3.14159 / 180 * 0.06), 4 * v, 4 * w }')
  run "speed" "$v m/s, $w deg/s" "[sim] route_speed_mps = $v; route_turn_rate_dps = $w; [motors] max_speed_mps = $v; max_turn_rate_dps = $w; max_wheel_speed_mps = $wheel; accel_mps2 = $acc; angular_accel_dps2 = $wacc"
  echo "    peak: $(awk '/^peak/ {print $2, $3, $4, $5}' "$log")"
  [ "$holds" = 1 ] && fastest="$v m/s" || break
done
echo "fastest speed at which tracking holds: $fastest"
