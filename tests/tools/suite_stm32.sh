#!/usr/bin/env bash
# Suite "firmware_stm32": the STM32G474 reference board's image
# (firmware/boards/stm32g4, built by `make firmware-arm-build`).
#  1. its size (flash, RAM), no heap functions in it;
#  2. the vector table: SysTick and FDCAN1's two interrupt lines (IRQ 21, 22)
#     point at the board's handlers, the initial stack pointer into SRAM;
#  3. nothing linked into the parameter storage's pages (0x0807F000-0x0807FFFF).
# The driver's logic is tested on the host: build/tests/test_stm32_fdcan.
set -u
cd "$(dirname "$0")/../.."
elf=build/arm/fw-stm32g474-node.elf
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }
if [ ! -f "$elf" ]; then
  echo "FAIL: $elf missing: run make firmware-arm-build"; echo "0 passed, 1 failed"; exit 1
fi
arm-none-eabi-size "$elf" | sed 's/^/  /'
read -r text data bss _ < <(arm-none-eabi-size "$elf" | tail -n 1)
echo "@@ STM32G474 node image (FDCAN, IWDG, flash parameters): flash $((text + data)) B of 508 KiB, RAM $((data + bss)) B of 96 KiB (incl. 8 KiB stack)"
heap=$(arm-none-eabi-nm "$elf" | awk '$3 ~ /^(_?malloc|_?free|_malloc_r|_free_r|_?calloc|_?realloc|_sbrk)$/ {print $3}')
if [ -z "$heap" ]; then ok; else bad "the image links heap functions: $heap"; fi

sym() { arm-none-eabi-nm "$elf" | awk -v s="$1" '$3 == s {print $1}'; }
# word k of the vector table (little-endian), as 8 hex digits
vec() {
  arm-none-eabi-objcopy -O binary -j .isr_vector "$elf" /dev/stdout 2>/dev/null |
    od -An -tx4 -v -w4 -j $(( $1 * 4 )) -N 4 | tr -d ' '
}
thumb() { printf '%08x' $(( 0x$1 | 1 )); }
for pair in "15 SysTick_Handler" "37 Fdcan1It0_Handler" "38 Fdcan1It1_Handler" "1 Reset_Handler"; do
  set -- $pair
  want=$(thumb "$(sym "$2")"); got=$(vec "$1")
  if [ "$got" = "$want" ]; then ok; else bad "vector $1 is $got, not $2 ($want)"; fi
done
sp=$(vec 0)
if [ $(( 0x$sp )) -gt $(( 0x20000000 )) ] && [ $(( 0x$sp )) -le $(( 0x20018000 )) ]; then ok
else bad "initial stack pointer 0x$sp outside SRAM1+SRAM2"; fi

in_store=$(arm-none-eabi-objdump -h "$elf" | awk '$4 ~ /^0807f/ {print $2}')
if [ -z "$in_store" ]; then ok; else bad "sections in the storage pages: $in_store"; fi
echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
