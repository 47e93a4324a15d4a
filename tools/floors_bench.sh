#!/usr/bin/env bash
# Scores suelo on renders of real-floor kinds (polished tiles, faint marble,
# glare, joints; issue 23) side by side with the OpenCV peers on the same
# frames. Developer tool, not a test: it needs ../shared and Debian's
# python3-opencv, python3-numpy, python3-skimage.
#   tools/floors_bench.sh [--config FILE] [--suelo BIN] [--datasets DIR] [--render|--render-only] [NAME...]
# NAME is a row of the table below (rendered in DIR, default /tmp/suelo-floors)
# or the path of any ASL dataset. --render renders the missing rows first (one
# at a time, niced; minutes each); --render-only stops after rendering. Peers' trajectories are cached in
# DATASET.peers/ beside each dataset, so a rerun replays only suelo. Prints a
# markdown table (cells: loop % / ATE mm / final yaw deg) and how many renders
# meet every goal: ATE <= best peer's, loop <= 0.5 %, |yaw| <= 0.5 deg and
# <= the gyro alone's, a pose for every frame.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
shared=${SUELO_SHARED:-$top/../shared}
py=/usr/bin/python3
datasets=/tmp/suelo-floors
suelo=$top/build/host/suelo
config=()
render=0
names=()

# name | make_dataset.py options. Seeds 41 and up: held out from tuning.
# square-concrete is a 1.00 m square, triangle-plastic a 1.02 m triangle.
TILES='--set texture=marble --set contrast=1.0 --set grout=[200,3,0.5] --set specular=40'
MARBLE='--set texture=marble --set contrast=1.0'
read -r -d '' TABLE <<EOF || true
tiles90-sq-s41|--preset square-concrete $TILES --set seed=41
tiles30-sq-s42|--preset square-concrete $TILES --set cam_fps=30 --set seed=42
marble30-sq-s43|--preset square-concrete $MARBLE --set cam_fps=30 --set seed=43
glare30-sq-s44|--preset square-concrete $MARBLE --set specular=60 --set cam_fps=30 --set seed=44
joints30-sq-s45|--preset square-concrete $MARBLE --set grout=[150,2,0.6] --set cam_fps=30 --set seed=45
tiles30-tri-s46|--preset triangle-plastic $TILES --set cam_fps=30 --set seed=46
marble30-tri-s47|--preset triangle-plastic $MARBLE --set cam_fps=30 --set seed=47
glare30-tri-s48|--preset triangle-plastic $MARBLE --set specular=60 --set cam_fps=30 --set seed=48
joints30-tri-s49|--preset triangle-plastic $MARBLE --set grout=[150,2,0.6] --set cam_fps=30 --set seed=49
tiles90-tri-s50|--preset triangle-plastic $TILES --set seed=50
tiles30-sq-s51|--preset square-concrete $TILES --set cam_fps=30 --set seed=51
marble30-sq-s52|--preset square-concrete $MARBLE --set cam_fps=30 --set seed=52
glare30-sq-s53|--preset square-concrete $MARBLE --set specular=60 --set cam_fps=30 --set seed=53
joints30-sq-s54|--preset square-concrete $MARBLE --set grout=[150,2,0.6] --set cam_fps=30 --set seed=54
tiles30-tri-s55|--preset triangle-plastic $TILES --set cam_fps=30 --set seed=55
marble30-tri-s56|--preset triangle-plastic $MARBLE --set cam_fps=30 --set seed=56
glare30-tri-s57|--preset triangle-plastic $MARBLE --set specular=60 --set cam_fps=30 --set seed=57
joints30-tri-s58|--preset triangle-plastic $MARBLE --set grout=[150,2,0.6] --set cam_fps=30 --set seed=58
tiles90-sq-s59|--preset square-concrete $TILES --set seed=59
tiles90-tri-s60|--preset triangle-plastic $TILES --set seed=60
EOF

while [ $# -gt 0 ]; do
  case $1 in
    --config) config=(--config "$2"); shift 2 ;;
    --suelo) suelo=$2; shift 2 ;;
    --datasets) datasets=$2; shift 2 ;;
    --render) render=1; shift ;;
    --render-only) render=2; shift ;;
    -h|--help) sed -n '2,13p' "$0"; exit 0 ;;
    *) names+=("$1"); shift ;;
  esac
