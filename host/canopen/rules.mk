# host/canopen: the CANopen master library (C++17) and its Check suites
# tests/host/test_master_*.cpp (scripted fake nodes in tests/host/support/).
MASTER_SRC   := $(wildcard host/canopen/*.cpp)
MASTER_OBJ   := $(patsubst host/canopen/%.cpp,$(OBJ)/host/canopen/%.o,$(MASTER_SRC))
MASTER_LIB   := $(BUILD)/lib/libjaco2master.a
# The CAN library (firmware/can/rules.mk, included before this file).
MASTER_CANLIB := $(CAN_LIB)
MASTER_HDR   := $(wildcard host/canopen/*.h)
MASTER_TSRC  := $(wildcard tests/host/test_master_*.cpp)
MASTER_TSUP  := $(wildcard tests/host/support/*.cpp)
MASTER_THDR  := $(wildcard tests/host/support/*.h)
# compiled once for the Check suites and the fuzz replays that link them
MASTER_TSUP_OBJ := $(patsubst tests/host/support/%.cpp,$(OBJ)/host/tests/support/%.o,$(MASTER_TSUP))
MASTER_TESTS := $(patsubst tests/host/%.cpp,$(TBIN)/%,$(MASTER_TSRC))

ALL_TARGETS += $(MASTER_LIB)
UNIT_TESTS  += $(MASTER_TESTS)

# protocol.h includes the generated $(OD_HOST_HDR) (firmware/od/rules.mk).
$(OBJ)/host/canopen/%.o: host/canopen/%.cpp $(MASTER_HDR) $(CAN_HDR) $(OD_HOST_HDR) $(ARMSPEC_HDR)
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS_HOST) -Ihost $(CAN_INC) -I$(GEN) -c $< -o $@

$(MASTER_LIB): $(MASTER_OBJ)
	@mkdir -p $(@D)
	rm -f $@
	ar rcs $@ $^

$(MASTER_TSUP_OBJ): $(OBJ)/host/tests/support/%.o: tests/host/support/%.cpp $(MASTER_THDR) $(MASTER_HDR) \
                    $(CAN_HDR) $(OD_HOST_HDR) $(ARMSPEC_HDR)
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS_HOST) -Ihost $(CAN_INC) -Ifirmware/include -I$(GEN) -Itests/host/support -c $< -o $@

$(TBIN)/test_master_%: tests/host/test_master_%.cpp $(MASTER_TSUP_OBJ) $(MASTER_THDR) $(MASTER_LIB) $(MASTER_CANLIB) tests/unit/unit.h $(OD_HOST_HDR) $(ARMSPEC_HDR)
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS_HOST) $(CHECK_CFLAGS) -Ihost -I$(GEN) -Itests/unit -Itests/host/support $< \
	  $(MASTER_TSUP_OBJ) $(MASTER_LIB) $(MASTER_CANLIB) $(CHECK_LIBS) -lm $(LDFLAGS_SAN) -o $@

# A small command-line entry point of the master (bring-up, moves, status,
# torque zero) on any bus; the same code is callable as master_cli().
MASTER_DEMO := $(BIN)/jaco2-master-demo
ALL_TARGETS += $(MASTER_DEMO)
$(MASTER_DEMO): host/canopen/tools/master_demo_main.cpp $(MASTER_LIB) $(MASTER_CANLIB) $(MASTER_HDR) $(OD_HOST_HDR)
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS_HOST) -Ihost -I$(GEN) $< $(MASTER_LIB) $(MASTER_CANLIB) $(LDFLAGS_SAN) -o $@
