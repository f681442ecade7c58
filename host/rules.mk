# host/: the C++17 host. Included by the top Makefile.
#
#   build/lib/libjaco2kin.a    kinematics and statics (host/kin)
#   build/bin/jaco2            the operator's command (host/cli)
#   build/tests/host/test_*    Check suites of tests/host/test_*.cpp (in UNIT_TESTS)
#   build/gen/lcmtypes/        lcm-gen output of host/lcmtypes/*.lcm (C, C++, Python, Java)
#
# Host code and its tests build with $(CXXFLAGS_HOST) (warnings as errors,
# ASan + UBSan). Eigen comes in as a system header (-isystem) so that its
# templates are not held to our warning flags. Dependencies on headers are
# tracked with -MMD.

EIGEN_INC    := -isystem /usr/include/eigen3
# $(GEN): the generated header of the node's codes (jaco2_od_host.hpp, made by
# firmware/od/rules.mk from firmware/od/jaco2_od.py).
HOST_INC     := -Ihost -Ihost/kin -Ihost/cli -I$(GEN) $(EIGEN_INC)
HOST_CXXFLAGS := $(CXXFLAGS_HOST) -MMD -MP $(HOST_INC)
HOST_OBJ     := $(OBJ)/host

# ---- kinematics library -----------------------------------------------------
KIN_SRC      := $(wildcard host/kin/*.cpp)
KIN_OBJ      := $(patsubst host/%.cpp,$(HOST_OBJ)/%.o,$(KIN_SRC))
KIN_LIB      := $(BUILD)/lib/libjaco2kin.a

# ---- the jaco2 command ------------------------------------------------------
CLI_SRC      := $(filter-out host/cli/main.cpp,$(wildcard host/cli/*.cpp))
CLI_OBJ      := $(patsubst host/%.cpp,$(HOST_OBJ)/%.o,$(CLI_SRC))
JACO2_BIN    := $(BIN)/jaco2

ALL_TARGETS  += $(KIN_LIB) $(JACO2_BIN)
# Libraries that subcommands from other fragments need (host/telemetry/rules.mk
# adds the telemetry, the CANopen master, the bus transport and LCM), linked
# after the objects of `jaco2` and of the suites that link the CLI's objects.
CLI_LIBS     :=

$(HOST_OBJ)/%.o: host/%.cpp
	@mkdir -p $(@D)
	$(CXX) $(HOST_CXXFLAGS) -c $< -o $@

# The generated headers host code includes (firmware/od/rules.mk).
$(KIN_OBJ) $(CLI_OBJ) $(HOST_OBJ)/cli/main.o: $(ARMSPEC_HDR) $(OD_HOST_HDR)
# jaco2 sdo|scan name the bus's spec forms (CANBUS_SPEC_FORMS, firmware/can/canbus.h)
$(HOST_OBJ)/cli/cli_sdo.o: HOST_CXXFLAGS += $(CAN_INC)

$(KIN_LIB): $(KIN_OBJ)
	@mkdir -p $(@D)
	rm -f $@
	ar rcs $@ $^

$(JACO2_BIN): $(HOST_OBJ)/cli/main.o $(CLI_OBJ) $(KIN_LIB)
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS_HOST) $^ $(CLI_LIBS) $(LDFLAGS_SAN) -o $@

# ---- Check suites of the host (tests/host/test_*.cpp) -----------------------
# Each one is a program of UNIT_TESTS, so `make test` runs it; it ends with
# UNIT_MAIN() of tests/unit/unit.h. KDL is linked as an independent peer for
# cross-checks.
# test_master_*.cpp are host/canopen/rules.mk's (they need tests/host/support).
HOST_TEST_SRC := $(filter-out tests/host/test_master_%,$(wildcard tests/host/test_*.cpp))
HOST_TESTS    := $(patsubst tests/host/%.cpp,$(TBIN)/host/%,$(HOST_TEST_SRC))
UNIT_TESTS    += $(HOST_TESTS)
HOST_TEST_LIBS :=
KDL_LIBS      := $(shell pkg-config --libs orocos-kdl 2>/dev/null || echo -lorocos-kdl)

$(HOST_OBJ)/tests/%.o: tests/host/%.cpp
	@mkdir -p $(@D)
	$(CXX) $(HOST_CXXFLAGS) $(CHECK_CFLAGS) -Itests/unit -c $< -o $@

$(HOST_TESTS): $(TBIN)/host/%: $(HOST_OBJ)/tests/%.o $(CLI_OBJ) $(KIN_LIB)
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS_HOST) $(filter %.o %.a,$^) $(HOST_TEST_LIBS) $(CLI_LIBS) $(KDL_LIBS) $(CHECK_LIBS) -lm $(LDFLAGS_SAN) -o $@

# C suites of the host's C interfaces (tests/host/test_*.c): compiled as C11
# with the firmware's flags, linked by g++ (the library underneath is C++).
HOST_CTEST_SRC := $(wildcard tests/host/test_*.c)
HOST_CTESTS    := $(patsubst tests/host/%.c,$(TBIN)/host/%,$(HOST_CTEST_SRC))
UNIT_TESTS     += $(HOST_CTESTS)

$(HOST_OBJ)/ctests/%.o: tests/host/%.c
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_FW) -MMD -MP $(CHECK_CFLAGS) -Ihost/kin -Itests/unit -c $< -o $@

$(HOST_CTESTS): $(TBIN)/host/%: $(HOST_OBJ)/ctests/%.o $(KIN_LIB)
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS_HOST) $^ $(CHECK_LIBS) -lm $(LDFLAGS_SAN) -o $@

$(patsubst tests/host/%.cpp,$(HOST_OBJ)/tests/%.o,$(HOST_TEST_SRC)) \
$(patsubst tests/host/%.c,$(HOST_OBJ)/ctests/%.o,$(HOST_CTEST_SRC)): $(ARMSPEC_HDR)

-include $(wildcard $(HOST_OBJ)/*/*.d $(HOST_OBJ)/*/*/*.d)

