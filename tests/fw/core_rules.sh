#!/usr/bin/env bash
# The firmware core's structural rules, checked on its sources and on its
# Cortex-M4F objects (built by `make test` before the suites run):
#   1. no OS or vendor header: firmware/core, firmware/canopen,
#      firmware/node and firmware/include include only <stdint.h>
#      <stdbool.h> <stddef.h> <string.h> (<stdatomic.h> in firmware/node, the
#      lock-free queues; <stdlib.h> for the non-GCC FW_ASSERT fallback),
#      besides the project's own headers;
#   2. no mutable global or static: no .data/.bss symbol in any core object;
#   3. no heap: no malloc/calloc/realloc/free/sbrk referenced;
#   4. no double precision or 64-bit float conversion helpers
#      (__aeabi_d*, __aeabi_[lu]l2f, ...) referenced by the core;
#   5. no stdio (printf, puts, ...) in the core.
# Prints one line per rule and a closing "N passed, N failed".
set -u
cd "$(dirname "$0")/../.."
ARM_OBJ=build/arm/obj
pass=0 fail=0
ok()  { pass=$((pass + 1)); echo "ok    $1"; }
bad() { fail=$((fail + 1)); echo "FAIL  $1"; echo "$2" | sed 's/^/      /'; }

dirs="firmware/core firmware/canopen firmware/node firmware/include"
srcs=$(for d in $dirs; do ls $d/*.c $d/*.h 2>/dev/null; done)
hits=$(grep -nE '^\s*#\s*include\s*<' $srcs | grep -vE '<(stdint|stdbool|stddef|string)\.h>' |
       grep -vE 'fw_types\.h:.*<stdlib\.h>' | grep -vE '^firmware/node/[^:]*:[0-9]+:.*<stdatomic\.h>')
if [ -z "$hits" ]; then ok "no OS/vendor header in $(echo $dirs | sed 's/ /, /g')"; else bad "headers" "$hits"; fi
# The node loop and the CANopen stack are in the ARM objects below; a folder
# without an object there would escape rules 2 to 5.
for d in firmware/canopen firmware/node; do
  for c in $(ls $d/*.c 2>/dev/null); do
    o=$ARM_OBJ/$(basename "${c%.c}").o
    [ -f "$o" ] || bad "objects" "$c has no Cortex-M4F object $o (firmware/firmware.mk)"
  done
done

if ! ls $ARM_OBJ/*.o >/dev/null 2>&1; then
  bad "objects" "no $ARM_OBJ/*.o: run make firmware-arm-build first"
else
  data=$(for o in $ARM_OBJ/*.o; do arm-none-eabi-nm "$o" | awk -v o="$(basename "$o")" '$2 ~ /^[bBdDcC]$/ { print o ": " $3 }'; done)
  if [ -z "$data" ]; then ok "no mutable global or static (.data/.bss) in $(ls $ARM_OBJ/*.o | wc -l) core objects"
  else bad "mutable statics" "$data"; fi
  undef=$(for o in $ARM_OBJ/*.o; do arm-none-eabi-nm -u "$o" | awk -v o="$(basename "$o")" '{ print o ": " $2 }'; done)
  heap=$(echo "$undef" | grep -E ': (malloc|calloc|realloc|free|_sbrk|sbrk|_malloc_r|_free_r)$')
  if [ -z "$heap" ]; then ok "no heap (malloc/free/sbrk) referenced"; else bad "heap" "$heap"; fi
  dbl=$(echo "$undef" | grep -E ': __aeabi_(d[a-z0-9]+|[ul]?l2f|f2[ul]?lz|i2d|ui2d|f2d|d2f)$')
  if [ -z "$dbl" ]; then ok "no double precision or 64-bit float helpers"; else bad "double/64-bit float" "$dbl"; fi
  stdio=$(echo "$undef" | grep -E ': (printf|puts|putchar|fprintf|sprintf|snprintf|fputs|fwrite)$')
  if [ -z "$stdio" ]; then ok "no stdio"; else bad "stdio" "$stdio"; fi
fi
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
