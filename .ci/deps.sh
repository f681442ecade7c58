#!/usr/bin/env bash
# Installs what the project needs and is missing: Debian packages with apt (as
# root), Python packages into the project's own virtualenv (build/venv).
# Quick when everything is there already; says exactly what to do otherwise.
set -u
cd "$(dirname "$0")/.."

DEB_PKGS=(
  gcc g++ make pkg-config
  check libsubunit-dev                       # C/C++ unit tests
  libeigen3-dev liborocos-kdl-dev            # kinematics, and a peer to compare with
  libcli11-dev                               # the host commands' options (host/canopen/args.cpp)
  libglib2.0-dev                             # LCM's C library needs glib
  can-utils iproute2 util-linux kmod         # candump/cansend, ip, unshare
  qemu-system-x86 busybox-static cpio xz-utils zstd binutils  # the vcan runner's guest (docs/vcan.md)
  gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm  # Cortex-M4F build
  cppcheck clang-tidy valgrind               # lint, benchmarks
  clang-14 libclang-rt-14-dev                # make fuzz: libFuzzer (tests/fuzz)
  python3 python3-venv                       # the project's virtualenv
  default-jre-headless                       # lcm-spy
  openjdk-17-jdk-headless                    # javac: the LCM types jar for lcm-spy
)

die() { echo "deps: $*" >&2; exit 1; }

missing=()
for p in "${DEB_PKGS[@]}"; do
  dpkg-query -W -f='${Status}\n' "$p" 2>/dev/null | grep -q '^install ok installed$' || missing+=("$p")
done

if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then
    die "missing Debian packages: ${missing[*]}
  run as root:  apt-get update && apt-get install -y ${missing[*]}
  then run make again."
  fi
  echo "deps: installing Debian packages: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive; mkdir -p build
  if ! apt-get update -qq >build/apt.log 2>&1 || \
     ! apt-get install -y -qq --no-install-recommends "${missing[@]}" >>build/apt.log 2>&1; then
    tail -n 20 build/apt.log >&2
    die "apt-get could not install: ${missing[*]} (log above, whole log in build/apt.log).
  check the network and the package names, then run make again."
  fi
  rm -f build/apt.log
fi

# The virtualenv: made from Debian's python3, refreshed when the requirements change.
VENV=${JACO2_VENV:-build/venv}
REQ=${JACO2_REQUIREMENTS:-tests/requirements.txt}
STAMP=$VENV/.requirements
if [ ! -f "$STAMP" ] || ! cmp -s "$REQ" "$STAMP"; then
  PYTHON=/usr/bin/python3
  [ -x "$PYTHON" ] || PYTHON=$(command -v python3) || die "no python3 found; install python3 and python3-venv"
  if [ ! -x "$VENV/bin/python" ]; then
    echo "deps: creating the virtualenv $VENV"
    mkdir -p "$(dirname "$VENV")"
    "$PYTHON" -m venv "$VENV" || die "could not create $VENV with $PYTHON -m venv (is python3-venv installed?)"
  fi
  echo "deps: installing Python packages from $REQ into $VENV"
  piplog=$VENV/pip.log
  if ! "$VENV/bin/python" -m pip install -q --disable-pip-version-check -r "$REQ" >"$piplog" 2>&1; then
    tail -n 20 "$piplog" >&2
    die "pip could not install the packages of $REQ (log above, whole log in $piplog).
  check the network (PyPI must be reachable), then run make again."
  fi
  cp "$REQ" "$STAMP"
fi
exit 0
