#!/usr/bin/env bash
# Builds the kernel test's initramfs: busybox (busybox-static:armhf), the
# modules the test loads and their dependencies (modprobe --show-depends on
# the depmod'ed tree), the robot's static binary, the test's static ARM
# helpers, and the files the test feeds in.
#   build_initramfs.sh OUT.cpio.gz KERNEL_TREE STAGE_DIR
# STAGE_DIR's contents are copied to the image's /test (the helpers, the
# frames, the configuration); tests/kernel/init.sh becomes /init.
set -euo pipefail
out=$1 tree=$2 stage=$3
here=$(cd "$(dirname "$0")" && pwd)
ver=$(ls "$tree/lib/modules")
busybox=/bin/busybox
file -b "$busybox" | grep -q 'ARM.*statically linked' ||
  { echo "build_initramfs: $busybox is not busybox-static:armhf" >&2; exit 1; }

# The drivers the test talks to; the rest comes in as their dependencies.
modules=(vivid dummy_hcd libcomposite usb_f_acm cdc-acm i2c-dev gadgetfs i2c-diolan-u2c)

root=$(mktemp -d)
trap 'rm -rf "$root"' EXIT
mkdir -p "$root"/{bin,sbin,dev,proc,sys,tmp,mnt,lib/modules,test}
cp "$busybox" "$root/bin/busybox"
ln -s busybox "$root/bin/sh"
# One insmod line per module, dependencies first, each module once.
: > "$root/lib/modules/load.list"
for m in "${modules[@]}"; do
  modprobe -d "$tree" -S "$ver" --show-depends "$m" | while read -r kind path params; do
    [ "$kind" = insmod ] || continue
    name=$(basename "$path")
    grep -qx "$name" "$root/lib/modules/load.list" && continue
    cp "$path" "$root/lib/modules/$name"
    echo "$name" >> "$root/lib/modules/load.list"
  done
done
cp "$here/init.sh" "$root/init"
chmod 755 "$root/init"
cp -a "$stage/." "$root/test/"
(cd "$root" && find . | LC_ALL=C sort | cpio -o -H newc --quiet -R 0:0) | gzip -1 > "$out"
