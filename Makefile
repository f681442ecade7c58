# JACO2 actuator controllers on a CAN bus -- the one entry point.
#
#   make run     the main job (simulated arm, host, telemetry, live view)
#   make test    installs what is missing, builds everything, runs every suite
#   make help    lists every target
#
# Build outputs go to build/, binaries to build/bin/. Each area keeps its own
# rules in a fragment (firmware/firmware.mk, host/rules.mk, ...), included below
# in the order FRAGMENTS gives.

SHELL        := /bin/bash
.DEFAULT_GOAL := all

BUILD        := build
BIN          := $(BUILD)/bin
GEN          := $(BUILD)/gen
OBJ          := $(BUILD)/obj
TBIN         := $(BUILD)/tests
VENV         := $(BUILD)/venv
CACHE        := $(BUILD)/cache
PY           := $(VENV)/bin/python

CC           := gcc
CXX          := g++

WARN         := -Wall -Wextra -Werror -Wconversion -Wsign-conversion \
                -Wdouble-promotion -Wshadow
# Every host build of the project is instrumented: the suites run what is built.
# The optimised build of what `make run` runs (build/opt/, below) is the same
# rules again with SAN empty and OPTFLAGS at -O2. float-cast-overflow: a float
# past an integer's range converted (undefined in C), which gcc's "undefined"
# leaves out (clang's fuzzing builds have it).
SAN          := -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all \
                -fno-omit-frame-pointer
# Debug information: line tables (-g1) by default, what a sanitizer's report,
# a backtrace and perf need (function, file and line); `make DEBUGFLAGS=-g ...`
# for gdb's variables. Full -g made the C++ compilations about a third slower
# (host/canopen/args.cpp with CLI11: 27 s against 18 s; docs/performance.md).
DEBUGFLAGS   ?= -g1
OPTFLAGS     := $(DEBUGFLAGS) -O1
# Control rate of the firmware core (ticks per second), set per build.
FW_TICK_HZ   ?= 1000

# Floating-point contraction is off on every target, so that the host build
# and the Cortex-M4F build of the core compute bit-identical results: every
# build of the core (sanitized, optimised, ARM, benches) uses FW_FPFLAGS.
FW_FPFLAGS   := -ffp-contract=off
CFLAGS_FW    := -std=c11 $(WARN) $(OPTFLAGS) $(SAN) $(FW_FPFLAGS) -DFW_CFG_TICK_HZ=$(FW_TICK_HZ) \
                -Ifirmware/include -Ifirmware/canopen -Ifirmware/node -I$(GEN)
CXXFLAGS_HOST := -std=c++17 $(WARN) $(OPTFLAGS) $(SAN)
LDFLAGS_SAN  := $(SAN)

CHECK_CFLAGS := $(shell pkg-config --cflags check 2>/dev/null)
CHECK_LIBS   := $(shell pkg-config --libs check 2>/dev/null)

