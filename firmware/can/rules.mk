# firmware/can: the project's one CAN library, build/lib/libjaco2can.a -- the
# frame (struct can_frame / canfd_frame, and the firmware's fw_can_frame_t:
# can_fw.h), the transport on SocketCAN (classic and FD) or the simulated bus
# (canbus.h, the client side of simbus_proto.h), candump logs (canlog.h) and
# exact frame bit lengths (canbits.h). Used by the host, linux-node, the
# simulator (its bus server, sim/bus, speaks simbus_proto.h) and the tools.
#
# It may include firmware/include (fw_hal.h), never host/ or sim/
# (tests/tools/include_rules.py). Included from the top Makefile before the
# host/ and sim/ fragments, which use CAN_LIB, CAN_INC and CAN_HDR.
CAN_SRC    := $(wildcard firmware/can/*.c)
CAN_HDR    := $(wildcard firmware/can/*.h)
CAN_OBJ    := $(patsubst firmware/can/%.c,$(OBJ)/can/%.o,$(CAN_SRC))
CAN_LIB    := $(BUILD)/lib/libjaco2can.a
CAN_INC    := -Ifirmware/can
CAN_CFLAGS := -std=gnu11 $(WARN) $(OPTFLAGS) $(SAN) $(CAN_INC) -Ifirmware/include

ALL_TARGETS += $(CAN_LIB)

$(OBJ)/can/%.o: firmware/can/%.c $(CAN_HDR) firmware/include/fw_hal.h
	@mkdir -p $(@D)
	$(CC) $(CAN_CFLAGS) -c $< -o $@

$(CAN_LIB): $(CAN_OBJ)
	@mkdir -p $(@D)
	rm -f $@
	ar rcs $@ $^

# Check suites of the library's own additions and of its client side of the
# simulated bus's protocol (tests/can/test_*.c, against the fake bus of
# tests/can/fake_peer.c); its logs and bit lengths are tested with the bus
# (tests/sim/test_bus_*).
CAN_TSRC   := $(wildcard tests/can/test_*.c)
CAN_TESTS  := $(patsubst tests/can/%.c,$(TBIN)/%,$(CAN_TSRC))
CAN_TSUPP  := tests/can/fake_peer.c
UNIT_TESTS += $(CAN_TESTS)

$(CAN_TESTS): $(TBIN)/%: tests/can/%.c $(CAN_TSUPP) tests/can/fake_peer.h $(CAN_LIB) $(CAN_HDR) tests/unit/unit.h
	@mkdir -p $(@D)
	$(CC) $(CAN_CFLAGS) $(CHECK_CFLAGS) -Itests/unit -Itests/can $< $(CAN_TSUPP) $(CAN_LIB) $(CHECK_LIBS) -lm $(LDFLAGS_SAN) -o $@

# The library on a real vcan (suite vcan, in the guest): what only a real
# SocketCAN shows (tests/can/vcan_canbus.c: the kernel's receive times).
ALL_TARGETS += $(TBIN)/vcan_canbus
$(TBIN)/vcan_canbus: tests/can/vcan_canbus.c $(CAN_LIB) $(CAN_HDR)
	@mkdir -p $(@D)
	$(CC) $(CAN_CFLAGS) $< $(CAN_LIB) $(LDFLAGS_SAN) -o $@
