#!/usr/bin/env bash
# make spy: lcm-spy (the lcm wheel's, Java) with the generated types' jar
# (build/gen/lcmtypes/jaco2_lcmtypes.jar) on its classpath, so that it decodes
# JACO2_STATUS, JACO2_EVENT and JACO2_COMMAND. lcm-spy is a window: without a
# display this says so and exits 2 (after checking, headless, that lcm-spy's
# type database finds every type).
#
#   host/scripts/spy.sh           lcm-spy on $LCM_DEFAULT_URL or the project's URL (LCM's default)
#   host/scripts/spy.sh --check   only the headless check (exit 1 if a type is missing)
set -u
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd -P)
cd "$ROOT"
SP=$(ls -d build/venv/lib/python3*/site-packages 2>/dev/null | head -n 1)
SPY=$SP/bin/lcm-spy
LCM_JAR=$SP/share/java/lcm.jar
TYPES_JAR=build/gen/lcmtypes/jaco2_lcmtypes.jar
# the URL the project's programs use ($LCM_DEFAULT_URL, else LCM's default: telemetry.hpp)
URL=$(build/bin/jaco2 monitor --default-lcm-url 2>/dev/null) || URL=${LCM_DEFAULT_URL:-}
[ -n "$URL" ] || URL="LCM's default URL"

[ -x "$SPY" ] && [ -f "$LCM_JAR" ] || { echo "make spy: no lcm-spy in build/venv (make deps)" >&2; exit 2; }
[ -f "$TYPES_JAR" ] || { echo "make spy: $TYPES_JAR is not built (make all)" >&2; exit 2; }
command -v java >/dev/null || { echo "make spy: no java (apt-get install default-jre)" >&2; exit 2; }

types=$(unzip -Z1 "$TYPES_JAR" | sed -n 's|^\(jaco2/[a-z_0-9]*_t\)\.class$|\1|p' | tr / . | sort)
check() {
	# the classpath lcm-spy builds (its jars) plus ours
	local jars
	jars=$(ls "$SP"/share/java/*.jar | grep -v sources | tr '\n' :)
	# (lcm-spy's class scan reports classes of other jars it cannot load: noise)
	java -Djava.awt.headless=true -cp "$jars$TYPES_JAR" host/telemetry/java/SpyCheck.java $types 2>&1 |
		grep -v -e "^ClassDiscoverer" -e "^ *jar: " -e "^ *class: "
	return "${PIPESTATUS[0]}"
}

if [ "${1:-}" = "--check" ]; then
	check
	exit $?
fi

if [ -z "${DISPLAY:-}" ] && [ -z "${WAYLAND_DISPLAY:-}" ]; then
	echo "make spy: there is no display (DISPLAY is not set), and lcm-spy is a window (Java Swing)."
	echo "  Run it where there is one (a desktop session, or ssh -X to this machine), e.g.:"
	echo "    CLASSPATH=$ROOT/$TYPES_JAR $ROOT/$SPY --lcm-url='$URL'"
	echo "  Without a display: jaco2 monitor (live view), or lcm-logger to record."
	echo "  Headless check that lcm-spy's type database decodes every channel's type:"
	check | sed 's/^/    /'
	exit 2
fi
echo "make spy: lcm-spy on $URL with $TYPES_JAR ($(echo $types | tr '\n' ' '))"
case "$URL" in *://*) url_arg=(--lcm-url="$URL") ;; *) url_arg=() ;; esac
CLASSPATH=$ROOT/$TYPES_JAR${CLASSPATH:+:$CLASSPATH} exec "$SPY" "${url_arg[@]}"
