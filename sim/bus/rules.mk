# sim/bus: the common frame transport (canbus.h), the simulated bus
# (jaco2-bus), the bridge (jaco2-bus-bridge) and their tests.
SIMBUS_CFLAGS := -std=gnu11 $(WARN) $(OPTFLAGS) $(SAN) -Isim/bus
SIMBUS_LIB    := $(BUILD)/lib/libsimbus.a
SIMBUS_SRC    := sim/bus/canbits.c sim/bus/canbus.c sim/bus/canlog.c sim/bus/simbus_core.c
SIMBUS_OBJ    := $(patsubst sim/bus/%.c,$(OBJ)/simbus/%.o,$(SIMBUS_SRC))
SIMBUS_HDR    := $(wildcard sim/bus/*.h)

ALL_TARGETS += $(SIMBUS_LIB) $(BIN)/jaco2-bus $(BIN)/jaco2-bus-bridge

$(OBJ)/simbus/%.o: sim/bus/%.c $(SIMBUS_HDR)
	@mkdir -p $(@D)
	$(CC) $(SIMBUS_CFLAGS) -c $< -o $@

$(SIMBUS_LIB): $(SIMBUS_OBJ)
	@mkdir -p $(@D)
	rm -f $@
	ar rcs $@ $^

$(BIN)/jaco2-bus: sim/bus/jaco2_bus.c $(SIMBUS_LIB) $(SIMBUS_HDR)
	@mkdir -p $(@D)
	$(CC) $(SIMBUS_CFLAGS) $< $(SIMBUS_LIB) $(LDFLAGS_SAN) -o $@

$(BIN)/jaco2-bus-bridge: sim/bus/bridge.c $(SIMBUS_LIB) $(SIMBUS_HDR)
	@mkdir -p $(@D)
	$(CC) $(SIMBUS_CFLAGS) $< $(SIMBUS_LIB) $(LDFLAGS_SAN) -o $@

# Check suites: tests/sim/test_bus*.c against libsimbus.a.
SIMBUS_TSRC  := $(wildcard tests/sim/test_bus*.c)
SIMBUS_TESTS := $(patsubst tests/sim/%.c,$(TBIN)/%,$(SIMBUS_TSRC))
UNIT_TESTS   += $(SIMBUS_TESTS)

$(SIMBUS_TESTS): $(TBIN)/%: tests/sim/%.c $(SIMBUS_LIB) $(SIMBUS_HDR) tests/unit/unit.h
	@mkdir -p $(@D)
	$(CC) $(SIMBUS_CFLAGS) $(CHECK_CFLAGS) -Itests/unit $< $(SIMBUS_LIB) \
	  $(CHECK_LIBS) -lm $(LDFLAGS_SAN) -o $@

# Helper programs of the shell suites and the benchmark.
ALL_TARGETS += $(TBIN)/simbus_traffic $(TBIN)/simbus_rawrtt
$(TBIN)/simbus_traffic $(TBIN)/simbus_rawrtt: $(TBIN)/%: tests/sim/%.c $(SIMBUS_LIB) $(SIMBUS_HDR)
	@mkdir -p $(@D)
	$(CC) $(SIMBUS_CFLAGS) $< $(SIMBUS_LIB) -lm $(LDFLAGS_SAN) -o $@
