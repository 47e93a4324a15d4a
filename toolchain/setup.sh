#!/usr/bin/env bash
# Installs everything a fresh Debian bookworm machine needs to build and test
# suelo, host and armhf. Idempotent: does nothing when all is already there.
#   toolchain/setup.sh          everything (make test, make arm, the benches)
#   toolchain/setup.sh host     the host build alone (make demo, make host):
#                               a newcomer's first command waits for no more
set -euo pipefail
profile=${1:-all}

# The host build: the firmware, the simulator, the station, the host tests.
build_pkgs=(make g++ pkg-config file
            libturbojpeg0-dev libgpiod-dev libinih-dev libcmocka-dev
            libeigen3-dev nettle-dev libpng-dev zlib1g-dev
            libwebsockets-dev nlohmann-json3-dev
            libopencv-dev)  # suelo calibrate --squares (host builds only; the ARM robot binary never) and bench_orb
# The rest of make test and make arm: the cross build and qemu, the
# station's browser test, the fuzz targets, bench_orb.
test_pkgs=(qemu-user-static clang-format
           g++-arm-linux-gnueabihf libc6-dev-armhf-cross chromium
           clang-14 libclang-rt-14-dev llvm-14  # the fuzz targets: clang, libFuzzer, llvm-symbolizer
           qemu-system-arm cpio kmod)  # make test-kernel: the VM, its initramfs, depmod/modprobe
arm_pkgs=(busybox-static:armhf  # make test-kernel: the VM's shell and tools
          libc6:armhf libstdc++6:armhf libturbojpeg0-dev:armhf libgpiod-dev:armhf libinih-dev:armhf
          libcmocka-dev:armhf nettle-dev:armhf libpng-dev:armhf zlib1g-dev:armhf)
case $profile in
  host) host_pkgs=("${build_pkgs[@]}"); arm_pkgs=() ;;
  all) host_pkgs=("${build_pkgs[@]}" "${test_pkgs[@]}") ;;
  *) echo "toolchain/setup.sh: unknown profile '$profile' (host or all)" >&2; exit 2 ;;
esac

# node-mavlink, the independent decoder the MAVLink test checks against, and
# puppeteer-core, which drives Debian's chromium in the station's test.
install_node_mavlink() {
  local dir; dir=$(cd "$(dirname "$0")/.." && pwd)/tests/node
  [ -f "$dir/node_modules/node-mavlink/package.json" ] &&
    [ -f "$dir/node_modules/puppeteer-core/package.json" ] && return 0
  echo "toolchain: installing node-mavlink and puppeteer-core into tests/node"
  (cd "$dir" && npm install --no-audit --no-fund --loglevel=error >/dev/null)
}

if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  host_pkgs+=(nodejs npm)
fi

missing=()
for p in "${host_pkgs[@]}" "${arm_pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' \
    || missing+=("$p")
done
# make test-kernel's kernel: linux-image-armmp:armhf extracted (dpkg -x), not
# installed, under /var/cache/suelo/kernel (tests/kernel/kernel_tree.sh).
install_test_kernel() {
  bash "$(dirname "$0")/../tests/kernel/kernel_tree.sh" install >/dev/null
}

if [ ${#missing[@]} -eq 0 ]; then
  [ "$profile" = host ] || { install_node_mavlink; install_test_kernel; }
  echo "toolchain: all packages present"
  exit 0
fi

SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO=sudo
echo "toolchain: installing ${missing[*]}"
if [ ${#arm_pkgs[@]} -gt 0 ] && ! dpkg --print-foreign-architectures | grep -qx armhf; then
  $SUDO dpkg --add-architecture armhf
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
[ "$profile" = host ] || { install_node_mavlink; install_test_kernel; }
echo "toolchain: done"