# ---- LCM types (host/lcmtypes/*.lcm) ----------------------------------------
# lcm-gen, liblcm and lcm.jar come from the `lcm` wheel in the project's venv
# (site-packages/{bin,include,lib,share/java}; variables of the top Makefile). One run of lcm-gen writes all
# four languages under build/gen/lcmtypes/{c,cpp,python,java}; the Java
# classes are compiled into build/gen/lcmtypes/jaco2_lcmtypes.jar for lcm-spy.
# Generated code says "DO NOT MODIFY"; it is rebuilt, never edited.
#
# Warnings: the generated C sources are compiled with our flags minus
# -Wsign-conversion and -Wconversion (lcm-gen's code mixes int and size_t);
# the generated C++ headers and LCM's own headers are included with -isystem,
# so the code that includes them keeps every warning as an error.
# LCM_SP, LCM_GEN and LCM_LIBS come from the top Makefile (the wheel's
# site-packages). LCM's headers are included as system headers here.
LCM_INC      := -isystem $(LCM_SP)/include
LCM_JAR      := $(LCM_SP)/share/java/lcm.jar
LCM_SRC      := $(wildcard host/lcmtypes/*.lcm)
LCM_OUT      := $(GEN)/lcmtypes
LCM_STAMP    := $(LCM_OUT)/.stamp
LCM_TYPES    := $(patsubst host/lcmtypes/%.lcm,%,$(LCM_SRC))
LCM_C_SRC    := $(patsubst %,$(LCM_OUT)/c/jaco2_%.c,$(LCM_TYPES))
LCM_C_OBJ    := $(patsubst $(LCM_OUT)/c/%.c,$(OBJ)/lcmtypes/%.o,$(LCM_C_SRC))
LCM_C_LIB    := $(BUILD)/lib/libjaco2lcm.a
LCM_TYPES_JAR := $(LCM_OUT)/jaco2_lcmtypes.jar
LCM_CXX_INC  := -isystem $(LCM_OUT)/cpp $(LCM_INC)
CFLAGS_LCMGEN := $(filter-out -Wconversion -Wsign-conversion,$(CFLAGS_FW))

ALL_TARGETS  += $(LCM_C_LIB) $(LCM_TYPES_JAR)

$(LCM_STAMP): $(LCM_SRC)
	@test -x "$(LCM_GEN)" || { echo "no lcm-gen in $(VENV) (run make deps)" >&2; exit 1; }
	rm -rf $(LCM_OUT)/c $(LCM_OUT)/cpp $(LCM_OUT)/python $(LCM_OUT)/java
	mkdir -p $(LCM_OUT)/c $(LCM_OUT)/cpp $(LCM_OUT)/python $(LCM_OUT)/java
	$(LCM_GEN) -c --c-cpath $(LCM_OUT)/c --c-hpath $(LCM_OUT)/c \
	  -x --cpp-std c++11 --cpp-hpath $(LCM_OUT)/cpp \
	  -p --ppath $(LCM_OUT)/python -j --jpath $(LCM_OUT)/java $(LCM_SRC)
	touch $@

$(LCM_C_SRC): $(LCM_STAMP)

$(OBJ)/lcmtypes/%.o: $(LCM_OUT)/c/%.c $(LCM_STAMP)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_LCMGEN) -I$(LCM_OUT)/c $(LCM_INC) -c $< -o $@

$(LCM_C_LIB): $(LCM_C_OBJ)
	@mkdir -p $(@D)
	rm -f $@
	ar rcs $@ $^

$(LCM_TYPES_JAR): $(LCM_STAMP)
	rm -rf $(LCM_OUT)/classes
	mkdir -p $(LCM_OUT)/classes
	javac -nowarn -encoding UTF-8 -cp $(LCM_JAR) -d $(LCM_OUT)/classes $(LCM_OUT)/java/jaco2/*.java
	jar cf $@ -C $(LCM_OUT)/classes .

# The C++ suite of the types includes the generated headers.
$(HOST_OBJ)/tests/test_lcmtypes.o: $(LCM_STAMP)
$(HOST_OBJ)/tests/test_lcmtypes.o: HOST_CXXFLAGS += $(LCM_CXX_INC) -I$(LCM_OUT)/c
$(TBIN)/host/test_lcmtypes: $(LCM_C_LIB)
$(TBIN)/host/test_lcmtypes: HOST_TEST_LIBS += $(LCM_C_LIB) $(LCM_LIBS)

# A helper of the Python suite: one encoded message per type, from C and C++.
LCM_SAMPLE   := $(TBIN)/host/lcm_sample
ALL_TARGETS  += $(LCM_SAMPLE)

$(HOST_OBJ)/tests/lcm_sample.o: tests/host/lcm_sample.cpp $(LCM_STAMP)
	@mkdir -p $(@D)
	$(CXX) $(HOST_CXXFLAGS) $(LCM_CXX_INC) -I$(LCM_OUT)/c -c $< -o $@

$(LCM_SAMPLE): $(HOST_OBJ)/tests/lcm_sample.o $(LCM_C_LIB)
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS_HOST) $^ $(LCM_LIBS) $(LDFLAGS_SAN) -o $@

# ---- Benchmark (make bench; tests/bench/bench_fk.sh builds it) --------------
# -O2 without sanitizers on both sides: timing an instrumented build is
# meaningless. Not part of `all`.
BENCH_FK     := $(BUILD)/bench/bench_fk

$(BENCH_FK): tests/bench/bench_fk.cpp $(KIN_SRC) $(wildcard host/kin/*.hpp) $(ARMSPEC_HDR)
	@mkdir -p $(@D)
	$(CXX) -std=c++17 $(WARN) -O2 -DNDEBUG $(HOST_INC) tests/bench/bench_fk.cpp $(KIN_SRC) $(KDL_LIBS) -o $@
