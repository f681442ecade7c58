# Sourced by the suites that start `make run`'s script (test_make_run.sh,
# test_plot.sh). in_session LOG CMD...: CMD in the background, in a session
# of its own (its process group: signals go to -$!), SIGINT at its default as
# a terminal's Ctrl-C finds it (a shell's background job would start with
# SIGINT ignored), stdout and stderr to LOG, stdin /dev/null. $! is its pid.
in_session() {
	local log=$1
	shift
	: >"$log"
	python3 -c 'import os, signal, sys
signal.signal(signal.SIGINT, signal.SIG_DFL)
os.setsid()
os.execv(sys.argv[1], sys.argv[1:])' "$@" >"$log" 2>&1 </dev/null &
}
