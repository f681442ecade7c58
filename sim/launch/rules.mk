# sim/launch/: build/bin/jaco2-sim (the launcher) and build/bin/jaco2-sim-node
# (one node: firmware core + CANopen stack on the simulated board and physics).
SIMLAUNCH_CFLAGS := $(filter-out -std=c11,$(CFLAGS_FW)) -std=gnu11 -Isim/physics -Isim/board \
                    $(CAN_INC) -Isim/launch
SIMLAUNCH_DEP := $(wildcard sim/launch/*.h sim/board/*.h sim/physics/*.h \
                 firmware/include/*.h firmware/canopen/*.h firmware/node/*.h) $(CAN_HDR) $(FW_GEN)

ALL_TARGETS += $(BIN)/jaco2-sim $(BIN)/jaco2-sim-node

$(BIN)/jaco2-sim-node: sim/launch/sim_node.c $(SIMLAUNCH_DEP) $(SIMBOARD_LIB) \
                       $(BUILD)/lib/libsimphys.a $(FW_LIB) $(CAN_LIB) $(SIMBUS_EMBED_OBJ) \
                       $(SIMBUS_LIB) $(SIMBUS_HDR)
	@mkdir -p $(@D)
	$(CC) $(SIMLAUNCH_CFLAGS) -Isim/bus $< $(SIMBUS_EMBED_OBJ) $(SIMBOARD_LIB) \
	  $(BUILD)/lib/libsimphys.a $(FW_LIB) $(SIMBUS_LIB) $(CAN_LIB) -lm $(LDFLAGS_SAN) -o $@

$(BIN)/jaco2-sim: sim/launch/jaco2_sim.c $(SIMLAUNCH_DEP) $(SIMBOARD_LIB) \
                  $(BUILD)/lib/libsimphys.a $(CAN_LIB) | $(BIN)/jaco2-sim-node $(BIN)/jaco2-bus
	@mkdir -p $(@D)
	$(CC) $(SIMLAUNCH_CFLAGS) $< $(BUILD)/lib/libsimphys.a $(CAN_LIB) -lm $(LDFLAGS_SAN) -o $@

# The integration scenarios' CANopen driver (tests/scenarios/), a lockstep
# participant on the sim bus; predictions from the host's kinematics.
ALL_TARGETS += $(TBIN)/scn_driver
$(TBIN)/scn_driver: tests/scenarios/scn_driver.c $(CAN_LIB) $(KIN_LIB) $(CAN_HDR) \
                    host/kin/jaco2_kin_c.h $(ARMSPEC_HDR)
	@mkdir -p $(@D)
	$(CC) $(CAN_CFLAGS) -Ihost/kin -I$(GEN) $< $(CAN_LIB) $(KIN_LIB) -lstdc++ -lm $(LDFLAGS_SAN) -o $@

# Its optimised build without sanitizers (build/opt/bin/jaco2-sim, for
# real-time runs on slow machines: docs/simulation.md, section 6) is these
# rules again, made by the top Makefile's `opt`.
