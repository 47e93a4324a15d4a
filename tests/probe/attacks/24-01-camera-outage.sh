# Issue 24 item 1: a camera outage longer than the IMU ring (~5 s) lost the
# heading silently (-89 deg, "degraded 0 frames"). A recording with its
# camera rows removed for 6 s across a turn must end within a degree of the
# truth's heading and name the gap.
source "$PROBE_LIB"
make_recording rec 10
python3 - <<'PY'
import os, shutil
shutil.copytree('rec', 'gap', symlinks=True, ignore=shutil.ignore_patterns('data'))
os.rmdir('gap/mav0/cam0/data') if os.path.isdir('gap/mav0/cam0/data') else None
os.symlink(os.path.abspath('rec/mav0/cam0/data'), 'gap/mav0/cam0/data')
rows = open('rec/mav0/cam0/data.csv').read().splitlines()
t0 = int(rows[1].split(',')[0])
keep = [rows[0]] + [r for r in rows[1:] if not 3.0 <= (int(r.split(',')[0]) - t0) * 1e-9 < 9.0]
open('gap/mav0/cam0/data.csv', 'w').write('\n'.join(keep) + '\n')
PY
run_bounded "$PROBE_TIMEOUT" "$SUELO" replay gap --trajectory gap.tum >out 2>err || fail "replay failed: $(tail -3 err)"
grep -q "^camera gaps   1, the longest 6\." out || fail "the summary does not name the 6 s gap: $(grep 'camera gaps' out)"
e=$(final_yaw_error gap.tum rec)
abs_below "$e" 1.0 || fail "final yaw error $e deg after the outage"
echo "final yaw error $e deg; $(grep 'camera gaps' out)"