# LCM comes from the `lcm` wheel in the project's venv (no pkg-config file):
# headers, liblcm.a, lcm-gen and lcm-spy live under its site-packages.
LCM_SP       := $(firstword $(wildcard $(VENV)/lib/python3*/site-packages))
LCM_CFLAGS   := -I$(LCM_SP)/include
LCM_LIBS     := $(LCM_SP)/lib/liblcm.a $(shell pkg-config --libs glib-2.0 2>/dev/null) -lpthread
LCM_GEN      := $(LCM_SP)/bin/lcm-gen
# Goals that build host code need LCM from the venv: before `make deps` has
# made it, say so instead of failing on a missing lcm/lcm.h. These goals run
# .ci/deps.sh themselves first, or need no LCM.
DEPS_FREE_GOALS := help deps test run bench soak fuzz faults faults-load firmware-arm doc-sizes lint clean distclean
ifeq ($(LCM_SP),)
ifneq ($(filter-out $(DEPS_FREE_GOALS),$(or $(MAKECMDGOALS),all)),)
$(error no virtualenv at $(VENV), so no LCM to build against: run `make deps` first (as root it installs the Debian packages too; `make test` and `make run` do it themselves), then make $(or $(MAKECMDGOALS),all) again)
endif
endif
# The host commands' options are parsed by CLI11 (libcli11-dev, header-only).
ifeq ($(wildcard /usr/include/CLI/CLI.hpp),)
ifneq ($(filter-out $(DEPS_FREE_GOALS),$(or $(MAKECMDGOALS),all)),)
$(error no CLI11 (/usr/include/CLI/CLI.hpp, Debian package libcli11-dev) for the host commands' options: run `make deps` first (as root it installs it; as another user it names the apt-get command), then make $(or $(MAKECMDGOALS),all) again)
endif
endif

# Filled in by the fragments: binaries that `make all` builds, unit-test
# programs (each one is a suite of `make test`).
ALL_TARGETS  :=
UNIT_TESTS   :=

# The reference plant's source list first: fragments read before sim/physics's use it.
# Every fragment, in this order: make expands a rule's prerequisites when it
# reads the rule, so a fragment may use the variables of the fragments above
# it (the source lists, libraries and generated headers it depends on), never
# of those below. A new fragment goes into this list (make stops otherwise).
FRAGMENTS    := sim/physics/ref_plant.mk firmware/firmware.mk tests/tests.mk \
                firmware/can/rules.mk firmware/core-bench/rules.mk firmware/od/rules.mk \
                firmware/boards/linux-node/node.mk firmware/boards/stm32g4/rules.mk \
                firmware/selftest/rules.mk \
                host/rules.mk host/canopen/rules.mk host/telemetry/rules.mk \
                sim/board/rules.mk sim/bus/rules.mk sim/launch/rules.mk sim/physics/rules.mk \
                tests/fuzz/rules.mk
UNLISTED     := $(filter-out $(FRAGMENTS),$(shell find firmware host sim tests -name '*.mk'))
ifneq ($(UNLISTED),)
$(error Makefile: $(UNLISTED) not in FRAGMENTS; add it there, after the fragments it uses)
endif
include $(FRAGMENTS)

# ---- the optimised build: what `make run` runs ------------------------------
# build/opt/bin/: the programs of the main job (the host daemon and live view
# `jaco2`, the simulated arm `jaco2-sim` and its nodes, the minimal node
# `jaco2-node`, the bus `jaco2-bus`, the master's command line
# `jaco2-master-demo`) at -O2 without sanitizers, made by the
# rules above in a make of their own (BUILD=build/opt, SAN empty): ASan's
# quarantine grows a long-running process without bound, and nine sanitized
# nodes at 1 kHz do not keep real time on a slow machine. The suites run the
# sanitized builds; make_run, scenarios --vcan, e2e_master (in a qemu guest)
# and telemetry --sim these.
OPT_BUILD    := $(BUILD)/opt
OPT_BIN      := $(OPT_BUILD)/bin
OPT_PROGRAMS := jaco2 jaco2-node jaco2-bus jaco2-sim jaco2-sim-node jaco2-master-demo
.PHONY: opt opt-programs
ifeq ($(OPT_SUBMAKE),)
ALL_TARGETS  += opt
opt:
	@$(MAKE) --no-print-directory OPT_SUBMAKE=1 BUILD=$(OPT_BUILD) VENV=$(VENV) CACHE=$(CACHE) \
	  SAN= OPTFLAGS="$(DEBUGFLAGS) -O2 -Wno-stringop-truncation" opt-programs
$(addprefix $(OPT_BIN)/,$(OPT_PROGRAMS)): opt
else
opt-programs: $(addprefix $(BIN)/,$(OPT_PROGRAMS))
	@echo "make opt: $(BIN) holds $(OPT_PROGRAMS) (-O2, no sanitizers)"
endif

.PHONY: help all deps test run bench soak fuzz faults faults-load firmware-arm lint clean distclean

help:
	@echo "make run           the main job: simulated arm, host, LCM telemetry, live view"
	@echo "make test          install what is missing, build everything, run every suite"
	@echo "                   (TEST_JOBS=N: up to N suites at a time within the cores, default"
	@echo "                   3 with 2 cores or more, tests/run_suites.sh -j N; the build before"
	@echo "                   them: BUILD_JOBS jobs, default the cores; DEBUGFLAGS=-g for gdb)"
	@echo "make all           build everything (host builds use ASan + UBSan; build/opt/bin: -O2)"
	@echo "make opt           the optimised programs make run runs (build/opt/bin)"
	@echo "make deps          install what is missing (Debian packages, the project's venv)"
	@echo "make firmware-arm  cross-compile firmware/core for Cortex-M4F and print its size"
	@echo "make doc-sizes     write the Cortex-M4F sizes the build measures into docs/*.md"
	@echo "make lint          cppcheck and clang-tidy on firmware/"
	@echo "make bench         benchmarks (figures, never pass/fail): one table (the SYNC"
	@echo "                   rate rows for BENCH_RATE_SECONDS, default 20; the goal's is 60)"
	@echo "make soak          nine nodes + host at the highest rate the bus allows, an hour:"
	@echo "                   statuses per SYNC, late cycles, RSS and descriptors (SOAK_SECONDS)"
	@echo "make fuzz          every libFuzzer harness for FUZZ_SECONDS (60) each (tests/fuzz),"
	@echo "                   or for FUZZ_RUNS executions each (FUZZ_RUNS=50000000: the goal)"
	@echo "                   (FUZZ_LEDGER=1: merged into the corpora and counted in tests/fuzz/ledger.tsv,"
	@echo "                   FUZZ_IDLE=1: on idle CPU only); make fuzz-commit: commits what it added"
	@echo "make faults        the fault campaign at 20 seeds, 100 bring-ups at 5 % frame loss:"
	@echo "                   table in build/faults/table.md"
	@echo "make faults-load   100 fault-free real-time runs under CPU load (~13 min): same table"
	@echo "make spy          lcm-spy decoding every JACO2_* channel (needs a display)"
	@echo "make clean         remove build outputs (keeps build/venv and build/cache)"
	@echo "make distclean     remove all of build/"
	@echo ""
	@echo "variables: FW_TICK_HZ=$(FW_TICK_HZ) (firmware control rate)"

deps:
	@.ci/deps.sh

all: $(ALL_TARGETS) $(UNIT_TESTS)

# One line per suite, then the total. The suites are listed in tests/suites.txt
# plus every unit-test program. The build before the suites runs BUILD_JOBS
# jobs at a time (the machine's cores), unless make was given -j itself (its
# jobserver is used then). Up to TEST_JOBS suites at a time (tests/run_suites.sh
# -j: the longest first, one @heavy suite at a time, within the cores: a heavy
# or @cpu suite takes one, any other half of one; docs/build.md): three where
# there are two cores or more, so that two light suites, which mostly wait, run
# on one core while a qemu guest or the fault campaign keeps the other busy
# (docs/performance.md, "make test"), one on a single core.
NPROC      := $(shell nproc 2>/dev/null || echo 1)
BUILD_JOBS ?= $(NPROC)
TEST_JOBS  ?= $(if $(filter 1,$(NPROC)),1,3)
# Its times (the build's, the suites', the whole) go to
# build/test-logs/make_test.txt for make bench's row (tests/bench/bench_make_test.sh).
test:
	@mkdir -p $(BUILD)/test-logs && date +%s.%N >$(BUILD)/test-logs/.make_test_start
	@.ci/deps.sh
	@$(MAKE) --no-print-directory $(if $(filter -j% --jobserver%,$(MAKEFLAGS)),,-j$(BUILD_JOBS)) all firmware-arm-build
	@MAKE_TEST_START=$$(cat $(BUILD)/test-logs/.make_test_start) MAKE_TEST_BUILT=$$(date +%s.%N) \
	  tests/run_suites.sh -j $(TEST_JOBS) $(UNIT_TESTS)

run:
	@.ci/deps.sh
	@$(MAKE) --no-print-directory all firmware-arm-build
	@host/scripts/run.sh

bench:
	@.ci/deps.sh
	@$(MAKE) --no-print-directory all
	@tests/bench/run.sh

# The whole system at the highest SYNC rate the bus allows for SOAK_SECONDS
# (an hour): figures only (tests/bench/soak.sh).
SOAK_SECONDS ?= 3600
soak:
	@.ci/deps.sh
	@$(MAKE) --no-print-directory all
	@tests/bench/soak.sh $(SOAK_SECONDS)

faults:
	@.ci/deps.sh
	@$(MAKE) --no-print-directory all
	@tests/faults/run.sh --seeds 20 --all --bringup 100 --load 0 --table $(BUILD)/faults/table.md

faults-load:
	@.ci/deps.sh
	@$(MAKE) --no-print-directory all
	@tests/faults/run.sh --seeds 0 --bringup 0 --load 100 --no-lockstep-check \
		--table $(BUILD)/faults/table.md

lint: $(FW_GEN)
	@tests/tools/lint.sh

clean:
	rm -rf $(BIN) $(GEN) $(OBJ) $(TBIN) $(BUILD)/arm $(BUILD)/vcan-out $(OPT_BUILD)

distclean:
	rm -rf $(BUILD)
