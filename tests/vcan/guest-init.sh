#!/bin/busybox sh
# /init of the vcan runner's guest (busybox sh, PID 1). tests/vcan/run.sh packs
# it into an initramfs with a static busybox and the kernel modules listed in
# /modules/order, then boots it under qemu with two 9p exports:
#   hostroot  the host's / (read-only), which becomes the guest's root
#   vcanout   the run's directory on the host (writable): guest.conf and
#             cmd.sh come in, out.log, status and rc go back.
# Every failure ends in a line "vcan-guest: FAILED: ..." on the console (and in
# the status file when the export is mounted), then a power-off, so the host
# never waits for a guest that has given up.
# shellcheck shell=sh

PATH=/bin
export PATH

say() { echo "vcan-guest: $*" >/dev/console; }

OUT=/out
NEW=/newroot

halt_now() {
	sync
	poweroff -f
	# poweroff -f does not return; if it ever did, the kernel's panic=-1 and
	# qemu's -no-reboot end the guest when init exits.
	exit 1
}

fail() {
	say "FAILED: $*"
	if [ -n "${OUT_MOUNTED:-}" ]; then
		echo "failed $*" >>"$OUT/status" 2>/dev/null
	fi
	halt_now
}

/bin/busybox mkdir -p /proc /sys /dev /tmp /newroot /out
/bin/busybox --install -s /bin
mount -t proc proc /proc || fail "mount /proc"
mount -t sysfs sysfs /sys || fail "mount /sys"
mount -t devtmpfs devtmpfs /dev || fail "mount /dev"
# The initramfs has no /dev/console node of its own: take the one of devtmpfs.
exec </dev/console >/dev/console 2>&1

# vcan.debug on the kernel's command line (VCAN_DEBUG=1 tests/vcan/run.sh ...)
# keeps the kernel's messages and times each step on the console.
DEBUG=
case " $(cat /proc/cmdline) " in *" vcan.debug "*) DEBUG=1 ;; esac
step() { [ -z "$DEBUG" ] || say "$(cut -d' ' -f1 /proc/uptime) s: $*"; }
# Otherwise kernel messages would mix with the test output on the console.
[ -n "$DEBUG" ] || echo 1 >/proc/sys/kernel/printk
step "init started"

while read -r mod; do
	[ -n "$mod" ] || continue
	insmod "/modules/$mod.ko" || fail "insmod $mod (module of the guest kernel $(uname -r))"
done </modules/order
step "modules loaded"

# The host's files: read-only root, writable run directory.
mount -t 9p -o trans=virtio,version=9p2000.L,ro,msize=262144,cache=loose hostroot "$NEW" ||
	fail "mount the host's / over 9p (tag hostroot)"
mount -t 9p -o trans=virtio,version=9p2000.L,rw,msize=262144 vcanout "$OUT" ||
	fail "mount the run directory over 9p (tag vcanout)"
OUT_MOUNTED=1
step "9p mounted"
[ -r "$OUT/guest.conf" ] || fail "no guest.conf in the run directory"
# guest.conf sets RUN_DIR (the run directory's path on the host).
. "$OUT/guest.conf"
[ -n "${RUN_DIR:-}" ] && [ -d "$NEW$RUN_DIR" ] || fail "run directory ${RUN_DIR:-?} not visible in the host's /"

mount -t proc proc "$NEW/proc" || fail "mount proc in the chroot"
mount -t sysfs sysfs "$NEW/sys" || fail "mount sysfs in the chroot"
mount -t devtmpfs devtmpfs "$NEW/dev" || fail "mount devtmpfs in the chroot"
mkdir -p "$NEW/dev/pts" "$NEW/dev/shm" 2>/dev/null
mount -t devpts -o newinstance,ptmxmode=0666 devpts "$NEW/dev/pts" || fail "mount devpts in the chroot"
mount -t tmpfs -o mode=1777 tmpfs "$NEW/dev/shm" || fail "mount /dev/shm in the chroot"
for d in /tmp /run /var/tmp; do
	if [ -d "$NEW$d" ]; then
		mount -t tmpfs -o mode=1777 tmpfs "$NEW$d" || fail "mount a tmpfs on $d"
	fi
done
mount --bind "$OUT" "$NEW$RUN_DIR" || fail "bind the run directory to $RUN_DIR"

# ASan reserves terabytes of shadow memory (MAP_NORESERVE): let every mapping
# through, whatever the guest's 1 GiB of RAM.
echo 1 >/proc/sys/vm/overcommit_memory
hostname vcan-guest
step "chroot ready"

# The bus and the network (busybox's ip: the host's would load over 9p).
ip link set lo up || fail "ip link set lo up"
ip route add 224.0.0.0/4 dev lo || fail "ip route add 224.0.0.0/4 dev lo"
for i in vcan0 vcan1; do
	ip link add dev "$i" type vcan || fail "ip link add dev $i type vcan"
	ip link set "$i" mtu 72 || fail "ip link set $i mtu 72"
	ip link set "$i" up || fail "ip link set $i up"
done
step "bus up"
echo "booted $(uname -r)" >>"$OUT/status" || fail "write the status file"

# cmd.sh (written by run.sh) sets the environment, changes to the project's
# root and runs the command; its exit status goes back in the file rc.
chroot "$NEW" /usr/bin/env -i /bin/bash --noprofile --norc "$RUN_DIR/cmd.sh" >"$OUT/out.log" 2>&1 </dev/null
echo $? >"$OUT/rc.tmp" && mv "$OUT/rc.tmp" "$OUT/rc"
step "command done (status $(cat "$OUT/rc"))"
sync
halt_now
