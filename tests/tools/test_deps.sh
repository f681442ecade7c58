#!/usr/bin/env bash
# Suite "deps": the installer's failure paths each give one clear message
# naming what to do. Fakes the package tools with shims on PATH; touches no
# real package and no real venv.
set -u
cd "$(dirname "$0")/../.."
root=$(pwd)
tmp=$(mktemp -d); chmod 755 "$tmp"
trap 'rm -rf "$tmp"' EXIT
pass=0 fail=0
check() { # NAME CONDITION...
  local name=$1; shift
  if "$@"; then pass=$((pass + 1)); echo "ok   $name"; else fail=$((fail + 1)); echo "FAIL $name"; fi
}

# A dpkg-query that says one package (check) is missing.
mkdir -p "$tmp/shim"
cat >"$tmp/shim/dpkg-query" <<'SH'
#!/bin/sh
for a; do last=$a; done
[ "$last" = check ] && exit 1
echo "install ok installed"
SH
# An apt-get that fails as a download would.
cat >"$tmp/shim/apt-get" <<'SH'
#!/bin/sh
echo "E: Failed to fetch http://deb.example/pool/check.deb  Could not resolve host" >&2
exit 100
SH
chmod 755 "$tmp/shim/"*

# 1. Not root, a package missing: names the exact command to run as root, exits 1.
out=$(cd "$root" && setpriv --reuid=65534 --regid=65534 --clear-groups \
        env PATH="$tmp/shim:$PATH" bash .ci/deps.sh 2>&1); rc=$?
echo "$out"
check "non-root: exits 1" test $rc -eq 1
check "non-root: names the package and the command" grep -q 'run as root:  apt-get update && apt-get install -y check$' <<<"$out"

# 2. Root, the download fails: shows apt's error and what to do, exits 1.
out=$(PATH="$tmp/shim:$PATH" bash .ci/deps.sh 2>&1); rc=$?
echo "$out"
check "failed download: exits 1" test $rc -eq 1
check "failed download: shows apt's error" grep -q 'Failed to fetch' <<<"$out"
check "failed download: names the package" grep -q 'apt-get could not install: check' <<<"$out"

# 3. A Python package that cannot be had: pip's error and what to do, exits 1.
printf 'jaco2-no-such-package-anywhere==0.0.0\n' >"$tmp/req.txt"
out=$(JACO2_VENV="$tmp/venv" JACO2_REQUIREMENTS="$tmp/req.txt" bash .ci/deps.sh 2>&1); rc=$?
echo "$out"
check "pip failure: exits 1" test $rc -eq 1
check "pip failure: names the requirements file" grep -q "pip could not install the packages of $tmp/req.txt" <<<"$out"
check "pip failure: leaves no stamp (next run retries)" test ! -f "$tmp/venv/.requirements"

# 4. A build goal before `make deps` (no venv, so no LCM): one line naming
# `make deps` instead of a compiler error on a missing lcm/lcm.h; goals that
# install first, or need no LCM, still start.
out=$(make --no-print-directory VENV="$tmp/no-venv" all 2>&1); rc=$?
echo "$out"
check "make all before deps: fails" test $rc -ne 0
check "make all before deps: names make deps" grep -q 'no virtualenv at .*run `make deps` first' <<<"$out"
check "make all before deps: no compiler ran" bash -c '! grep -q "lcm/lcm.h" <<<"$1"' _ "$out"
out=$(make --no-print-directory VENV="$tmp/no-venv" help 2>&1); rc=$?
check "make help before deps: works" test $rc -eq 0

echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
