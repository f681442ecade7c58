#!/usr/bin/env bash
# Runs a command on a real SocketCAN bus: vcan0 and vcan1 (both up, mtu 72 so
# CAN FD works), lo up with the multicast route LCM needs, as root, with the
# project's root as the working directory.
#
#   tests/vcan/run.sh [OPTIONS] [--] CMD [ARGS...]
#
# Two routes give the bus (docs/vcan.md tells the whole story):
#   native  the host's kernel can create a vcan: CMD runs in network and PID
#           namespaces of its own (unshare), so runs never see each other.
#   qemu    it cannot (no CAN in the kernel): Debian's own kernel boots under
#           qemu (TCG) with the host's / shared read-only over 9p, loads the
#           CAN modules and runs CMD in a chroot of the host's files.
# The first line printed is "@@ vcan: route=<native|qemu> kernel=<uname -r>",
# then CMD's output (stdout and stderr, streamed); the exit status is CMD's.
# The runner's own failures are one line "vcan: ..." on stderr and status 125
# (124 on a timeout).
set -u

usage() {
	cat >&2 <<'EOF'
usage: tests/vcan/run.sh [OPTIONS] [--] CMD [ARGS...]

Runs CMD as root on a real vcan0 and vcan1 (mtu 72: CAN FD), lo up with the
route 224.0.0.0/4 (LCM), cwd the project's root; prints
"@@ vcan: route=... kernel=..." first, then CMD's output; exits with CMD's status.

options:
  --timeout S     stop after S seconds (default 600; boot included, a first
                  download not): status 124
  --env NAME      pass the caller's variable NAME to CMD (repeatable)
  --env NAME=VAL  set NAME=VAL for CMD (repeatable)
  --route R       auto (default), native or qemu (also: VCAN_FORCE_ROUTE=R)
  --keep          keep the run directory build/vcan-out/<id>/ (console log...)
  -h, --help      this text

CMD gets VCAN_ROUTE, VCAN_KERNEL and VCAN_OUT (a writable directory of this run;
with the qemu route the host's files are read-only, /tmp is a tmpfs).
qemu route tuning: VCAN_MEM (MiB, default 1024), VCAN_SMP (default 1),
VCAN_BOOT_TIMEOUT (s, default 120), VCAN_KERNEL_PKG (default: what
linux-image-amd64 depends on), VCAN_DEBUG=1 (kernel messages and the guest's
steps in build/vcan-out/<id>/console.log; with --keep). See docs/vcan.md.

examples:
  tests/vcan/run.sh build/tests/test_vcan
  tests/vcan/run.sh --timeout 60 -- candump -n 1 vcan0
  tests/vcan/run.sh --env CK_VERBOSITY -- build/venv/bin/python -m pytest tests/py
EOF
}

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd -P)
HERE=$ROOT/tests/vcan
CACHE=$ROOT/build/cache/vcan
OUTBASE=${VCAN_OUT_BASE:-$ROOT/build/vcan-out}
RC_RUNNER=125
RC_TIMEOUT=124

die() {
	echo "vcan: $*" >&2
	exit "$RC_RUNNER"
}

# now, elapsed and pause without a process (the wait loop below runs them
# several times a second)
. "$ROOT/tests/tools/clock.sh"
# The guest's line "booted <kernel>" in the status file, or nothing.
booted_kernel() {
	local w k
	[ -s "$1" ] || return 1
	while read -r w k _; do
		[ "$w" = booted ] && { echo "$k"; return 0; }
	done <"$1"
	return 1
}

# ---- arguments --------------------------------------------------------------
TIMEOUT=600
ROUTE=${VCAN_FORCE_ROUTE:-auto}
KEEP=0
ENV_NAMES=()
ENV_SETS=()
while [ $# -gt 0 ]; do
	case $1 in
	--timeout)
		[ $# -ge 2 ] || { usage; exit 2; }
		TIMEOUT=$2
		shift 2
		;;
	--timeout=*) TIMEOUT=${1#*=}; shift ;;
	--env)
		[ $# -ge 2 ] || { usage; exit 2; }
		case $2 in *=*) ENV_SETS+=("$2") ;; *) ENV_NAMES+=("$2") ;; esac
		shift 2
		;;
	--route) [ $# -ge 2 ] || { usage; exit 2; }; ROUTE=$2; shift 2 ;;
	--route=*) ROUTE=${1#*=}; shift ;;
	--keep) KEEP=1; shift ;;
	-h | --help) usage; exit 0 ;;
	--) shift; break ;;
	-*) echo "vcan: unknown option $1" >&2; usage; exit 2 ;;
	*) break ;;
	esac
