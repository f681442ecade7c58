# Sourced by shell suites that time and wait many times a second, where every
# process costs (under qemu TCG about half a second each): time and pauses
# without starting one.
#   now                 the time in microseconds
#   elapsed T0 T1       seconds from T0 to T1 (microseconds), one decimal
#   since T0            seconds from T0 to now, one decimal
#   pause S             a sleep of S seconds (fractions too) without a process:
#                       a read that times out on a pipe nobody writes
now() { echo "${EPOCHREALTIME//[.,]/}"; }
elapsed() {
	local d=$((($2 - $1) / 100000))
	echo "$((d / 10)).$((d % 10))"
}
since() { elapsed "$1" "${EPOCHREALTIME//[.,]/}"; }
exec {PAUSE_FD}<> <(:)
# (no redirection in pause: a trap that runs while read waits would inherit it)
pause() { read -r -t "$1" -u "$PAUSE_FD" _; }
