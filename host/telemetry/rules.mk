# host/telemetry: the LCM telemetry of the host (docs/telemetry.md).
#
#   build/lib/libjaco2telemetry.a  master state -> jaco2.arm_status_t / event_t,
#                                  command checks, `jaco2 telemetry` (daemon),
#                                  `jaco2 monitor`, the arm's commands under jaco2
#                                  (through a running daemon, else the master)
#   make spy                       lcm-spy with the generated types on its classpath
#
# Included by the top Makefile after host/rules.mk and host/canopen/rules.mk.
# The library is linked into build/bin/jaco2 (and the suites that link the
# CLI's objects) through CLI_LIBS of host/rules.mk.
TELEM_SRC    := $(wildcard host/telemetry/*.cpp)
TELEM_OBJ    := $(patsubst host/%.cpp,$(HOST_OBJ)/%.o,$(TELEM_SRC))
TELEM_LIB    := $(BUILD)/lib/libjaco2telemetry.a
# named here: host/canopen/rules.mk builds it (firmware/can/rules.mk, included
# before this file, the CAN library)
TELEM_MASTER := $(BUILD)/lib/libjaco2master.a
TELEM_CANLIB := $(CAN_LIB)
TELEM_INC    := -Ihost $(CAN_INC) $(LCM_CXX_INC)

ALL_TARGETS  += $(TELEM_LIB)
CLI_LIBS     += $(TELEM_LIB) $(TELEM_MASTER) $(TELEM_CANLIB) $(KIN_LIB) $(LCM_LIBS)

$(TELEM_OBJ): HOST_CXXFLAGS += $(TELEM_INC)
$(TELEM_OBJ): $(LCM_STAMP) $(wildcard host/canopen/*.h) $(OD_HOST_HDR) $(ARMSPEC_HDR)

$(TELEM_LIB): $(TELEM_OBJ)
	@mkdir -p $(@D)
	rm -f $@
	ar rcs $@ $^

$(JACO2_BIN) $(HOST_TESTS): $(TELEM_LIB) $(TELEM_MASTER) $(TELEM_CANLIB)

# The suite of the command line's client pieces (tests/host/test_telemetry.cpp,
# one of HOST_TESTS) includes host/telemetry and the generated C++ types.
$(HOST_OBJ)/tests/test_telemetry.o: HOST_CXXFLAGS += $(TELEM_INC) -Ihost/telemetry
$(HOST_OBJ)/tests/test_telemetry.o: $(LCM_STAMP)

# ---- make spy ----------------------------------------------------------------
# lcm-spy (Java, from the lcm wheel) with the generated types' jar on its
# classpath, so that it decodes JACO2_STATUS, JACO2_EVENT and JACO2_COMMAND.
# Says so plainly when there is no display to open a window on.
LCM_SPY      := $(LCM_SP)/bin/lcm-spy
.PHONY: spy
spy: $(LCM_TYPES_JAR)
	@host/scripts/spy.sh
