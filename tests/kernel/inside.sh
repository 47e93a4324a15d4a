#!/bin/sh
# busybox ash, without set -e on purpose: every check must report its
# failure as a KT: line and the machine must still power off.
# The checks inside the VM (run by tests/kernel/init.sh as /test/inside.sh).
# Each prints "KT: pass|fail <name> <detail>" lines; tests/kernel/run.sh
# reads them off the console.
cd /test || exit 1
# KT_PARTS (run.sh passes it through the kernel's command line): the
# sections to run (run.sh's default: all but run).
part() { case ",${KT_PARTS:-camera,serial,gpio,i2c}," in *",$1,"*) return 0 ;; esac; return 1; }

wait_for() {  # PATH [TENTHS]: until the device node exists
  i=0
  while [ ! -e "$1" ] && [ $i -lt "${2:-50}" ]; do sleep 0.1; i=$((i + 1)); done
  [ -e "$1" ]
}

# vivid with node_types=0x101: video0 is its capture node, video1 its output.
if ! part camera; then
  :
elif wait_for /dev/video1; then
  ./kt_camera dataset /dev/video0 /dev/video1 || echo "KT: fail camera kt_camera exited $?"
else
  echo "KT: fail camera no /dev/video1 (vivid did not load)"
fi

# The ACM pair: the gadget's end and, once dummy_hcd's host side has
# enumerated it, cdc-acm's.
if ! part serial; then
  :
elif wait_for /dev/ttyGS0 && wait_for /dev/ttyACM0; then
  ./kt_link /dev/ttyGS0 /dev/ttyACM0 || echo "KT: fail serial kt_link exited $?"
else
  echo "KT: fail serial no /dev/ttyGS0 + /dev/ttyACM0 (the ACM gadget did not bind)"
fi

# The PL061: lines 0, 1, 2, 4, 5, 6 as the motor driver's IN1..IN4, ENA, ENB.
if ! part gpio; then
  :
elif wait_for /dev/gpiochip0; then
  ./kt_gpio gpiochip0 ./suelo motors.conf || echo "KT: fail gpio kt_gpio exited $?"
else
  echo "KT: fail gpio no /dev/gpiochip0"
fi

# The IMU's bus: the chips' emulators behind i2c-diolan-u2c, served by
# kt_i2c_gadget through gadgetfs (bulk endpoints) on dummy_hcd's second
# controller.
mkdir -p /dev/gadget
mount -t gadgetfs gadgetfs /dev/gadget
gadget=$(ls /dev/gadget/ | head -n 1)
# The driver's probe gives up when one answer takes over 100 ms (qemu
# descheduled at boot): then the gadget is closed (the device unplugs) and
# started again, at most three times.
attempt=1
while :; do
  ./kt_i2c_gadget "/dev/gadget/$gadget" 2>> /tmp/gadget.err &
  gadget_pid=$!
  wait_for /dev/i2c-0 150 && break
  [ $attempt -ge 3 ] && break
  kill $gadget_pid
  wait $gadget_pid 2>/dev/null
  attempt=$((attempt + 1))
  sleep 1
done
if [ -e /dev/i2c-0 ]; then
  echo "KT: pass imu-adapter /dev/i2c-0: $(cat /sys/class/i2c-dev/i2c-0/name) (probe attempts: $attempt)"
else
  echo "KT: fail imu-adapter no /dev/i2c-0 after $attempt attempts (gadget: $(cat /tmp/gadget.err))"
fi
part i2c && { ./kt_i2c /dev/i2c-0 "${KT_I2C_READS:-200}" || echo "KT: fail i2c kt_i2c exited $?"; }
sed 's/^/KT: info gadget: /' /tmp/gadget.err | tail -n 12
dmesg | grep -i -E 'diolan|i2c' | tail -n 5 | sed 's/^/KT: info dmesg: /'

# suelo run, the robot binary, on all of them: vivid fed the dataset once
# (its first frame for 6 s while the IMU calibrates, then each frame 3 times
# at 90 Hz), the IMU on the bus above, the motors, the ACM link. The poses
# come out on the station's end (kt_link --listen) and in --trajectory.
if part run && [ -e /dev/i2c-0 ]; then
  ./kt_camera --feed 17 --once 6 3 dataset /dev/video0 /dev/video1 > /tmp/feed.out 2>&1 &
  feed=$!
  # The firmware must open the capture node after the feeder has set the
  # loop's timings (it decodes the dataset first).
  i=0
  while ! grep -q 'camera-setup' /tmp/feed.out && [ $i -lt 300 ]; do sleep 0.1; i=$((i + 1)); done
  ./kt_link --listen /dev/ttyACM0 15 > /tmp/odom.out 2>&1 &
  listen=$!
  echo "KT: info run: starting"
  # Its messages as they come; a run that does not stop is killed at 60 s.
  (timeout -s KILL 60 ./suelo run --config run.conf --duration 14 --trajectory /tmp/run.tum 2>&1
   echo "rc=$?" > /tmp/run.rc) | sed 's/^/KT: info run: /'
  rc=$(sed -n 's/^rc=//p' /tmp/run.rc)
  [ "$rc" = 0 ] && echo "KT: pass run-exit suelo run exited 0" || echo "KT: fail run-exit suelo run exited $rc"
  wait $listen
  wait $feed
  grep -h '^KT: ' /tmp/odom.out /tmp/feed.out
  sed 's/^/KT: traj /' /tmp/run.tum
fi
