# Issue 24 item 2: `suelo sim` hung at 100 % CPU, deaf to SIGTERM, when
# sim.stall_s >= sim.stall_every_s. Refused now; and a run with long stalls
# still ends promptly on SIGTERM.
source "$PROBE_LIB"
printf '[sim]\nstall_every_s = 2\nstall_s = 2\n' >endless.conf
expect_refused "$SUELO" sim --route rect --duration 5 --config endless.conf
grep -q "sim.stall_s" "$WORK/err" || fail "refused without naming sim.stall_s: $(cat "$WORK/err")"
printf '[sim]\nstall_every_s = 2\nstall_s = 1.9\n' >long.conf
"$SUELO" sim --route rect --duration 60 --config long.conf >/dev/null 2>&1 &
pid=$!
sleep 4
kill -TERM $pid
for i in $(seq 50); do kill -0 $pid 2>/dev/null || break; sleep 0.2; done
if kill -0 $pid 2>/dev/null; then kill -KILL $pid; fail "suelo sim ignored SIGTERM for 10 s"; fi
wait $pid; echo "sim with 1.9 s stalls ended on SIGTERM, rc $?"
