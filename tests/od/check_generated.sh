#!/usr/bin/env bash
# The shipped products of the object dictionary (firmware/od/eds/*.eds,
# docs/protocol.md) must equal a fresh generation from firmware/od/jaco2_od.py.
# `make od-update` refreshes them. Prints "N passed, N failed".
set -u
cd "$(dirname "$0")/../.."
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
pass=0
fail=0
if ! python3 firmware/od/gen_od.py --eds "$tmp/eds" --doc "$tmp/protocol.md" --c "$tmp/c" \
     --host "$tmp/host"; then
  echo "od: the generator failed"
  echo "0 passed, 1 failed"
  exit 1
fi
check() {
  if cmp -s "$1" "$2"; then
    pass=$((pass + 1)); echo "ok   $2"
  else
    fail=$((fail + 1)); echo "FAIL $2 differs from a fresh generation (run: make od-update)"
    diff -u "$2" "$1" | head -20
  fi
}
for k in big small finger; do
  check "$tmp/eds/jaco2_$k.eds" "firmware/od/eds/jaco2_$k.eds"
done
check "$tmp/protocol.md" docs/protocol.md
# The generated C header says it is generated.
if grep -q "DO NOT EDIT" "$tmp/c/co_od_gen.h" && grep -q "DO NOT EDIT" "$tmp/c/co_od_table.h"; then
  pass=$((pass + 1)); echo "ok   generated C headers carry the do-not-edit banner"
else
  fail=$((fail + 1)); echo "FAIL generated C headers lack the banner"
fi
# The host's header of the node's codes too, and it carries the classes.
if grep -q "DO NOT EDIT" "$tmp/host/jaco2_od_host.hpp" &&
   grep -q "{0x2312, 0x02, EmcyClass::limit," "$tmp/host/jaco2_od_host.hpp"; then
  pass=$((pass + 1)); echo "ok   generated host header carries the banner and the EMCY classes"
else
  fail=$((fail + 1)); echo "FAIL generated host header lacks the banner or the EMCY classes"
fi
# Every shipped EDS has the command timeout object.
for k in big small finger; do
  if grep -q '^\[2040\]$' "firmware/od/eds/jaco2_$k.eds"; then
    pass=$((pass + 1)); echo "ok   jaco2_$k.eds has 0x2040"
  else
    fail=$((fail + 1)); echo "FAIL jaco2_$k.eds lacks 0x2040 Command timeout"
  fi
done
# No hand-kept copy of the generated codes: the firmware's abort codes and the
# host's tables come from jaco2_od.py only.
if grep -rqE '^#define CO_SDO_AB_' firmware/include firmware/core ||
   grep -qE '0x0(5|6|8)0[0-9A-F]{5}' host/canopen/protocol.cpp host/canopen/protocol.h; then
  fail=$((fail + 1)); echo "FAIL an SDO abort code is written by hand outside firmware/od/jaco2_od.py"
else
  pass=$((pass + 1)); echo "ok   SDO abort codes come from jaco2_od.py only"
fi
# A change of the source shows: the check can fail.
sed 's/0x00020192/0x00020193/' firmware/od/jaco2_od.py >"$tmp/jaco2_od.py"
cp firmware/od/gen_od.py firmware/od/protocol.md.in "$tmp/"
python3 "$tmp/gen_od.py" --eds "$tmp/eds2" >/dev/null
if ! cmp -s "$tmp/eds2/jaco2_big.eds" firmware/od/eds/jaco2_big.eds; then
  pass=$((pass + 1)); echo "ok   a changed source gives a different EDS"
else
  fail=$((fail + 1)); echo "FAIL a changed source gave the same EDS"
fi
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
