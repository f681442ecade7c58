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
HOST_INC     := -Ihost/kin -Ihost/cli $(EIGEN_INC)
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

$(HOST_OBJ)/%.o: host/%.cpp
	@mkdir -p $(@D)
	$(CXX) $(HOST_CXXFLAGS) -c $< -o $@

$(KIN_LIB): $(KIN_OBJ)
	@mkdir -p $(@D)
	rm -f $@
	ar rcs $@ $^

$(JACO2_BIN): $(HOST_OBJ)/cli/main.o $(CLI_OBJ) $(KIN_LIB)
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS_HOST) $^ $(LDFLAGS_SAN) -o $@

# ---- Check suites of the host (tests/host/test_*.cpp) -----------------------
# Each one is a program of UNIT_TESTS, so `make test` runs it; it ends with
# UNIT_MAIN() of tests/unit/unit.h. KDL is linked as an independent peer for
# cross-checks.
HOST_TEST_SRC := $(wildcard tests/host/test_*.cpp)
HOST_TESTS    := $(patsubst tests/host/%.cpp,$(TBIN)/host/%,$(HOST_TEST_SRC))
UNIT_TESTS    += $(HOST_TESTS)
KDL_LIBS      := $(shell pkg-config --libs orocos-kdl 2>/dev/null || echo -lorocos-kdl)

$(HOST_OBJ)/tests/%.o: tests/host/%.cpp
	@mkdir -p $(@D)
	$(CXX) $(HOST_CXXFLAGS) $(CHECK_CFLAGS) -Itests/unit -c $< -o $@

$(HOST_TESTS): $(TBIN)/host/%: $(HOST_OBJ)/tests/%.o $(CLI_OBJ) $(KIN_LIB)
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS_HOST) $^ $(KDL_LIBS) $(CHECK_LIBS) -lm $(LDFLAGS_SAN) -o $@

-include $(wildcard $(HOST_OBJ)/*/*.d $(HOST_OBJ)/*/*/*.d)
