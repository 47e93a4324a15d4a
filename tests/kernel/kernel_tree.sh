#!/usr/bin/env bash
# Prints the directory holding Debian's armhf kernel for the kernel test
# (tests/kernel/run.sh): linux-image-armmp:armhf extracted with dpkg -x by
# toolchain/setup.sh (the package is never installed: its hooks are for a
# machine that boots it). The directory has boot/vmlinuz-* and
# lib/modules/<version>/, with modules.dep made by depmod -b.
#   tests/kernel/kernel_tree.sh           the directory (exit 1 when absent)
#   tests/kernel/kernel_tree.sh install   download and extract it when absent
set -euo pipefail
base=${SUELO_KERNEL_DIR:-/var/cache/suelo/kernel}

find_tree() {
  local d
  for d in "$base"/*/; do
    [ -f "$d/.complete" ] && { echo "${d%/}"; return 0; }
  done
  return 1
}

install_tree() {
  local pkg tmp ver
  # The metapackage names the kernel of the day (linux-image-6.1.0-N-armmp).
  pkg=$(apt-cache depends linux-image-armmp:armhf | awk '/Depends: linux-image-/ { print $2; exit }')
  [ -n "$pkg" ] || { echo "kernel_tree: apt-cache knows no linux-image-armmp:armhf" >&2; exit 1; }
  pkg=${pkg%:armhf}
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' RETURN
  echo "toolchain: extracting $pkg:armhf for the kernel test into $base"
  (cd "$tmp" && apt-get download -q "$pkg:armhf" >/dev/null 2>&1) ||
    { echo "kernel_tree: apt-get download $pkg:armhf failed" >&2; exit 1; }
  mkdir -p "$base/$pkg.partial"
  dpkg -x "$tmp"/*.deb "$base/$pkg.partial"
  ver=$(ls "$base/$pkg.partial/lib/modules")
  depmod -b "$base/$pkg.partial" "$ver"
  rm -rf "${base:?}/$pkg"
  mv "$base/$pkg.partial" "$base/$pkg"
  touch "$base/$pkg/.complete"
}

case ${1:-} in
  install) find_tree >/dev/null || install_tree; find_tree ;;
  "") find_tree || { echo "kernel_tree: no kernel under $base (toolchain/setup.sh installs it)" >&2; exit 1; } ;;
  *) echo "kernel_tree: unknown argument '$1' (install or nothing)" >&2; exit 2 ;;
esac
