#!/usr/bin/env bash
# Suite "firmware_arm": the Cortex-M4F build of the firmware core.
#  1. its footprint, and no heap functions in the image (tests/tools/arm_size.sh);
#  2. the image runs under qemu-system-arm (mps2-an386) and its own checks pass.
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
echo "@@ $(echo "$out" | grep -m1 -E 'checks|FPU' || echo 'no output from the image')"
echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