done
[ $# -gt 0 ] || { echo "vcan: no command given" >&2; usage; exit 2; }
[[ $TIMEOUT =~ ^[0-9]+$ ]] && [ "$TIMEOUT" -gt 0 ] ||
	{ echo "vcan: --timeout wants a whole number of seconds > 0, not '$TIMEOUT'" >&2; exit 2; }
case $ROUTE in auto | native | qemu) ;; *)
	echo "vcan: --route (or VCAN_FORCE_ROUTE) is auto, native or qemu, not '$ROUTE'" >&2; exit 2 ;;
esac
for v in VCAN_MEM VCAN_SMP VCAN_BOOT_TIMEOUT; do
	[ -z "${!v:-}" ] || [[ ${!v} =~ ^[1-9][0-9]*$ ]] ||
		{ echo "vcan: $v wants a whole number > 0, not '${!v}'" >&2; exit 2; }
done
for n in "${ENV_NAMES[@]}" "${ENV_SETS[@]%%=*}"; do
	[[ $n =~ ^[A-Za-z_][A-Za-z0-9_]*$ ]] ||
		{ echo "vcan: --env wants NAME or NAME=VALUE, not '$n'" >&2; exit 2; }
done

# ---- the native route ---------------------------------------------------------
native_possible() {
	[ "$(id -u)" -eq 0 ] || return 1
	command -v unshare >/dev/null && command -v ip >/dev/null || return 1
	modprobe -q vcan 2>/dev/null
	modprobe -q can-raw 2>/dev/null
	unshare -n ip link add dev vcan0 type vcan 2>/dev/null
}

# The bus set-up inside the namespace (same as the qemu guest's).
NATIVE_SETUP='fail() { echo "vcan: native route: $* failed" >&2; exit 125; }
ip link set lo up || fail "ip link set lo up"
ip route add 224.0.0.0/4 dev lo || fail "ip route add 224.0.0.0/4 dev lo"
for i in vcan0 vcan1; do
	ip link add dev "$i" type vcan || fail "ip link add dev $i type vcan"
	ip link set "$i" mtu 72 || fail "ip link set $i mtu 72"
	ip link set "$i" up || fail "ip link set $i up"
done
cd "$VCAN_ROOT" || fail "cd $VCAN_ROOT"
exec "$@"'