done
[ -x "$suelo" ] || { echo "no suelo binary $suelo (make host)" >&2; exit 1; }
[ -f "$shared/tools/make_dataset.py" ] || { echo "no $shared/tools/make_dataset.py" >&2; exit 1; }
[ ${#names[@]} -gt 0 ] || mapfile -t names < <(cut -d'|' -f1 <<<"$TABLE")
mkdir -p "$datasets"

options_of() { awk -F'|' -v n="$1" '$1 == n {print $2}' <<<"$TABLE"; }
path_of() { case $1 in */*) echo "${1%/}" ;; *) echo "$datasets/$1" ;; esac; }

render_one() { # name
  local ds opts
  ds=$(path_of "$1")
  [ -f "$ds/mav0/cam0/data.csv" ] && return 0
  opts=$(options_of "$1")
  [ -n "$opts" ] || { echo "$1: not rendered and not in the table" >&2; return 1; }
  echo "$(date +%T) rendering $1 ..." >&2
  rm -rf "$ds.tmp"
  # shellcheck disable=SC2086
  nice "$py" "$shared/tools/make_dataset.py" $opts --set supersample=1 --out "$ds.tmp" >"$ds.render.log" 2>&1
  mv "$ds.tmp" "$ds"
  echo "$(date +%T) rendered $1: $("$py" -c "import json; print('%.2f m' % json.load(open('$ds/circuit.json'))['distance_m'])")" >&2
}

score() { # dataset trajectory -> "loop ate yaw rows" (or "- - - 0")
  local rows
  [ -s "$2" ] || { echo "- - - 0"; return; }
  rows=$(grep -vc '^#' "$2" || true)
  "$py" "$shared/tools/evaluate.py" "$1" "$2" --json 2>/dev/null |
    "$py" -c "import json,sys; d=json.load(sys.stdin); print('%.3f %.2f %.2f' % (d['loop_error_pct'], d['ate_rmse_mm'], d['yaw_final_deg']), $rows)" ||
    echo "- - - $rows"
}

gyro_ini=$(mktemp /tmp/floors-gyro.XXXXXX.ini)
work=$(mktemp -d /tmp/floors-run.XXXXXX)
trap 'rm -rf "$gyro_ini" "$work"' EXIT
printf '[fusion]\nmode = gyro\n' >"$gyro_ini"

bench_one() { # name -> one table row on stdout
  local ds cache m frames s v g row
  ds=$(path_of "$1")
  cache=$ds.peers
  mkdir -p "$cache"
  frames=$(grep -vc '^#' "$ds/mav0/cam0/data.csv")
  for m in lk lk-gyro phasecorr; do
    [ -s "$cache/$m.tum" ] || "$py" "$shared/tools/peers/opencv_flow.py" "$ds" "$m" "$cache/$m.tum" >"$cache/$m.log" 2>&1 || true
  done
  "$suelo" replay "$ds" --trajectory "$work/s.tum" "${config[@]}" >/dev/null 2>&1 || true
  "$suelo" replay "$ds" --trajectory "$work/v.tum" "${config[@]}" --vision-only >/dev/null 2>&1 || true
  "$suelo" replay "$ds" --trajectory "$work/g.tum" --config "$gyro_ini" >/dev/null 2>&1 || true
  s=$(score "$ds" "$work/s.tum"); v=$(score "$ds" "$work/v.tum"); g=$(score "$ds" "$work/g.tum")
  row="$(basename "$ds") $frames $s $v"
  for m in lk lk-gyro phasecorr; do row="$row $(score "$ds" "$cache/$m.tum")"; done
  echo "$row $g"
}

if [ $render != 0 ]; then
  for n in "${names[@]}"; do render_one "$n" || true; done
  [ $render = 1 ] || exit 0
fi
echo "| render | suelo | suelo vision-only | lk | lk-gyro | phasecorr | gyro alone | verdict |"
echo "|---|---|---|---|---|---|---|---|"
for n in "${names[@]}"; do
  ds=$(path_of "$n")
  [ -f "$ds/mav0/cam0/data.csv" ] || { echo "$n: not rendered (--render)" >&2; continue; }
  bench_one "$n"
done | "$py" -c '
import sys
def cell(q): return "fail" if q[0] == "-" else "%s / %s / %s" % tuple(q[:3])
ok = total = 0
for line in sys.stdin:
    f = line.split(); name, frames = f[0], int(f[1]); q = [f[2 + 4 * i: 6 + 4 * i] for i in range(6)]
    s, v, lk, lkg, pc, g = q
    total += 1
    why = []
    if s[0] == "-": why.append("no score")
    else:
        peers = [float(p[1]) for p in (lk, lkg, pc) if p[0] != "-"]
        if peers and float(s[1]) > min(peers): why.append("ATE > %.2f" % min(peers))
        if float(s[0]) > 0.5: why.append("loop")
        if abs(float(s[2])) > 0.5: why.append("yaw")
        if g[0] != "-" and abs(float(s[2])) > abs(float(g[2])): why.append("yaw > gyro")
    if int(s[3]) != frames: why.append("%s of %d poses" % (s[3], frames))
    ok += not why
    print("| %s | %s | %s | %s | %s | %s | %s | %s |" % (name, *map(cell, q), "ok" if not why else ", ".join(why)))
print("\n%d of %d renders meet every goal" % (ok, total))
'
