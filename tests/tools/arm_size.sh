#!/usr/bin/env bash
# Prints the Cortex-M4F footprint of the firmware core and of the qemu image,
# and fails if the image links malloc/free (the core must use no heap).
#   tests/tools/arm_size.sh LIBFWCORE.a IMAGE.elf
set -euo pipefail
lib=$1 elf=$2
echo "firmware core for Cortex-M4F (arm-none-eabi-gcc -Os, -mfloat-abi=hard -mfpu=fpv4-sp-d16):"
if [ -n "$(arm-none-eabi-ar t "$lib")" ]; then
  arm-none-eabi-size -t "$lib" | sed 's/^/  /'
  read -r text data bss _ < <(arm-none-eabi-size -t "$lib" | tail -n 1)
  echo "@@ firmware core on Cortex-M4F: flash $((text + data)) B, RAM (static) $((data + bss)) B"
else
  echo "  (no object in the core yet)"
fi
echo "qemu mps2-an386 image (core + board + startup):"
arm-none-eabi-size "$elf" | sed 's/^/  /'
read -r text data bss _ < <(arm-none-eabi-size "$elf" | tail -n 1)
echo "@@ Cortex-M4F image: flash $((text + data)) B, RAM $((data + bss)) B (incl. 16 KiB stack)"
heap=$(arm-none-eabi-nm "$elf" | awk '$3 ~ /^(_?malloc|_?free|_malloc_r|_free_r|_?calloc|_?realloc|_sbrk)$/ {print $3}')
if [ -n "$heap" ]; then
  echo "arm_size: the image links heap functions: $heap" >&2
  exit 1
fi
echo "no malloc/free/sbrk in the image"
