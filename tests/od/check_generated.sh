#!/usr/bin/env bash
# The shipped products of the object dictionary (firmware/od/eds/*.eds,
# docs/protocol.md), of the master's PDO maps (firmware/od/dcf/, from
# firmware/od/jaco2_pdo.py), the DBC files (firmware/od/dbc/, with the units of
# firmware/od/jaco2_units.py) and of the arm's numbers (docs/arm.md) must equal a
# fresh generation from firmware/od/jaco2_od.py and firmware/od/jaco2_arm.py, and
# the build's generated headers (build/gen/) must not be stale.
# `make od-update` refreshes the shipped copies. Prints "N passed, N failed".
set -u
cd "$(dirname "$0")/../.."
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
pass=0
fail=0
if ! python3 firmware/od/gen_od.py --eds "$tmp/eds" --doc "$tmp/protocol.md" --c "$tmp/c" \
     --host "$tmp/host" --dcf "$tmp/dcf" --dbc "$tmp/dbc" || ! python3 firmware/od/gen_arm.py --c "$tmp/c" --doc "$tmp/arm.md"; then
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
# The DCFs: the same files (none missing, none left over), each equal.
if [ "$(cd "$tmp/dcf" && find . -name '*.dcf' | sort)" = \
     "$(cd firmware/od/dcf 2>/dev/null && find . -name '*.dcf' | sort)" ]; then
  pass=$((pass + 1)); echo "ok   firmware/od/dcf holds one DCF per map and node, no other"
else
  fail=$((fail + 1)); echo "FAIL firmware/od/dcf lacks or has extra DCF files (run: make od-update)"
fi
for f in $(cd "$tmp/dcf" && find . -name '*.dcf' | sort); do
  check "$tmp/dcf/$f" "firmware/od/dcf/${f#./}"
done
# The DBC files: one per map, none left over, each equal.
if [ "$(cd "$tmp/dbc" && ls)" = "$(cd firmware/od/dbc 2>/dev/null && ls)" ]; then
  pass=$((pass + 1)); echo "ok   firmware/od/dbc holds one DBC per map, no other"
else
  fail=$((fail + 1)); echo "FAIL firmware/od/dbc lacks or has extra DBC files (run: make od-update)"
fi
for f in $(cd "$tmp/dbc" && ls); do
  check "$tmp/dbc/$f" "firmware/od/dbc/$f"
done
check "$tmp/arm.md" docs/arm.md
# The headers the build compiled against are those the sources give now (make
# regenerates them; a stale one would mean a build that skipped the rule).
for h in co_od_gen.h co_od_table.h jaco2_od_host.hpp jaco2_pdo_map.hpp jaco2_units.hpp jaco2_arm.h; do
  if [ -f "build/gen/$h" ]; then
    check "$tmp/$(case "$h" in *.hpp) echo host ;; *) echo c ;; esac)/$h" "build/gen/$h"
  fi
done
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
cp firmware/od/gen_od.py firmware/od/protocol.md.in firmware/od/jaco2_arm.py \
   firmware/od/jaco2_pdo.py firmware/od/jaco2_units.py firmware/od/gen_dbc.py "$tmp/"
python3 "$tmp/gen_od.py" --eds "$tmp/eds2" >/dev/null
if ! cmp -s "$tmp/eds2/jaco2_big.eds" firmware/od/eds/jaco2_big.eds; then
  pass=$((pass + 1)); echo "ok   a changed source gives a different EDS"
else
  fail=$((fail + 1)); echo "FAIL a changed source gave the same EDS"
fi
# A changed number of the arm shows in the OD, the header and the page.
sed 's/"1.6", "finger"/"1.7", "finger"/' firmware/od/jaco2_arm.py >"$tmp/jaco2_arm.py"
cp firmware/od/gen_arm.py "$tmp/"
python3 "$tmp/gen_od.py" --eds "$tmp/eds3" >/dev/null && python3 "$tmp/gen_arm.py" --c "$tmp/c3" --doc "$tmp/arm3.md"
if grep -q '^DefaultValue=0x000006A4$' "$tmp/eds3/jaco2_small.eds" &&
   grep -q '^#define JACO2_SMALL_CURRENT_CAP_MA 1700$' "$tmp/c3/jaco2_arm.h" && ! cmp -s "$tmp/arm3.md" docs/arm.md; then
  pass=$((pass + 1)); echo "ok   a changed number of jaco2_arm.py reaches the EDS, the header and docs/arm.md"
