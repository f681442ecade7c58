#!/usr/bin/env bash
# make lint: cppcheck and clang-tidy over firmware/ (core, include, can, boards)
# and the reference plant (sim/physics/ref_plant.c).
# Any finding fails. Prints a closing "N passed, N failed" (one per tool) so
# it also runs as a suite of make test.
set -u
cd "$(dirname "$0")/../.."
# firmware/ and the reference plant, which boards, self-test and benches build in
mapfile -t srcs < <(find firmware -name '*.c' | sort; echo sim/physics/ref_plant.c)
pass=0 fail=0
inc=(-Ifirmware/include -Ifirmware/core -Ifirmware/canopen -Ifirmware/node -Ifirmware/selftest -Ifirmware/can -Isim/physics -Ibuild/gen)

echo "== cppcheck ($(cppcheck --version)) on ${#srcs[@]} files"
if cppcheck --quiet --error-exitcode=1 --std=c11 --enable=warning,style,performance,portability \
     --inline-suppr --suppress=missingIncludeSystem --suppress=unusedFunction \
     -DFW_CFG_TICK_HZ=1000 "${inc[@]}" "${srcs[@]}"; then
  pass=$((pass + 1)); echo "cppcheck: no findings"
else
  fail=$((fail + 1)); echo "cppcheck: findings above"
fi

echo "== clang-tidy ($(clang-tidy --version | grep -m1 -o 'version [0-9.]*'))"
host_srcs=() arm_srcs=()
for f in "${srcs[@]}"; do
  case $f in firmware/boards/qemu-mps2/*|firmware/boards/stm32g4/*) arm_srcs+=("$f") ;; *) host_srcs+=("$f") ;; esac
done
tidy_ok=1
if [ ${#host_srcs[@]} -gt 0 ]; then
  clang-tidy --quiet "${host_srcs[@]}" -- -std=c11 -DFW_CFG_TICK_HZ=1000 "${inc[@]}" || tidy_ok=0
fi
if [ ${#arm_srcs[@]} -gt 0 ]; then
  # The qemu and STM32G4 boards are Cortex-M code (inline asm): check them for that target.
  clang-tidy --quiet "${arm_srcs[@]}" -- -std=c11 --target=arm-none-eabi -mcpu=cortex-m4 -mthumb \
    -mfloat-abi=hard -ffreestanding -nostdlibinc -isystem /usr/lib/arm-none-eabi/include \
    -DFW_CFG_TICK_HZ=1000 "${inc[@]}" || tidy_ok=0
fi
if [ $tidy_ok -eq 1 ]; then pass=$((pass + 1)); echo "clang-tidy: no findings"; else fail=$((fail + 1)); echo "clang-tidy: findings above"; fi
echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
