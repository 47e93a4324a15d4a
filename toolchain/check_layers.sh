#!/usr/bin/env bash
# make check-layers: every #include "..." must point to its own folder or to
# one the table below lets it use (README, Layout). Fails, naming the file,
# the line and the include, on any other: an include that points up.
set -euo pipefail
cd "$(dirname "$0")/.."

# folder: the folders it may include besides itself. A file belongs to the
# longest folder listed that holds it.
declare -A may=(
  [base]=""
  [vo]="base"
  [fusion]="base"
  [map]="vo base"
  [mosaic]="base"
  [protocol]="base"
  [hal]="base"
  [hal/linux]="hal base"
  [hal/emu]="hal base"
  [hal/sim]="hal/emu hal base"
  [hal/fake]="hal/linux hal/emu hal base"
  [drivers]="hal base"
  [dataset]="drivers hal base"
  [firmware/config]="hal base"
  [firmware/runtime]="hal base"
  [firmware/pipeline]="firmware/runtime drivers vo fusion hal base map"
  [firmware/mapping]="firmware/pipeline map vo base"
  [firmware/link]="firmware/runtime protocol drivers fusion hal base"
  [firmware/robot]="firmware/pipeline firmware/link firmware/runtime firmware/config protocol drivers vo fusion hal base map firmware/mapping"
  [station]="protocol hal/linux hal base"
  [app]="station firmware/robot firmware/pipeline firmware/link firmware/runtime firmware/config dataset protocol drivers hal/sim hal/emu hal/linux vo fusion hal base map firmware/mapping mosaic"
  [bench]="app station firmware/robot firmware/pipeline firmware/link firmware/runtime firmware/config dataset protocol drivers hal/sim hal/emu hal/linux vo fusion hal base map firmware/mapping mosaic"
  [tests]="*"
  [tools]="*"
)

room_of() {  # the longest listed folder holding $1, or nothing
  local d=${1%/*} best=""
  while [ "$d" != "$1" ] && [ -n "$d" ]; do
    if [ -n "${may[$d]+x}" ]; then best=$d; break; fi
    [ "${d%/*}" = "$d" ] && break
    d=${d%/*}
  done
  printf '%s' "$best"
}

bad=0 files=0
while IFS= read -r f; do
  from=$(room_of "$f")
  if [ -z "$from" ]; then
    echo "check-layers: $f: in no folder of the table (toolchain/check_layers.sh)" >&2; bad=1; continue
  fi
  files=$((files + 1))
  [ "${may[$from]}" = "*" ] && continue
  while IFS=: read -r line inc; do
    to=$(room_of "$inc")
    [ -z "$to" ] && { echo "check-layers: $f:$line: \"$inc\" is in no folder of the table" >&2; bad=1; continue; }
    [ "$to" = "$from" ] && continue
    case " ${may[$from]} " in *" $to "*) continue ;; esac
    echo "check-layers: $f:$line: $from/ may not include \"$inc\" ($to/)" >&2
    bad=1
  done < <(grep -n '^[[:space:]]*#[[:space:]]*include[[:space:]]*"' "$f" |
           sed 's/^\([0-9]*\):[^"]*"\([^"]*\)".*/\1:\2/' || true)
done < <(git ls-files --cached --others --exclude-standard '*.cpp' '*.h' | grep -v '^build/')

[ $bad -eq 0 ] && echo "check-layers: $files files, every include points down"
exit $bad