else
  fail=$((fail + 1)); echo "FAIL a changed number of jaco2_arm.py did not reach the EDS, the header and docs/arm.md"
fi
# The storage's field names (C_FIELDS): named entries become named fields, and
# a name for an entry that does not exist, or a name used twice, is refused
# with the entry or the name said.
if grep -q '    uint32_t error_field\[8\];' "$tmp/c/co_od_gen.h" &&
   grep -q 'offsetof(co_od_ram_t, max_motor_speed_rpm)' "$tmp/c/co_od_table.h"; then
  pass=$((pass + 1)); echo "ok   C_FIELDS names the storage's fields (error_field[8], max_motor_speed_rpm)"
else
  fail=$((fail + 1)); echo "FAIL C_FIELDS did not name the storage's fields"
fi
cp firmware/od/jaco2_od.py "$tmp/jaco2_od.py"
printf 'C_FIELDS[(0x6099, 0)] = "nothing"\n' >>"$tmp/jaco2_od.py"
out=$(python3 "$tmp/gen_od.py" --c "$tmp/c4" 2>&1); rc=$?
cp firmware/od/jaco2_od.py "$tmp/jaco2_od.py"
printf 'C_FIELDS[(0x6062, 0)] = "statusword"\n' >>"$tmp/jaco2_od.py"
out2=$(python3 "$tmp/gen_od.py" --c "$tmp/c5" 2>&1); rc2=$?
if [ $rc -ne 0 ] && grep -q "C_FIELDS names 0x6099:0, no such entry" <<<"$out" &&
   [ $rc2 -ne 0 ] && grep -q "'statusword' named twice" <<<"$out2"; then
  pass=$((pass + 1)); echo "ok   a C_FIELDS name of no entry, or one used twice, is refused and named"
else
  fail=$((fail + 1)); echo "FAIL bad C_FIELDS: rc $rc '$out', rc $rc2 '$out2'"
fi
# The master's PDO map: no hand-kept table in the host (it includes the
# generated one), and a change of jaco2_pdo.py reaches the host's header, the
# DCFs and docs/protocol.md.
if grep -rqE 'PdoDef\{|PdoEntry\{|PdoMapEntry\{' host/; then
  fail=$((fail + 1)); echo "FAIL a PDO map is written by hand under host/ (firmware/od/jaco2_pdo.py is its source)"
else
  pass=$((pass + 1)); echo "ok   the master's PDO map comes from jaco2_pdo.py only"
fi
cp firmware/od/jaco2_od.py "$tmp/jaco2_od.py"
sed 's/(10, \[(0x2020, 1)/(20, [(0x2020, 1)/' firmware/od/jaco2_pdo.py >"$tmp/jaco2_pdo.py"
python3 "$tmp/gen_od.py" --host "$tmp/h6" --dcf "$tmp/dcf6" --doc "$tmp/protocol6.md" >/dev/null
if grep -q 'PdoMapDef{true, 20, 3, 6, 6, {{PdoMapEntry{0x2020, 1, 16, 0}' "$tmp/h6/jaco2_pdo_map.hpp" &&
   grep -A7 '^\[1803sub2\]' "$tmp/dcf6/standard/jaco2_node4.dcf" | grep -q '^ParameterValue=20$' &&
   grep -q '| TPDO4 | 0x480 + node ID | 20: every 20th SYNC |' "$tmp/protocol6.md"; then
  pass=$((pass + 1)); echo "ok   a changed map of jaco2_pdo.py reaches the host header, the DCF and docs/protocol.md"
else
  fail=$((fail + 1)); echo "FAIL a changed map of jaco2_pdo.py did not reach the host header, the DCF and docs/protocol.md"
fi
# A map the node cannot take is refused, naming the PDO and the reason.
sed 's/(0x6041, 0), (0x6061, 0), (0x6064, 0)/(0x6041, 0), (0x1000, 0), (0x6064, 0)/' \
  firmware/od/jaco2_pdo.py >"$tmp/jaco2_pdo.py"
