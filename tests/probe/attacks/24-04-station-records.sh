# Issue 24 item 4's class, found again by review: `suelo station
# --record-tum FIFO` hung for ever (deaf to --duration and SIGTERM), and a
# symlink was written through. Refused before the start now, and a planted
# symlink is replaced, its target left whole.
source "$PROBE_LIB"
mkfifo fifo
expect_refused "$SUELO" station --listen 127.0.0.1:0 --http 127.0.0.1:0 --duration 2 --record-tum fifo
grep -q "a FIFO" "$WORK/err" || fail "refused without the reason: $(cat "$WORK/err")"
[ -p fifo ] || fail "the FIFO was replaced"
expect_refused "$SUELO" station --listen 127.0.0.1:0 --http 127.0.0.1:0 --duration 2 --record-status fifo
echo keep >victim
ln -s victim link
run_bounded 30 "$SUELO" station --listen 127.0.0.1:0 --http 127.0.0.1:0 --duration 1 --record-tum link \
  >out 2>err || fail "station with a symlink as --record-tum: $(tail -2 err)"
[ "$(cat victim)" = keep ] || fail "the symlink's target was written through"
[ -f link ] && [ ! -L link ] || fail "the recording is not where it was asked"
echo "FIFO refused, symlink replaced, its target kept"
