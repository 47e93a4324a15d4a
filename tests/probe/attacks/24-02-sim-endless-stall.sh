# Issue 24 item 2: `suelo sim` hung at 100 % CPU, deaf to SIGTERM, when
# sim.stall_s >= sim.stall_every_s. Refused now; and a run with long stalls
# still ends promptly on SIGTERM.
source "$PROBE_LIB"
printf '[sim]\nstall_every_s = 2\nstall_s = 2\n' >endless.conf
expect_refused "$SUELO" sim --route rect --duration 5 --config endless.conf
grep -q "sim.stall_s" "$WORK/err" || fail "refused without naming sim.stall_s: $(cat "$WORK/err")"
printf '[sim]\nstall_every_s = 2\nstall_s = 1.8\n' >long.conf
"$SUELO" sim --route rect --duration 60 --config long.conf >/dev/null 2>&1 &
pid=$!
sleep 4
kill -TERM $pid
for i in $(seq 50); do kill -0 $pid 2>/dev/null || break; sleep 0.2; done
if kill -0 $pid 2>/dev/null; then kill -KILL $pid; fail "suelo sim ignored SIGTERM for 10 s"; fi
wait $pid; echo "sim with 1.8 s stalls ended on SIGTERM, rc $?"
# And in a stall the robot waits: it does not drive its route blind (the
# review saw it end 1.1 m off on a 0.64 m route with frames 1 in 10).
printf '[sim]\nstall_every_s = 3\nstall_s = 2.5\n' >blind.conf
run_bounded 120 "$SUELO" sim --route rect --duration 6 --config blind.conf --truth truth.tum >/dev/null 2>err ||
  fail "sim with a 2.5 s stall: $(tail -2 err)"
python3 - <<'PY' || fail "the robot drove in the camera's outage"
import math, sys
rows = [list(map(float, l.split())) for l in open('truth.tum') if l.strip() and not l.startswith('#')]
t0 = rows[0][0]
# The truth is kept per frame: the last before the outage, the first after.
before = [r for r in rows if r[0] - t0 < 3.0][-1]
after = [r for r in rows if r[0] - t0 > 5.4][0]
moved = math.hypot(after[1] - before[1], after[2] - before[2])
print('moved %.1f mm across the %.2f s outage' % (moved * 1e3, after[0] - before[0]))
sys.exit(0 if moved < 0.030 else 1)  # the ramp down: ~9 mm; blind: ~125 mm
PY
