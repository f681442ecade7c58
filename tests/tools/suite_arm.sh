#!/usr/bin/env bash
# Suite "firmware_arm": the Cortex-M4F build of the firmware core.
#  1. its footprint, and no heap functions in the image (tests/tools/arm_size.sh);
#  2. the image runs under qemu-system-arm (mps2-an386): the core's scenario
#     (firmware/selftest) breaks no rule on the Cortex-M4F;
#  3. the host build of the same scenario prints the same lines, bit for bit
#     (same positions, currents and per-tick output hashes).
set -u
cd "$(dirname "$0")/../.."
ARM=build/arm
pass=0 fail=0
if tests/tools/arm_size.sh "$ARM/libfwcore.a" "$ARM/fw-mps2-an386.elf"; then
  pass=$((pass + 1))
else
  fail=$((fail + 1)); echo "FAIL: footprint/heap check"
fi
out=$(timeout 60 qemu-system-arm -M mps2-an386 -nographic -monitor none \
        -semihosting-config enable=on,target=native -kernel "$ARM/fw-mps2-an386.elf" 2>&1)
rc=$?
echo "$out"
if [ $rc -eq 0 ]; then
  pass=$((pass + 1))
else
  fail=$((fail + 1)); echo "FAIL: the qemu image exited with status $rc"
fi
host=$(build/tests/fw_scenario_host 2>&1); hrc=$?
arm_lines=$(echo "$out" | grep '^node ')
if [ $hrc -eq 0 ] && [ -n "$arm_lines" ] && [ "$arm_lines" = "$host" ]; then
  pass=$((pass + 1))
  echo "@@ the core's scenario: $(echo "$arm_lines" | wc -l) actuators, Cortex-M4F (qemu) and host x86-64 agree bit for bit"
else
  fail=$((fail + 1)); echo "FAIL: the host build and the Cortex-M4F build disagree (host exit $hrc):"
  diff <(echo "$host") <(echo "$arm_lines")
fi
echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
