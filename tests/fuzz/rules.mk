# tests/fuzz/: a libFuzzer harness per parser (tests/fuzz/README.md). Each
# harness fuzz_NAME.c (or .cpp) is built twice:
#   - $(TBIN)/fuzz_NAME_replay: gcc with the test build's sanitizers and
#     tests/fuzz/replay.c as main -- `make test` (suite fuzz_replay) runs it
#     over the checked-in corpus tests/fuzz/corpus/NAME and every past finding
#     tests/fuzz/findings/NAME;
#   - $(BUILD)/fuzz/fuzz_NAME: clang with -fsanitize=fuzzer,address,undefined,
#     for `make fuzz` only (tests/fuzz/run.sh).
# The sources each harness needs are the libraries' own source lists, so the
# two builds compile the same code.
FUZZ_DIR     := $(BUILD)/fuzz
FUZZ_CC      := clang-14
FUZZ_CXX     := clang++-14
FUZZ_SAN     := -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -g -O1
FUZZ_C_NAMES := node canlog canbus sbc busproto
FUZZ_CXX_NAMES := master text pose
FUZZ_NAMES   := $(FUZZ_C_NAMES) $(FUZZ_CXX_NAMES)
FUZZ_REPLAYS := $(patsubst %,$(TBIN)/fuzz_%_replay,$(FUZZ_NAMES))
FUZZ_BINS    := $(patsubst %,$(FUZZ_DIR)/fuzz_%,$(FUZZ_NAMES))
FUZZ_REPLAY_OBJ := $(OBJ)/fuzz/replay.o
FUZZ_HDR     := tests/fuzz/fuzz_input.h

ALL_TARGETS  += $(FUZZ_REPLAYS)

# What each harness links besides itself: the sanitized libraries for the
# replay build, their sources for the fuzzer build.
FUZZ_node_LIBS   := $(FW_LIB)
FUZZ_node_SRC    := $(FW_SRC) $(FWCO_SRC) $(FWNODE_SRC) $(REFPLANT_SRC)
FUZZ_node_CFLAGS := -std=c11 -DFW_CFG_TICK_HZ=$(FW_TICK_HZ) -Ifirmware/include -Ifirmware/core \
                    -Ifirmware/canopen -Ifirmware/node -I$(GEN) $(REFPLANT_INC)
FUZZ_canlog_LIBS   := $(CAN_LIB)
FUZZ_canlog_SRC    := $(CAN_SRC)
FUZZ_canlog_CFLAGS := -std=gnu11 $(CAN_INC) -Ifirmware/include
FUZZ_canbus_LIBS   := $(CAN_LIB)
FUZZ_canbus_SRC    := $(CAN_SRC)
FUZZ_canbus_CFLAGS := -std=gnu11 $(CAN_INC) -Ifirmware/include -pthread
FUZZ_sbc_LIBS      := $(SIMBUS_LIB) $(CAN_LIB)
FUZZ_sbc_SRC       := $(SIMBUS_SRC) $(CAN_SRC)
FUZZ_sbc_CFLAGS    := -std=gnu11 $(CAN_INC) -Ifirmware/include -Isim/bus
# busproto includes sim/bus/jaco2_bus.c (the server's own static functions)
FUZZ_busproto_LIBS   := $(SIMBUS_LIB) $(CAN_LIB)
FUZZ_busproto_SRC    := $(SIMBUS_SRC) $(CAN_SRC)
FUZZ_busproto_CFLAGS := -std=gnu11 $(CAN_INC) -Ifirmware/include -Isim/bus -DJACO2_BUS_EMBED
FUZZ_master_LIBS   := $(MASTER_LIB) $(CAN_LIB)
FUZZ_master_SRC    := $(MASTER_SRC) $(MASTER_TSUP) $(CAN_SRC)
FUZZ_master_CFLAGS := -std=c++17 -Ihost $(CAN_INC) -Ifirmware/include -I$(GEN) -Itests/host/support
FUZZ_text_LIBS     := $(MASTER_LIB) $(CAN_LIB)
FUZZ_text_SRC      := $(MASTER_SRC) $(CAN_SRC)
FUZZ_text_CFLAGS   := $(FUZZ_master_CFLAGS)