run_native() {
	local run rc t0 t1
	mkdir -p "$OUTBASE" || die "cannot create $OUTBASE"
	run=$(mktemp -d "$OUTBASE/$(date +%H%M%S).XXXXXX") || die "cannot create a run directory in $OUTBASE"
	echo "@@ vcan: route=native kernel=$(uname -r)"
	# Its own pid namespace shares /tmp with the host: a daemon's files named
	# by its pid (the command channel, in $XDG_RUNTIME_DIR/jaco2/) would meet
	# those of another run's namespace with the same pids. A folder of its own.
	mkdir -m 700 "$run/runtime" || die "cannot create $run/runtime"
	local envs=(VCAN_ROUTE=native "VCAN_KERNEL=$(uname -r)" "VCAN_OUT=$run" "VCAN_ROOT=$ROOT" "XDG_RUNTIME_DIR=$run/runtime")
	[ ${#ENV_SETS[@]} -gt 0 ] && envs+=("${ENV_SETS[@]}")
	t0=$(now)
	timeout -k 5 "$TIMEOUT" env "${envs[@]}" unshare --net --pid --fork --kill-child --mount-proc -- bash -c "$NATIVE_SETUP" vcan-native "$@" </dev/null
	rc=$?
	t1=$(now)
	if [ "$rc" -eq 124 ]; then
		echo "vcan: timed out after $TIMEOUT s: $1 did not finish (route native)" >&2
	fi
	echo "vcan: route native, whole run $(elapsed "$t0" "$t1") s" >&2
	if [ "$KEEP" -eq 1 ] || [ "$rc" -ne 0 ]; then
		echo "vcan: run directory kept: $run" >&2
	else
		rm -rf "$run"
	fi
	exit "$rc"
}

# ---- the qemu route: the guest kernel -------------------------------------------
# Modules, in load order: sharing the host's files (virtio, 9p), then CAN.
MODULES=(virtio_ring virtio virtio_pci_legacy_dev virtio_pci_modern_dev virtio_pci
	netfs fscache 9pnet 9pnet_virtio 9p
	can can-raw can-bcm can-gw can-isotp can-dev vcan vxcan)
# Where those modules live in the package (tar patterns).
MODULE_DIRS=(kernel/drivers/virtio kernel/fs/netfs kernel/fs/fscache kernel/net/9p
	kernel/fs/9p kernel/net/can kernel/drivers/net/can/vcan.ko
	kernel/drivers/net/can/vxcan.ko kernel/drivers/net/can/dev)

kernel_pkg_name() {
	apt-cache depends linux-image-amd64 2>/dev/null |
		awk '$1 == "Depends:" && $2 ~ /^linux-image-[0-9]/ { print $2; exit }'
}

# The kernel ELF inside a bzImage: the payload's place comes from the boot
# protocol's header (setup_sects at 0x1f1, payload_offset at 0x248).
extract_vmlinux() {
	local in=$1 out=$2 setup off magic
	setup=$(od -An -tu1 -j $((0x1f1)) -N1 "$in" | tr -d ' ')
	off=$(od -An -tu4 -j $((0x248)) -N4 "$in" | tr -d ' ')
	[ -n "$setup" ] && [ -n "$off" ] || return 1
	[ "$setup" -eq 0 ] && setup=4
	off=$(((setup + 1) * 512 + off))
	magic=$(od -An -tx1 -j "$off" -N4 "$in" | tr -d ' ')
	case $magic in
	fd377a58) tail -c +$((off + 1)) "$in" | xz -dc --single-stream >"$out" ;;
	28b52ffd) tail -c +$((off + 1)) "$in" | zstd -qdc >"$out" ;;
	1f8b*) tail -c +$((off + 1)) "$in" | gzip -dc >"$out" ;;
	*) return 1 ;;
	esac || [ -s "$out" ] || return 1
	# An ELF with the PVH note (Xen's note type 18) is what qemu can start.
	[ "$(od -An -c -N4 "$out" | tr -d ' ')" = '177ELF' ] || return 1
	readelf -n "$out" 2>/dev/null | grep -q 'Unknown note type: (0x00000012)'
}

# Whether an unpacked kernel has every module of MODULES (the list may grow:
# then the kernel is unpacked again from its .deb).
has_modules() {
	local m
	for m in "${MODULES[@]}"; do
		[ -f "$1/modules/$m.ko" ] || return 1
	done
}

