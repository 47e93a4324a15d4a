# Issue 24 item 9: `suelo sweep` took any grid (161 k cells: 100 s before
# the first replay) and left its replays running when killed.
source "$PROBE_LIB"
make_recording rec 6
v=$(seq -s, 8 2 48)  # 21 values
start=$(date +%s)
expect_refused "$SUELO" sweep rec --set vo.patch_size=$v --set vo.max_patches=$v --set vo.min_edge_pixels=$v
[ $(( $(date +%s) - start )) -le 5 ] || fail "a 9261-cell grid took more than 5 s to refuse"
grep -q "5000 replays" "$WORK/err" || fail "no reason given: $(cat "$WORK/err")"
"$SUELO" sweep rec --set vo.patch_size=16,18,20,22,24,26,28,30 -j 2 >sweep.out 2>&1 &
pid=$!
kids=""
for i in $(seq 100); do  # the first replays, as soon as they run
  kids=$(pgrep -P $pid || true)
  [ -n "$kids" ] && break
  kill -0 $pid 2>/dev/null || fail "the sweep ended before any replay was seen: $(tail -3 sweep.out)"
  sleep 0.1
done
[ -n "$kids" ] || { kill -KILL $pid; fail "no replay child seen to kill"; }
sleep 1
kill -KILL $pid
sleep 1
for k in $kids; do
  st=$(awk '{print $3}' /proc/$k/stat 2>/dev/null || echo gone)
  case $st in gone|Z|X) ;; *) kill -KILL $k; fail "replay $k still running ($st) after its sweep was killed";; esac
done
echo "killed sweep left none of its replays ($kids) running"
