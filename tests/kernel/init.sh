#!/bin/sh
# busybox ash, without set -e on purpose: every check must report its
# failure as a KT: line and the machine must still power off.
# /init of the kernel test's initramfs (tests/kernel/build_initramfs.sh): the
# file systems, the modules in dependency order, the USB gadgets, then
# /test/inside.sh; every result goes to the console as a "KT:" line for
# tests/kernel/run.sh to read, and the machine powers off.
/bin/busybox --install -s /bin
export PATH=/bin:/sbin
mount -t proc proc /proc
mount -t sysfs sysfs /sys
mount -t devtmpfs devtmpfs /dev
mount -t tmpfs tmpfs /tmp
mount -t debugfs debugfs /sys/kernel/debug
ip link set lo up
ip addr add 127.0.0.1/8 dev lo 2>/dev/null

params() {
  case $1 in
    # A video capture node and a video output node (vivid's node_types bits 0 and 8).
    vivid.ko) echo "n_devs=1 node_types=0x101" ;;
    # Two UDCs: the ACM gadget's and the IMU bridge's (gadgetfs, bulk).
    dummy_hcd.ko) echo "num=2" ;;
  esac
}
while read -r m; do
  # shellcheck disable=SC2046
  insmod "/lib/modules/$m" $(params "$m") || echo "KT: fail boot insmod $m"
done < /lib/modules/load.list
echo "KT: info modules loaded"
# configfs is a module here, loaded as libcomposite's dependency.
mount -t configfs configfs /sys/kernel/config

# The ACM gadget on dummy_hcd: /dev/ttyGS0 is the gadget's end, /dev/ttyACM0
# the host's (cdc-acm).
g=/sys/kernel/config/usb_gadget/acm
mkdir -p $g/strings/0x409 $g/configs/c.1 $g/functions/acm.0
echo 0x1d6b > $g/idVendor
echo 0x0104 > $g/idProduct
echo suelo > $g/strings/0x409/manufacturer
echo kernel-test > $g/strings/0x409/product
ln -s $g/functions/acm.0 $g/configs/c.1/
echo dummy_udc.0 > $g/UDC || echo "KT: fail boot binding the ACM gadget to dummy_udc.0"

sh /test/inside.sh 2>&1
echo "KT: done"
sync
poweroff -f