# Finds or fetches the kernel; sets KDIR (build/cache/vcan/kernel-<version>).
ensure_kernel() {
	local pkg deb= tmp kver found kd m f
	found=$(find "$CACHE" -maxdepth 2 -path "$CACHE/kernel-*/ready" 2>/dev/null | sort -V | tail -n 1)
	if [ -z "${VCAN_KERNEL_PKG:-}" ] && [ -n "$found" ]; then
		kd=$(dirname "$found")
		if has_modules "$kd"; then
			KDIR=$kd
			return 0
		fi
		# Unpacked before the module list grew: unpack its .deb again.
		f=$(cat "$kd/package" 2>/dev/null)
		[ -n "$f" ] && [ -f "$CACHE/$f" ] && deb=$CACHE/$f
	fi
	if [ -z "$deb" ]; then
		pkg=${VCAN_KERNEL_PKG:-$(kernel_pkg_name)}
		if [ -z "$pkg" ]; then
			# Fresh machine: the apt lists are empty.
			[ "$(id -u)" -eq 0 ] ||
				die "the apt lists know no linux-image-amd64; run as root: apt-get update   (then run this again)"
			echo "vcan: apt-get update (to find Debian's kernel package)" >&2
			apt-get update -qq >"$CACHE/apt-update.log" 2>&1 ||
				die "apt-get update failed (log: $CACHE/apt-update.log); retry: apt-get update"
			pkg=$(kernel_pkg_name)
			[ -n "$pkg" ] || die "apt knows no linux-image-amd64 even after apt-get update; check /etc/apt/sources.list"
		fi
		if [ -n "${VCAN_KERNEL_PKG:-}" ] && [ -f "$CACHE/kernel-${pkg#linux-image-}/ready" ] &&
			has_modules "$CACHE/kernel-${pkg#linux-image-}"; then
			KDIR=$CACHE/kernel-${pkg#linux-image-}
			return 0
		fi
		deb=$(find "$CACHE" -maxdepth 1 -name "${pkg}_*.deb" 2>/dev/null | sort -V | tail -n 1)
	fi
	if [ -z "$deb" ]; then
		echo "vcan: downloading the guest kernel $pkg (once; kept in $CACHE)" >&2
		if ! (cd "$CACHE" && apt-get download "$pkg") >"$CACHE/download.log" 2>&1; then
			die "could not download the guest kernel $pkg (log: $CACHE/download.log).
  retry: (cd $CACHE && apt-get download $pkg)   then run this again"
		fi
		deb=$(find "$CACHE" -maxdepth 1 -name "${pkg}_*.deb" | sort -V | tail -n 1)
		[ -n "$deb" ] || die "apt-get download $pkg left no .deb in $CACHE"
	fi
	tmp=$(mktemp -d "$CACHE/unpack.XXXXXX") || die "cannot write to $CACHE"
	local pats=('./boot/vmlinuz-*' './boot/config-*')
	for m in "${MODULE_DIRS[@]}"; do pats+=("./lib/modules/*/$m*"); done
	if ! dpkg-deb --fsys-tarfile "$deb" | tar -x -C "$tmp" --wildcards "${pats[@]}" 2>"$tmp.err"; then
		cat "$tmp.err" >&2
		rm -rf "$tmp" "$tmp.err"
		die "could not unpack $deb (damaged? remove it and run this again)"
	fi
	rm -f "$tmp.err"
	kver=$(basename "$(find "$tmp/lib/modules" -mindepth 1 -maxdepth 1 -type d | head -n 1)")
	[ -n "$kver" ] && [ -f "$tmp/boot/vmlinuz-$kver" ] || { rm -rf "$tmp"; die "$deb holds no kernel image"; }
	mkdir -p "$tmp/out/modules"
	mv "$tmp/boot/vmlinuz-$kver" "$tmp/out/vmlinuz"
	mv "$tmp/boot/config-$kver" "$tmp/out/config"
	for m in "${MODULES[@]}"; do
		f=$(find "$tmp/lib/modules/$kver" -name "$m.ko" -o -name "$m.ko.*" | head -n 1)
		[ -n "$f" ] || { rm -rf "$tmp"; die "the kernel $kver has no module $m (in $deb)"; }
		# busybox insmod reads plain .ko only: decompress here, once.
		case $f in
		*.ko) cp "$f" "$tmp/out/modules/$m.ko" ;;
		*.ko.xz) xz -dc "$f" >"$tmp/out/modules/$m.ko" ;;
		*.ko.zst) zstd -qdc "$f" >"$tmp/out/modules/$m.ko" ;;
		*.ko.gz) gzip -dc "$f" >"$tmp/out/modules/$m.ko" ;;
		*) rm -rf "$tmp"; die "unknown module format: $f" ;;
		esac || { rm -rf "$tmp"; die "could not decompress $f"; }
	done
	# Booting the bare ELF image (PVH entry) skips the decompression that
	# costs the guest seconds under TCG; the bzImage stays as the fallback.
	extract_vmlinux "$tmp/out/vmlinuz" "$tmp/out/vmlinux" 2>/dev/null || rm -f "$tmp/out/vmlinux"
	echo "$kver" >"$tmp/out/version"
	echo "$(basename "$deb")" >"$tmp/out/package"
	touch "$tmp/out/ready"
	rm -rf "$CACHE/kernel-$kver"
	mv "$tmp/out" "$CACHE/kernel-$kver" || { rm -rf "$tmp"; die "cannot write $CACHE/kernel-$kver"; }
	rm -rf "$tmp"
	KDIR=$CACHE/kernel-$kver
}

