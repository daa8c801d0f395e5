#!/usr/bin/env bash
# Run a command inside a small qemu VM whose Debian kernel has the Linux CAN
# stack (can, can-raw, can-bcm, can-dev, vcan), with vcan0 up.
#
#   tools/vm/can-vm.sh prepare [--cache DIR]
#       download Debian's linux-image-amd64 (apt-get download, not installed)
#       and build the initramfs; once, into DIR (default: .cache/vm)
#   tools/vm/can-vm.sh run [--cache DIR] [--out DIR] [--timeout S] [--kvm] -- COMMAND [ARG...]
#       boot the VM, run COMMAND in it, print its output, exit with its status
#   tools/vm/can-vm.sh --help
#
# Inside the VM the host's root file system is mounted read-only over 9p and
# chrooted into, so the host's binaries (the build tree, can-utils, ip) run
# as they are. The chroot gets fresh /proc, /sys, /dev and a tmpfs at /run;
# TMPDIR is /run/tmp. The host's /tmp is not replaced, so a build tree under
# /tmp is seen. --out DIR (default: a new directory under .cache/vm/out) is
# shared read-write at the same path, and is the command's working directory;
# write results there. The VM has no network device, so nothing leaves it.
#
# Exit status: the command's, 124 on timeout (default 120 s), 125 when the VM
# could not run the command (with the reason), 2 on bad usage.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cache="$here/.cache/vm"
out=""
timeout_s=120
use_kvm=0