out=$(python3 "$tmp/gen_od.py" --host "$tmp/h7" 2>&1); rc=$?
sed 's/(0x606C, 0), (0x6078, 0), (0x6077, 0)/(0x606C, 0), (0x6078, 0), (0x6077, 0), (0x6041, 0)/' \
  firmware/od/jaco2_pdo.py >"$tmp/jaco2_pdo.py"
out2=$(python3 "$tmp/gen_od.py" --host "$tmp/h8" 2>&1); rc2=$?
cp firmware/od/jaco2_pdo.py "$tmp/jaco2_pdo.py"
if [ $rc -ne 0 ] && grep -q "map standard TPDO1: 0x1000:0 cannot be mapped to a TPDO" <<<"$out" &&
   [ $rc2 -ne 0 ] && grep -q "map standard TPDO2: 10 bytes, a classic frame holds 8" <<<"$out2"; then
  pass=$((pass + 1)); echo "ok   an unmappable object or an overlong PDO in a map is refused and named"
else
  fail=$((fail + 1)); echo "FAIL bad map: rc $rc '$out', rc $rc2 '$out2'"
fi
# The physical units: one table (jaco2_units.py). The host converts with the
# generated factors (no hand-kept 1e-3 / 0.1 in its status and commands), and a
# changed factor reaches the host's header, the DBC and the EDS.
if grep -nE '(\*|/) *(1e-3|0\.001|1000\.0|0\.1|10\.0)\b' host/telemetry/telemetry.cpp |
     grep -vE 'motor_deg_per_mm' | grep -q .; then
  fail=$((fail + 1)); echo "FAIL host/telemetry/telemetry.cpp scales a raw unit by hand (use jaco2_units.hpp):"
  grep -nE '(\*|/) *(1e-3|0\.001|1000\.0|0\.1|10\.0)\b' host/telemetry/telemetry.cpp | head -5
else
  pass=$((pass + 1)); echo "ok   the host's status scales the raw units with jaco2_units.hpp only"
fi
cp firmware/od/jaco2_od.py firmware/od/jaco2_pdo.py firmware/od/gen_dbc.py "$tmp/"
sed 's/("degC", "0.1 degC", "\\u00b0C", F(1, 10))/("degC", "0.1 degC", "\\u00b0C", F(1, 100))/' \
  firmware/od/jaco2_units.py >"$tmp/jaco2_units.py"
python3 "$tmp/gen_od.py" --host "$tmp/h9" --dbc "$tmp/dbc9" --eds "$tmp/eds9" >/dev/null
cp firmware/od/jaco2_units.py "$tmp/jaco2_units.py"
if grep -q 'Scale degC{"0.1 degC", "degC", 0.01}' "$tmp/h9/jaco2_units.hpp" &&
   iconv -f cp1252 -t utf-8 "$tmp/dbc9/jaco2_standard.dbc" | grep -q 'SG_ Temperature : 0|16@1- (0.01,0) .* "°C"' &&
   grep -A12 '^\[2010\]' "$tmp/eds9/jaco2_big.eds" | grep -q '^Factor=0.01$'; then
  pass=$((pass + 1)); echo "ok   a changed factor of jaco2_units.py reaches the host header, the DBC and the EDS"
else
  fail=$((fail + 1)); echo "FAIL a changed factor of jaco2_units.py did not reach the host header, the DBC and the EDS"
fi
# A raw unit the table lacks is refused, naming the object and the unit.
sed 's/unit="0.1 degC"/unit="0.01 degC"/' firmware/od/jaco2_od.py >"$tmp/jaco2_od.py"
out=$(python3 "$tmp/gen_od.py" --dbc "$tmp/dbc10" 2>&1); rc=$?
cp firmware/od/jaco2_od.py "$tmp/jaco2_od.py"
if [ $rc -ne 0 ] && grep -q "Temperature: unit '0.01 degC' is not in firmware/od/jaco2_units.py" <<<"$out"; then
  pass=$((pass + 1)); echo "ok   a raw unit missing from jaco2_units.py is refused and named"
else
  fail=$((fail + 1)); echo "FAIL unknown unit: rc $rc '$out'"
fi
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
