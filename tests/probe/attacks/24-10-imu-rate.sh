# Issue 24 item 10: an IMU faster than 100 Hz quietly degraded the heading
# (-1.90 deg at 10 kHz where 100 Hz gave -0.02). The same recording with its
# IMU resampled to 10 kHz must end within 0.1 deg of the 100 Hz heading.
source "$PROBE_LIB"
make_recording rec 6
python3 - <<'PY'
import os, shutil
shutil.copytree('rec', 'fast', symlinks=True, ignore=shutil.ignore_patterns('data'))
if os.path.isdir('fast/mav0/cam0/data'): os.rmdir('fast/mav0/cam0/data')
os.symlink(os.path.abspath('rec/mav0/cam0/data'), 'fast/mav0/cam0/data')
lines = open('rec/mav0/imu0/data.csv').read().splitlines()
rows = [[float(x) for x in l.split(',')] for l in lines[1:]]
out = [lines[0]]
t, j = rows[0][0], 0
while t <= rows[-1][0]:
    while rows[j + 1][0] < t: j += 1
    a, b = rows[j], rows[j + 1]
    f = (t - a[0]) / (b[0] - a[0])
    out.append('%d,' % round(t) + ','.join('%.17g' % (a[k] + f * (b[k] - a[k])) for k in range(1, 7)))
    t += 1e5
open('fast/mav0/imu0/data.csv', 'w').write('\n'.join(out) + '\n')
PY
run_bounded "$PROBE_TIMEOUT" "$SUELO" replay rec --trajectory slow.tum >/dev/null 2>err || fail "replay: $(tail -2 err)"
run_bounded "$PROBE_TIMEOUT" "$SUELO" replay fast --trajectory fast.tum >/dev/null 2>err || fail "replay at 10 kHz: $(tail -2 err)"
a=$(final_yaw_error slow.tum rec); b=$(final_yaw_error fast.tum rec)
d=$(python3 -c "print('%.3f' % ($b - $a))")
abs_below "$d" 0.1 || fail "10 kHz ends $d deg from 100 Hz ($b vs $a)"
echo "final yaw error 100 Hz $a deg, 10 kHz $b deg"
