#!/usr/bin/env bash
# make run: the main job. Says what it runs, then runs as much of the system
# as is built: the nine actuator nodes on a CAN bus, the host bringing the arm
# up, telemetry on LCM and a live view. Ctrl-C stops everything it started.
set -u
cd "$(dirname "$0")/../.."
BIN=build/bin

pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  wait 2>/dev/null
}
trap cleanup EXIT
trap 'exit 130' INT TERM

have() { [ -x "$BIN/$1" ]; }

echo "make run: the JACO2 arm, simulated, on a CAN bus."
echo "  simulated arm (build/bin/jaco2-sim) ...... $(have jaco2-sim && echo built || echo 'not built yet (simulator issue)')"
echo "  actuator node (build/bin/jaco2-node) ..... $(have jaco2-node && echo built || echo 'not built yet (CANopen issue)')"
echo "  host CLI      (build/bin/jaco2) .......... $(have jaco2 && echo built || echo 'not built yet (host issue)')"
echo

if have jaco2; then
  echo "Forward kinematics of the seed's reset pose [180, 180, 180, 180, 180, 180] (jaco2 fk):"
  "$BIN/jaco2" fk --deg 180 180 180 180 180 180
  echo
fi

echo "The firmware core on a Cortex-M4F (qemu mps2-an386):"
qemu-system-arm -M mps2-an386 -nographic -monitor none \
  -semihosting-config enable=on,target=native -kernel build/arm/fw-mps2-an386.elf
echo
echo "The bus, the host bring-up and the live telemetry view start here once the"
echo "simulator and host issues land; nothing else is running."