say() { printf '[can-vm] %s\n' "$*" >&2; }
die() { printf '[can-vm] error: %s\n' "$1" >&2; exit "${2:-125}"; }
usage() { sed -n '2,22p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }

# The modules /init loads, in this order (their dependencies first).
MODULES=(
  kernel/drivers/virtio/virtio_ring.ko kernel/drivers/virtio/virtio.ko
  kernel/drivers/virtio/virtio_pci_modern_dev.ko kernel/drivers/virtio/virtio_pci_legacy_dev.ko
  kernel/drivers/virtio/virtio_pci.ko
  kernel/fs/netfs/netfs.ko kernel/fs/fscache/fscache.ko
  kernel/net/9p/9pnet.ko kernel/net/9p/9pnet_virtio.ko kernel/fs/9p/9p.ko
  kernel/net/can/can.ko kernel/drivers/net/can/dev/can-dev.ko kernel/net/can/can-raw.ko
  kernel/net/can/can-bcm.ko kernel/drivers/net/can/vcan.ko
)

prepare() {
  command -v busybox >/dev/null || die "busybox is missing: run tools/quickstart.sh deps (Debian package busybox-static)"
  command -v cpio >/dev/null || die "cpio is missing: run tools/quickstart.sh deps"
  mkdir -p "$cache"
  if [ -s "$cache/vmlinuz" ] && [ -s "$cache/initrd.cpio.gz" ] && [ "$(cat "$cache/stamp" 2>/dev/null)" = "$(stamp)" ]; then
    say "ready: $cache (kernel $(cat "$cache/kernel-version"))"
    return
  fi
  local pkg
  pkg=$(apt-cache depends linux-image-amd64 2>/dev/null | awk '/Depends: linux-image-[0-9]/{print $2; exit}' || true)
  [ -n "$pkg" ] || die "apt-cache knows no linux-image-amd64: run apt-get update"
  local dl="$cache/dl"
  rm -rf "$dl" && mkdir -p "$dl"
  say "downloading $pkg (apt-get download; it is unpacked here, not installed)"
  (cd "$dl" && apt-get download "$pkg" >/dev/null 2>&1) || die "apt-get download $pkg failed"
  dpkg -x "$dl"/"$pkg"_*.deb "$dl/x"
  local kver
  kver=$(ls "$dl/x/lib/modules")
  cp "$dl/x/boot/vmlinuz-$kver" "$cache/vmlinuz"
  local root="$dl/initramfs"
  mkdir -p "$root"/{bin,proc,sys,dev,host,modules}
  cp "$(command -v busybox)" "$root/bin/busybox"
  for m in "${MODULES[@]}"; do
    [ -f "$dl/x/lib/modules/$kver/$m" ] || die "the kernel package has no $m"
    cp "$dl/x/lib/modules/$kver/$m" "$root/modules/"
  done
  printf '%s\n' "${MODULES[@]##*/}" >"$root/modules/order"
  cp "$here/tools/vm/init" "$root/init"
  chmod +x "$root/init"
  (cd "$root" && find . | cpio -o -H newc --quiet | gzip -1) >"$cache/initrd.cpio.gz"
  echo "$kver" >"$cache/kernel-version"
  stamp >"$cache/stamp"
  rm -rf "$dl"
  say "ready: $cache (kernel $kver)"
}

# One argument in single quotes for a POSIX shell (dash runs .vm-command).
sh_quote() { printf "'%s'" "$(printf '%s' "$1" | sed "s/'/'\\\\''/g")"; }

# What the initramfs is built from: a change to /init rebuilds it.
stamp() { sha256sum "$here/tools/vm/init" "${BASH_SOURCE[0]}" | sha256sum | cut -c1-16; }

run() {
  [ $# -gt 0 ] || die "run: no command after --" 2
  command -v qemu-system-x86_64 >/dev/null || die "qemu-system-x86_64 is missing: run tools/quickstart.sh deps (Debian package qemu-system-x86)"
  [ -s "$cache/vmlinuz" ] && [ -s "$cache/initrd.cpio.gz" ] \
    || die "no VM kernel in $cache: run tools/vm/can-vm.sh prepare (tools/quickstart.sh test does)"
  if [ -z "$out" ]; then
    mkdir -p "$cache/out"
    out=$(mktemp -d "$cache/out/run.XXXXXX")
  fi
  mkdir -p "$out"
  out=$(cd "$out" && pwd)
  # The path goes on the kernel's command line and into -virtfs: no blanks, commas or quotes.
  case "$out" in
    *[[:space:],\'\"]*) die "the output directory '$out' has a blank, comma or quote; use --out with a plain path" 2 ;;
  esac
  # The command, quoted for /bin/sh, as a script in the shared directory; /init runs it in the chroot.
  {
    echo "cd $(sh_quote "$out")"
    for a in "$@"; do printf '%s ' "$(sh_quote "$a")"; done
    echo
  } >"$out/.vm-command"
  local accel=(-accel tcg)
  if [ "$use_kvm" -eq 1 ]; then
    [ -w /dev/kvm ] || die "--kvm: /dev/kvm is not usable here"
    accel=(-accel kvm -cpu host)
  fi
  local console="$out/.vm-console"
  local rc=0
  timeout --foreground "$timeout_s" qemu-system-x86_64 "${accel[@]}" -nographic -no-reboot -m 1024 -smp 2 \
    -nic none -kernel "$cache/vmlinuz" -initrd "$cache/initrd.cpio.gz" \
    -append "console=ttyS0 quiet loglevel=3 panic=-1 backdrive_out=$out" \
    -virtfs local,path=/,mount_tag=host,security_model=none,readonly=on,multidevs=remap \
    -virtfs "local,path=$out,mount_tag=out,security_model=none,multidevs=remap" \
    </dev/null >"$console" 2>&1 || rc=$?
  # The console carries the command's output between markers, and its status.
  tr -d '\r' <"$console" | awk '/^backdrive-vm: status [0-9]+$/ { on = 0 } on { print } /backdrive-vm: begin$/ { on = 1 }'
  if [ "$rc" -eq 124 ]; then
    say "timeout: the VM ran over ${timeout_s} s; its console is in $console"
    exit 124
  fi
  local status
  status=$(tr -d '\r' <"$console" | sed -n 's/^backdrive-vm: status \([0-9]*\)$/\1/p' | tail -1)
  if [ -z "$status" ]; then
    say "the VM did not run the command (qemu exit $rc); its console:"
    tr -d '\r' <"$console" | tail -30 >&2
    exit 125
  fi
  exit "$status"
}

sub=${1:-}
[ $# -gt 0 ] && shift
case "$sub" in
  -h|--help|help) usage; exit 0 ;;
  prepare|run) ;;
  *) usage >&2; exit 2 ;;
esac
while [ $# -gt 0 ]; do
  case "$1" in
    --cache) cache=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --timeout) timeout_s=$2; shift 2 ;;
    --kvm) use_kvm=1; shift ;;
    --) shift; break ;;
    -h|--help) usage; exit 0 ;;
    *) die "unknown option '$1' (see --help)" 2 ;;
  esac
done
case "$sub" in
  prepare) prepare ;;
  run) run "$@" ;;
esac