# Builds the initramfs (busybox, the modules, guest-init.sh as /init) unless one
# for the same inputs is there; sets INITRD.
ensure_initramfs() {
	local kver key tmp m bb
	kver=$(cat "$KDIR/version")
	bb=$(command -v busybox) || die "busybox not found; install busybox-static (apt-get install busybox-static)"
	# The initramfs has no libraries: busybox must be the static build.
	! readelf -l "$bb" 2>/dev/null | grep -q 'program interpreter' ||
		die "$bb is not statically linked; install busybox-static (apt-get install busybox-static)"
	key=$( {
		cat "$HERE/guest-init.sh"
		printf '%s\n' "$kver" "${MODULES[@]}"
		sha256sum "$bb" "$KDIR"/modules/*.ko
	} | sha256sum | cut -c1-16)
	INITRD=$CACHE/initramfs-$kver-$key.cpio.gz
	[ -s "$INITRD" ] && return 0
	tmp=$(mktemp -d "$CACHE/initramfs.XXXXXX") || die "cannot write to $CACHE"
	mkdir -p "$tmp/root/bin" "$tmp/root/modules"
	cp "$bb" "$tmp/root/bin/busybox"
	cp "$HERE/guest-init.sh" "$tmp/root/init"
	chmod 755 "$tmp/root/init" "$tmp/root/bin/busybox"
	for m in "${MODULES[@]}"; do
		cp "$KDIR/modules/$m.ko" "$tmp/root/modules/"
		echo "$m" >>"$tmp/root/modules/order"
	done
	if ! (cd "$tmp/root" && find . | LC_ALL=C sort | cpio -o -H newc -R 0:0 --quiet | gzip -1) >"$tmp/initrd"; then
		rm -rf "$tmp"
		die "could not build the initramfs (cpio, gzip)"
	fi
	mv "$tmp/initrd" "$INITRD"
	rm -rf "$tmp"
	# Older initramfs images of this kernel are stale now.
	find "$CACHE" -maxdepth 1 -name "initramfs-$kver-*.cpio.gz" ! -name "$(basename "$INITRD")" -delete
}

# ---- the qemu route: one run --------------------------------------------------
# Variables passed to CMD when set: the basics, the sanitizers', Check's, Python's.
PASS_VARS=(PATH HOME USER LOGNAME LANG LANGUAGE LC_ALL LC_CTYPE LC_MESSAGES TZ TERM
	ASAN_OPTIONS UBSAN_OPTIONS LSAN_OPTIONS CK_FORK CK_VERBOSITY CK_RUN_SUITE CK_RUN_CASE
	CK_DEFAULT_TIMEOUT CK_TIMEOUT_MULTIPLIER PYTHONPATH PYTHONHASHSEED VIRTUAL_ENV MPLCONFIGDIR MPLBACKEND)

write_cmd_script() {
	local run=$1 kver=$2 n v
	shift 2
	{
		echo "# written by tests/vcan/run.sh: the environment and the command of this run"
		for n in "${PASS_VARS[@]}" "${ENV_NAMES[@]}"; do
			if [ -n "${!n+set}" ]; then
				printf 'export %s=%q\n' "$n" "${!n}"
			fi
		done
		for v in "${ENV_SETS[@]}"; do
			printf 'export %s=%q\n' "${v%%=*}" "${v#*=}"
		done
		echo 'export PATH=${PATH:-/usr/local/bin:/usr/bin:/bin:/usr/local/sbin:/usr/sbin:/sbin}'
		echo 'export HOME=${HOME:-/root}'
		# The host's files are read-only in the guest.
		echo 'export PYTHONDONTWRITEBYTECODE=1'
		echo 'export MPLCONFIGDIR=${MPLCONFIGDIR:-/tmp/matplotlib}'
		printf 'export VCAN_ROUTE=qemu VCAN_KERNEL=%q VCAN_OUT=%q\n' "$kver" "$run"
		printf 'cd %q || exit 125\n' "$ROOT"
		printf 'exec'
		printf ' %q' "$@"
		printf '\n'
	} >"$run/cmd.sh"
}

QPID=
RUN=
cleanup_qemu() {
	if [ -n "$QPID" ] && kill -0 "$QPID" 2>/dev/null; then
		kill "$QPID" 2>/dev/null
		sleep 0.5
		kill -9 "$QPID" 2>/dev/null
	fi
	wait "$QPID" 2>/dev/null
	QPID=
}

console_tail() {
	echo "  last lines of the guest's console ($RUN/console.log):" >&2
	tail -n 15 "$RUN/console.log" 2>/dev/null | sed 's/^/  | /' >&2
}

run_qemu() {
	local qemu t0 tprep tboot tend kver out_fd status rc booted=0 limit qrc=
	qemu=$(command -v qemu-system-x86_64) ||
		die "qemu-system-x86_64 not found; install it: apt-get install qemu-system-x86 (or run make deps)"
	mkdir -p "$CACHE" "$OUTBASE" || die "cannot create $CACHE or $OUTBASE"
	t0=$(now)
	# One builder of the cache at a time; concurrent runs wait here.
	exec 8>>"$CACHE/.lock" || die "cannot write $CACHE/.lock (the cache must be writable)"
	flock 8 || die "cannot lock $CACHE/.lock"
	ensure_kernel
	ensure_initramfs
	flock -u 8
	exec 8>&-
	tprep=$(now)
	kver=$(cat "$KDIR/version")
	local kimg=$KDIR/vmlinuz
	[ -s "$KDIR/vmlinux" ] && kimg=$KDIR/vmlinux

	RUN=$(mktemp -d "$OUTBASE/$(date +%H%M%S).XXXXXX") || die "cannot create a run directory in $OUTBASE"
	# guest.conf is read by the guest's shell: plain path characters only.
	[[ $RUN =~ ^[A-Za-z0-9_./+@,:=-]+$ ]] ||
		die "the project's path ($ROOT) has characters the guest's set-up does not take (white space, quotes, \$ ...): move or link it to a plain path"
	printf 'RUN_DIR=%s\nPROJECT_ROOT=%s\n' "$RUN" "$ROOT" >"$RUN/guest.conf"
	write_cmd_script "$RUN" "$kver" "$@"
	: >"$RUN/out.log"
	: >"$RUN/status"
	trap 'cleanup_qemu; echo "vcan: interrupted (run directory: $RUN)" >&2; exit 130' INT TERM HUP

	# qboot (a minimal firmware) starts the kernel sooner than SeaBIOS.
	local bios=()
	[ -f /usr/share/qemu/qboot.rom ] && bios=(-bios /usr/share/qemu/qboot.rom)
	"$qemu" -accel tcg -cpu max -m "${VCAN_MEM:-1024}" -smp "${VCAN_SMP:-1}" \
		"${bios[@]}" -nographic -no-reboot -monitor none -serial "file:$RUN/console.log" -nic none \
		-kernel "$kimg" -initrd "$INITRD" \
		-append "console=ttyS0 $([ -n "${VCAN_DEBUG:-}" ] && echo "vcan.debug loglevel=7" || echo "quiet loglevel=1") panic=-1 rdinit=/init" \
		-virtfs "local,path=/,mount_tag=hostroot,security_model=none,readonly=on,multidevs=remap" \
		-virtfs "local,path=$RUN,mount_tag=vcanout,security_model=none,multidevs=remap" \
		</dev/null >"$RUN/qemu.log" 2>&1 &
	QPID=$!

	exec {out_fd}<"$RUN/out.log"
	local boot_limit=${VCAN_BOOT_TIMEOUT:-120}
	limit=$((tprep + TIMEOUT * 1000000))
	local boot_deadline=$((tprep + boot_limit * 1000000)) gk
	local why=
	while kill -0 "$QPID" 2>/dev/null; do
		if [ "$booted" -eq 0 ] && gk=$(booted_kernel "$RUN/status"); then
			booted=1
			tboot=$(now)
			echo "@@ vcan: route=qemu kernel=$gk"
		fi
		[ "$booted" -eq 1 ] && cat <&"$out_fd"
		local tn
		tn=$(now)
		if [ "$booted" -eq 0 ] && [ "$tn" -gt "$boot_deadline" ]; then
			why=boot
			break
		fi
		if [ "$tn" -gt "$limit" ]; then
			why=timeout
			break
		fi
		pause 0.1
	done
	if [ -n "$why" ]; then
		cleanup_qemu
	else
		wait "$QPID"
		qrc=$?
		QPID=
	fi
	tend=$(now)
	if [ "$booted" -eq 0 ] && gk=$(booted_kernel "$RUN/status"); then
		booted=1
		tboot=$tend
		echo "@@ vcan: route=qemu kernel=$gk"
	fi
	[ "$booted" -eq 1 ] && cat <&"$out_fd"
	exec {out_fd}<&-
	trap - INT TERM HUP

	# Why the guest gave up: its status file, else its console.
	status=$(grep -a -m1 '^failed ' "$RUN/status" 2>/dev/null | cut -d' ' -f2-)
	[ -n "$status" ] || status=$(grep -a -m1 -o 'vcan-guest: FAILED: .*' "$RUN/console.log" 2>/dev/null |
		sed 's/^vcan-guest: FAILED: //' | tr -d '\r')
	[ -n "$status" ] || status=$(grep -a -m1 -o 'Kernel panic - .*' "$RUN/console.log" 2>/dev/null | tr -d '\r')
	if [ "$booted" -eq 0 ]; then
		if [ -n "$status" ]; then
			echo "vcan: the guest did not boot: $status" >&2
		elif [ "$why" = boot ]; then
			echo "vcan: the guest did not boot within $boot_limit s (VCAN_BOOT_TIMEOUT)" >&2
		elif [ "$why" = timeout ]; then
			echo "vcan: the guest did not boot within --timeout $TIMEOUT s" >&2
		else
			echo "vcan: the guest stopped before it booted (qemu exit status ${qrc:-?}; $(tail -n 3 "$RUN/qemu.log" | tr '\n' ' '))" >&2
			[ -s "$RUN/console.log" ] ||
				echo "  the guest's console stayed empty: the kernel did not start (memory: VCAN_MEM=${VCAN_MEM:-1024} MiB)" >&2
		fi
		console_tail
		echo "vcan: run directory kept: $RUN (debugging: docs/vcan.md)" >&2
		exit "$([ "$why" = timeout ] && echo "$RC_TIMEOUT" || echo "$RC_RUNNER")"
	fi
	if [ "$why" = timeout ]; then
		echo "vcan: timed out after $TIMEOUT s: $1 did not finish (guest stopped; run directory: $RUN)" >&2
		exit "$RC_TIMEOUT"
	fi
	if [ ! -s "$RUN/rc" ]; then
		echo "vcan: the guest stopped before $1 finished (no exit status came back)" >&2
		console_tail
		echo "vcan: run directory kept: $RUN" >&2
		exit "$RC_RUNNER"
	fi
	rc=$(cat "$RUN/rc")
	[[ $rc =~ ^[0-9]+$ ]] || die "the guest sent back a bad exit status '$rc' (run directory: $RUN)"
	echo "vcan: route qemu, kernel $kver: cache $(elapsed "$t0" "$tprep") s, boot $(elapsed "$tprep" "$tboot") s, command $(elapsed "$tboot" "$tend") s, whole run $(elapsed "$t0" "$tend") s" >&2
	if [ "$KEEP" -eq 1 ] || [ "$rc" -ne 0 ]; then
		echo "vcan: run directory kept: $RUN" >&2
	else
		rm -rf "$RUN"
	fi
	exit "$rc"
}

# ---- choose the route ---------------------------------------------------------
case $ROUTE in
native)
	native_possible || die "--route native: this kernel cannot create a vcan here (no CAN in the kernel, or not root); try --route qemu"
	run_native "$@"
	;;
qemu) run_qemu "$@" ;;
auto)
	if native_possible; then run_native "$@"; else run_qemu "$@"; fi
	;;
esac
