#!/bin/bash
# Installs suelo onto a mounted SD-card root file system:
#   toolchain/deploy.sh SDROOT [ARM_BINARY [HOST_SUELO]]
# HOST_SUELO is a suelo this machine can run (default build/host/suelo; a
# command line such as "qemu-arm-static -L / build/armhf/suelo" works too):
# it writes the default configuration. make deploy SDROOT=... builds both
# binaries first and calls this.
#   SDROOT/usr/local/bin/suelo                 the static ARM binary
#   SDROOT/etc/suelo/suelo.conf                the default configuration (an
#                                              existing one is kept; the new
#                                              default goes to suelo.conf.dist)
#   SDROOT/etc/systemd/system/suelo.service    the service, enabled
#   SDROOT/usr/lib/sysusers.d/suelo.conf       user suelo and its groups
#   SDROOT/etc/udev/rules.d/60-suelo.rules     device permissions for the groups
set -euo pipefail

die() { echo "deploy: $*" >&2; exit 1; }

[ $# -ge 1 ] || die "usage: toolchain/deploy.sh SDROOT [ARM_BINARY [HOST_SUELO]]"
root=${1%/}
bin=${2:-build/armhf/suelo}
host=${3:-build/host/suelo}
here=$(cd "$(dirname "$0")" && pwd)

[ -n "$root" ] && [ "$root" != "/" ] || die "SDROOT must be a mounted SD card's root file system, not '/'"
[ -d "$root" ] || die "$root: no such directory (mount the SD card's root partition and pass its mount point)"
[ -d "$root/etc" ] && [ -d "$root/usr" ] || die "$root: does not look like a root file system (no etc/ and usr/)"
[ -f "$bin" ] || die "$bin: no such file (make arm builds it)"
read -ra host_cmd <<< "$host"
command -v "${host_cmd[0]}" >/dev/null || die "$host: no such program (make builds it)"
desc=$(file -b "$bin")
case "$desc" in
    *"ELF 32-bit"*ARM*"statically linked"*) ;;
    *) die "$bin is not the robot's static ARM binary: $desc" ;;
esac

echo "deploy: installing into $root"
install -D -m 0755 "$bin" "$root/usr/local/bin/suelo"
echo "  usr/local/bin/suelo"
mkdir -p "$root/etc/suelo"
conf="$root/etc/suelo/suelo.conf"
if [ -e "$conf" ]; then
    "${host_cmd[@]}" config --print > "$conf.dist"
    echo "  etc/suelo/suelo.conf kept (yours); the new default is etc/suelo/suelo.conf.dist"
else
    "${host_cmd[@]}" config --print > "$conf"
    chmod 0644 "$conf"
    echo "  etc/suelo/suelo.conf"
fi
install -D -m 0644 "$here/deploy/suelo.service" "$root/etc/systemd/system/suelo.service"
mkdir -p "$root/etc/systemd/system/multi-user.target.wants"
ln -sfn ../suelo.service "$root/etc/systemd/system/multi-user.target.wants/suelo.service"
echo "  etc/systemd/system/suelo.service (enabled)"
install -D -m 0644 "$here/deploy/sysusers.conf" "$root/usr/lib/sysusers.d/suelo.conf"
echo "  usr/lib/sysusers.d/suelo.conf"
install -D -m 0644 "$here/deploy/60-suelo.rules" "$root/etc/udev/rules.d/60-suelo.rules"
echo "  etc/udev/rules.d/60-suelo.rules"
sync
echo "deploy: done. On the robot's first boot the service starts; edit /etc/suelo/suelo.conf"
echo "        (motors, serial port, telemetry.udp_peer) and see 'journalctl -u suelo'."
