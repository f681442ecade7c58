# sim/launch/: build/bin/jaco2-sim (the launcher) and build/bin/jaco2-sim-node
# (one node: firmware core + CANopen stack on the simulated board and physics).
ifneq ($(wildcard firmware/include/co_402.h),)
SIMLAUNCH_CFLAGS := $(filter-out -std=c11,$(CFLAGS_FW)) -std=gnu11 -Isim/physics -Isim/board \
                    -Isim/bus -Isim/launch
SIMLAUNCH_DEP := $(wildcard sim/launch/*.h sim/bus/*.h sim/board/*.h sim/physics/*.h \
                 firmware/include/*.h) $(FW_GEN)

ALL_TARGETS += $(BIN)/jaco2-sim $(BIN)/jaco2-sim-node

$(BIN)/jaco2-sim-node: sim/launch/sim_node.c $(SIMLAUNCH_DEP) $(SIMBOARD_LIB) \
                       $(BUILD)/lib/libsimphys.a $(FW_LIB) $(SIMBUS_LIB)
	@mkdir -p $(@D)
	$(CC) $(SIMLAUNCH_CFLAGS) $< $(SIMBOARD_LIB) $(BUILD)/lib/libsimphys.a $(FW_LIB) \
	  $(SIMBUS_LIB) -lm $(LDFLAGS_SAN) -o $@

$(BIN)/jaco2-sim: sim/launch/jaco2_sim.c $(SIMLAUNCH_DEP) $(SIMBOARD_LIB) \
                  $(BUILD)/lib/libsimphys.a $(SIMBUS_LIB) | $(BIN)/jaco2-sim-node $(BIN)/jaco2-bus
	@mkdir -p $(@D)
	$(CC) $(SIMLAUNCH_CFLAGS) $< $(BUILD)/lib/libsimphys.a $(SIMBUS_LIB) -lm $(LDFLAGS_SAN) -o $@
endif

# The integration scenarios' CANopen driver (tests/scenarios/), a lockstep
# participant on the sim bus; predictions from the host's kinematics.
ifneq ($(wildcard firmware/include/co_402.h),)
ALL_TARGETS += $(TBIN)/scn_driver
$(TBIN)/scn_driver: tests/scenarios/scn_driver.c $(SIMBUS_LIB) $(KIN_LIB) $(SIMBUS_HDR) \
                    host/kin/jaco2_kin_c.h $(ARMSPEC_HDR)
	@mkdir -p $(@D)
	$(CC) $(SIMBUS_CFLAGS) -Ihost/kin -I$(GEN) $< $(SIMBUS_LIB) $(KIN_LIB) -lstdc++ -lm $(LDFLAGS_SAN) -o $@
endif

# Its optimised build without sanitizers (build/opt/bin/jaco2-sim, for
# real-time runs on slow machines: docs/simulation.md, section 6) is these
# rules again, made by the top Makefile's `opt`.
