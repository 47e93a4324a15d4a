#!/usr/bin/env bash
# Scores suelo on the ../shared evaluation presets, side by side with the
# numbers PEERS.md gives. Developer tool, not a test: it needs ../shared and
# Debian's python3-opencv, python3-numpy, python3-skimage.
#   tools/eval_shared.sh [--config FILE] [--datasets DIR] [PRESET...]
# Renders any missing preset into DIR (default /tmp/suelo-shared, a few
# minutes each), replays it with build/host/suelo, and prints one line per
# preset: loop error %, ATE mm, final yaw deg, replay frames/s.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
shared=${SUELO_SHARED:-$top/../shared}
datasets=/tmp/suelo-shared
config=()
presets=()
while [ $# -gt 0 ]; do
  case $1 in
    --config) config=(--config "$2"); shift 2 ;;
    --datasets) datasets=$2; shift 2 ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    *) presets+=("$1"); shift ;;
  esac
done
[ ${#presets[@]} -gt 0 ] || presets=(rect-newsprint trapezoid-newsprint square-concrete triangle-concrete triangle-plastic)
[ -x "$top/build/host/suelo" ] || { echo "build first: make" >&2; exit 1; }
[ -f "$shared/tools/make_dataset.py" ] || { echo "no $shared/tools/make_dataset.py" >&2; exit 1; }
mkdir -p "$datasets"
printf '%-22s %8s %8s %8s %9s\n' preset loop_% ate_mm yaw_deg frames/s
for p in "${presets[@]}"; do
  ds=$datasets/$p
  if [ ! -f "$ds/mav0/cam0/data.csv" ]; then
    echo "rendering $p into $ds ..." >&2
    /usr/bin/python3 "$shared/tools/make_dataset.py" --preset "$p" --out "$ds" >/dev/null
  fi
  out=$datasets/$p.suelo.tum
  fps=$("$top/build/host/suelo" replay "$ds" --trajectory "$out" "${config[@]}" 2>/dev/null |
        awk '/^frames\/s/ {print $2}')
  /usr/bin/python3 "$shared/tools/evaluate.py" "$ds" "$out" --json |
    /usr/bin/python3 -c "import json,sys; d=json.load(sys.stdin); print('%-22s %8.3f %8.2f %8.2f %9s' % ('$p', d['loop_error_pct'], d['ate_rmse_mm'], d['yaw_final_deg'], '$fps'))"
done
