#!/usr/bin/env bash
# bench_vcan: what a bus costs through tests/vcan/run.sh -- boot and whole run
# of an empty command, and of the SocketCAN suite -- with the machine's load
# beside each figure (the guest runs under TCG, so a busy host shows).
# Figures only; a failed run is reported, never judged as slow.
set -u
cd "$(dirname "$0")/../.."
runs=${BENCH_VCAN_RUNS:-3}
[ -x build/tests/test_vcan ] || make -s -j2 build/tests/test_vcan >/dev/null || {
	echo "bench_vcan: cannot build build/tests/test_vcan"
	exit 1
}
status=0
for cmd in true build/tests/test_vcan; do
	for ((i = 1; i <= runs; i++)); do
		load=$(cut -d' ' -f1 /proc/loadavg)
		out=$(tests/vcan/run.sh "$cmd" 2>&1)
		rc=$?
		route=$(sed -n 's/^@@ vcan: //p' <<<"$out")
		times=$(sed -n 's/^vcan: route [a-z]*.*: cache/cache/p; s/^vcan: route native, //p' <<<"$out")
		printf '%-22s run %d  load %-5s  %s  %s\n' "$cmd" "$i" "$load" "${route:-?}" "${times:-no times (status $rc)}"
		[ "$rc" -eq 0 ] || status=1
	done
done
exit $status