# pose: host/cli/cli.cpp alone, not the whole command: its subcommand table
# refers to every cmd_NAME, which a generated file of stubs stands in for
# (one per `int cmd_NAME(int argc, char **argv);` of cli.hpp, so a new
# subcommand needs nothing here).
FUZZ_pose_LIBS     := $(KIN_LIB) $(MASTER_LIB)
FUZZ_pose_SRC      := host/cli/cli.cpp $(KIN_SRC) host/canopen/text.cpp host/canopen/args.cpp
FUZZ_pose_CFLAGS   := -std=c++17 $(HOST_INC)
FUZZ_POSE_STUBS    := $(OBJ)/fuzz/pose_stubs.cpp
$(FUZZ_POSE_STUBS): host/cli/cli.hpp tests/fuzz/rules.mk
	@mkdir -p $(@D)
	{ echo '/* made by tests/fuzz/rules.mk: the subcommands, for fuzz_pose */'; \
	  echo '#include "cli.hpp"'; echo 'namespace jaco2::cli {'; \
	  sed -n 's/^int \(cmd_[a-z0-9_]*\)(int argc, char \*\*argv);$$/int \1(int, char **) { return 2; }/p' $<; \
	  echo '}'; } >$@

# each harness's libraries (replay) and sources (fuzzer) as prerequisites
$(foreach n,$(FUZZ_NAMES),$(eval $(TBIN)/fuzz_$(n)_replay: $(FUZZ_$(n)_LIBS)))
$(foreach n,$(FUZZ_NAMES),$(eval $(FUZZ_DIR)/fuzz_$(n): $(FUZZ_$(n)_SRC)))
$(FUZZ_DIR)/fuzz_busproto $(TBIN)/fuzz_busproto_replay: sim/bus/jaco2_bus.c $(SIMBUS_HDR)
FUZZ_DEPS := $(FUZZ_HDR) $(FW_GEN) $(FW_HDRS) $(CAN_HDR) tests/fuzz/rules.mk

$(FUZZ_REPLAY_OBJ): tests/fuzz/replay.c tests/fuzz/rules.mk
	@mkdir -p $(@D)
	$(CC) -std=gnu11 $(WARN) $(OPTFLAGS) $(SAN) -c $< -o $@

$(TBIN)/fuzz_%_replay: tests/fuzz/fuzz_%.c $(FUZZ_REPLAY_OBJ) $(FUZZ_DEPS)
	@mkdir -p $(@D)
	$(CC) $(WARN) $(OPTFLAGS) $(SAN) $(FW_FPFLAGS) $(FUZZ_$*_CFLAGS) -Itests/fuzz \
	  $< $(FUZZ_REPLAY_OBJ) $(if $(filter node,$*),$(REFPLANT_SRC)) $(FUZZ_$*_LIBS) -lm \
	  $(LDFLAGS_SAN) -o $@

$(TBIN)/fuzz_%_replay: tests/fuzz/fuzz_%.cpp $(FUZZ_REPLAY_OBJ) $(FUZZ_DEPS) $(MASTER_HDR) \
                       $(MASTER_THDR) $(MASTER_TSUP_OBJ) $(OD_HOST_HDR) $(ARMSPEC_HDR)
	@mkdir -p $(@D)
	$(CXX) $(WARN) $(OPTFLAGS) $(SAN) $(FUZZ_$*_CFLAGS) -Itests/fuzz $< $(MASTER_TSUP_OBJ) \
	  $(FUZZ_REPLAY_OBJ) $(FUZZ_$*_LIBS) -lm $(LDFLAGS_SAN) -o $@

