# sim/bus: the simulated bus (jaco2-bus: the server of firmware/can's
# simbus_proto.h, its core in libsimbus.a), the bridge (jaco2-bus-bridge) and
# their tests. The frame transport itself is firmware/can (CAN_LIB).
SIMBUS_CFLAGS := -std=gnu11 $(WARN) $(OPTFLAGS) $(SAN) -Isim/bus $(CAN_INC)
SIMBUS_LIB    := $(BUILD)/lib/libsimbus.a
SIMBUS_SRC    := sim/bus/simbus_core.c
SIMBUS_OBJ    := $(patsubst sim/bus/%.c,$(OBJ)/simbus/%.o,$(SIMBUS_SRC))
SIMBUS_HDR    := $(wildcard sim/bus/*.h) $(CAN_HDR)

ALL_TARGETS += $(SIMBUS_LIB) $(BIN)/jaco2-bus $(BIN)/jaco2-bus-bridge $(BIN)/jaco2-slcan-bridge

$(OBJ)/simbus/%.o: sim/bus/%.c $(SIMBUS_HDR)
	@mkdir -p $(@D)
	$(CC) $(SIMBUS_CFLAGS) -c $< -o $@

$(SIMBUS_LIB): $(SIMBUS_OBJ)
	@mkdir -p $(@D)
	rm -f $@
	ar rcs $@ $^

$(BIN)/jaco2-bus: sim/bus/jaco2_bus.c $(SIMBUS_LIB) $(CAN_LIB) $(SIMBUS_HDR)
	@mkdir -p $(@D)
	$(CC) $(SIMBUS_CFLAGS) $< $(SIMBUS_LIB) $(CAN_LIB) $(LDFLAGS_SAN) -o $@

# The bus's server without its main(), for the programs that run it with
# in-process clients (simbus_embed.h: jaco2-sim-node --all).
SIMBUS_EMBED_OBJ := $(OBJ)/simbus/jaco2_bus_embed.o
$(SIMBUS_EMBED_OBJ): sim/bus/jaco2_bus.c $(SIMBUS_HDR)
	@mkdir -p $(@D)
	$(CC) $(SIMBUS_CFLAGS) -DJACO2_BUS_EMBED -c $< -o $@

$(BIN)/jaco2-bus-bridge: sim/bus/bridge.c $(CAN_LIB) $(SIMBUS_HDR)
	@mkdir -p $(@D)
	$(CC) $(SIMBUS_CFLAGS) $< $(CAN_LIB) $(LDFLAGS_SAN) -o $@

# The SLCAN bridge: an SLCAN device (the qemu image's UART, a Lawicel adapter)
# on a bus; the protocol is firmware/can/slcan.h, in CAN_LIB.
$(BIN)/jaco2-slcan-bridge: sim/bus/slcan_bridge.c $(CAN_LIB) $(SIMBUS_HDR)
	@mkdir -p $(@D)
	$(CC) $(SIMBUS_CFLAGS) -Ifirmware/include $< $(CAN_LIB) $(LDFLAGS_SAN) -o $@

# Check suites: tests/sim/test_bus*.c (the bus core, and firmware/can's
# transport, bit lengths and logs) against libsimbus.a and libjaco2can.a.
SIMBUS_TSRC  := $(wildcard tests/sim/test_bus*.c)
SIMBUS_TESTS := $(patsubst tests/sim/%.c,$(TBIN)/%,$(SIMBUS_TSRC))
UNIT_TESTS   += $(SIMBUS_TESTS)

$(SIMBUS_TESTS): $(TBIN)/%: tests/sim/%.c $(SIMBUS_LIB) $(CAN_LIB) $(SIMBUS_HDR) tests/unit/unit.h
	@mkdir -p $(@D)
	$(CC) $(SIMBUS_CFLAGS) $(CHECK_CFLAGS) -Itests/unit $< $(SIMBUS_LIB) $(CAN_LIB) \
	  $(CHECK_LIBS) -lm $(LDFLAGS_SAN) -o $@

# Helper programs of the shell suites and the benchmark.
ALL_TARGETS += $(TBIN)/simbus_traffic $(TBIN)/simbus_rawrtt
$(TBIN)/simbus_traffic $(TBIN)/simbus_rawrtt: $(TBIN)/%: tests/sim/%.c $(CAN_LIB) $(SIMBUS_HDR)
	@mkdir -p $(@D)
	$(CC) $(SIMBUS_CFLAGS) $< $(CAN_LIB) -lm $(LDFLAGS_SAN) -o $@
