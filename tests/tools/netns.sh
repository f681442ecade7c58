# shellcheck shell=bash
# The one way a suite or bench keeps its LCM traffic to itself: a network
# namespace of its own with lo up and the multicast route LCM's udpm needs
# (224.0.0.0/4 on lo). With LCM's ttl=0 nothing leaves it, and two runs on one
# machine cannot see each other's messages. Inside, $LCM_DEFAULT_URL is
# cleared: every program there uses the project's URL, LCM's own default with
# ttl=0 (named once, in host/telemetry/telemetry.hpp; `jaco2 monitor
# --default-lcm-url` prints it), so that no suite writes it again.
#
#   . tests/tools/netns.sh
#   netns_run CMD [ARGS...]    runs CMD inside a fresh namespace, returns its status
#
# As root the namespace is made with `unshare -n`; as another user with
# `unshare -rn` (a user namespace that maps the caller to root inside).
netns_run() {
	command -v unshare >/dev/null || {
		echo "netns: unshare (util-linux) is needed for a private network namespace: run make deps" >&2
		return 1
	}
	local flags=-n
	[ "$(id -u)" -eq 0 ] || flags=-rn
	unshare "$flags" bash -c '
	  ip link set lo up && ip route add 224.0.0.0/4 dev lo ||
	    { echo "netns: could not bring lo up with the multicast route in a new network namespace" >&2; exit 1; }
	  unset LCM_DEFAULT_URL
	  exec "$@"' netns "$@"
}