# C harnesses: each source compiled alone, with coverage and comparison
# tracing (what libFuzzer's mutations learn from), except the test's own
# plant (FUZZ_NOCOV: sanitized only, it is not under test), the firmware
# core's control code and the CAN library's bit counter (FUZZ_NOCMP:
# coverage without comparison tracing; the core compares physical values
# every tick, and tracing them cost the node harness half its time;
# canbits.c counts every frame's stuffed bits one by one, traced a quarter
# of the sbc harness's time, 2026-12-18).
FUZZ_NOCOV := $(REFPLANT_SRC)
FUZZ_NOCMP := $(FW_SRC) firmware/can/canbits.c
FUZZ_C_FLAGS = -fno-sanitize-recover=all -g -O1 $(FW_FPFLAGS) $(FUZZ_$*_CFLAGS) -Itests/fuzz
$(FUZZ_DIR)/fuzz_%: tests/fuzz/fuzz_%.c $(FUZZ_DEPS)
	@rm -rf $(@D)/obj-$* && mkdir -p $(@D)/obj-$*
	for c in $(filter $(FUZZ_NOCOV),$(FUZZ_$*_SRC)); do \
	  $(FUZZ_CC) -fsanitize=address,undefined $(FUZZ_C_FLAGS) \
	    -c $$c -o $(@D)/obj-$*/$$(basename $$c .c).o || exit 1; done
	for c in $(filter $(FUZZ_NOCMP),$(FUZZ_$*_SRC)); do \
	  $(FUZZ_CC) -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-coverage=trace-cmp \
	    $(FUZZ_C_FLAGS) -c $$c -o $(@D)/obj-$*/$$(basename $$c .c).o || exit 1; done
	for c in $(filter-out $(FUZZ_NOCOV) $(FUZZ_NOCMP),$(FUZZ_$*_SRC)); do \
	  $(FUZZ_CC) -fsanitize=fuzzer-no-link,address,undefined $(FUZZ_C_FLAGS) \
	    -c $$c -o $(@D)/obj-$*/$$(basename $$c .c).o || exit 1; done
	$(FUZZ_CC) $(FUZZ_SAN) $(FW_FPFLAGS) $(FUZZ_$*_CFLAGS) -Itests/fuzz $< $(@D)/obj-$*/*.o -lm -o $@

$(TBIN)/fuzz_pose_replay: tests/fuzz/fuzz_pose.cpp $(FUZZ_REPLAY_OBJ) $(FUZZ_DEPS) $(FUZZ_POSE_STUBS) \
                          host/cli/cli.cpp host/cli/cli.hpp $(OD_HOST_HDR) $(ARMSPEC_HDR)
	@mkdir -p $(@D)
	$(CXX) $(WARN) $(OPTFLAGS) $(SAN) $(FUZZ_pose_CFLAGS) -Itests/fuzz $< host/cli/cli.cpp \
	  $(FUZZ_POSE_STUBS) $(FUZZ_REPLAY_OBJ) $(FUZZ_pose_LIBS) -lm $(LDFLAGS_SAN) -o $@

$(FUZZ_DIR)/fuzz_pose: tests/fuzz/fuzz_pose.cpp $(FUZZ_DEPS) $(FUZZ_POSE_STUBS) host/cli/cli.hpp \
                       $(OD_HOST_HDR) $(ARMSPEC_HDR)
	@mkdir -p $(@D)
	$(FUZZ_CXX) $(FUZZ_SAN) $(FUZZ_pose_CFLAGS) -Itests/fuzz $< $(FUZZ_pose_SRC) $(FUZZ_POSE_STUBS) \
	  -lm -o $@

# C++ harnesses: the code under test (the master's sources) instrumented for
# the fuzzer, the test rig (fake nodes and bus) and the C library only
# sanitized, and at -O2 (no coverage there for inlining to hide), so that
# the fuzzer's coverage and time go to the master.
FUZZ_NOCOV += $(MASTER_TSUP) host/canopen/fake_bus.cpp
$(FUZZ_DIR)/fuzz_%: tests/fuzz/fuzz_%.cpp $(FUZZ_DEPS) $(MASTER_HDR) $(MASTER_THDR) \
                    $(OD_HOST_HDR) $(ARMSPEC_HDR)
	@rm -rf $(@D)/obj-$* && mkdir -p $(@D)/obj-$*
	for c in $(filter %.c,$(FUZZ_$*_SRC)); do \
	  $(FUZZ_CC) -fsanitize=address,undefined -g -O2 -std=gnu11 $(CAN_INC) -Ifirmware/include \
	    -c $$c -o $(@D)/obj-$*/$$(basename $$c .c).o || exit 1; done
	for c in $(filter $(FUZZ_NOCOV),$(FUZZ_$*_SRC)); do \
	  $(FUZZ_CXX) -fsanitize=address,undefined -g -O2 $(FUZZ_$*_CFLAGS) \
	    -c $$c -o $(@D)/obj-$*/$$(basename $$c .cpp).o || exit 1; done
	for c in $(filter-out $(FUZZ_NOCOV),$(filter %.cpp,$(FUZZ_$*_SRC))); do \
	  $(FUZZ_CXX) -fsanitize=fuzzer-no-link,address,undefined -g -O1 $(FUZZ_$*_CFLAGS) \
	    -c $$c -o $(@D)/obj-$*/$$(basename $$c .cpp).o || exit 1; done
	$(FUZZ_CXX) $(FUZZ_SAN) $(FUZZ_$*_CFLAGS) -Itests/fuzz $< $(@D)/obj-$*/*.o -lm -o $@

.PHONY: fuzz fuzz-build fuzz-commit
fuzz-build: $(FUZZ_BINS)
# what a campaign of run.sh --ledger added (ledger lines, merged inputs) as a commit
fuzz-commit:
	@tests/fuzz/ledger_commit.sh
fuzz:
	@.ci/deps.sh
	@$(MAKE) --no-print-directory fuzz-build
	@tests/fuzz/run.sh
