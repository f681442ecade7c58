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
if ! python3 firmware/od/gen_od.py --eds "$tmp/eds" --doc "$tmp/protocol.md" --c "$tmp/c"; then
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
