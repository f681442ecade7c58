# sim/board/: the firmware core's HAL on the simulated physics, as a host
# static library, and its closed-loop Check suites tests/sim/test_board_*.c
# (firmware core + board + physics).
SIMBOARD_SRC := $(wildcard sim/board/*.c)
SIMBOARD_OBJ := $(patsubst sim/board/%.c,$(OBJ)/simboard/%.o,$(SIMBOARD_SRC))
SIMBOARD_LIB := $(BUILD)/lib/libsimboard.a
SIMBOARD_DEP := $(wildcard sim/board/*.h sim/physics/*.h firmware/include/*.h)
CFLAGS_SIMBOARD = $(CFLAGS_FW) -Isim/physics -Isim/board

ALL_TARGETS += $(SIMBOARD_LIB)

$(OBJ)/simboard/%.o: sim/board/%.c $(SIMBOARD_DEP) $(FW_GEN)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_SIMBOARD) -c $< -o $@

$(SIMBOARD_LIB): $(SIMBOARD_OBJ)
	@mkdir -p $(@D)
	rm -f $@
	ar rcs $@ $^

SIMBOARD_TESTS := $(patsubst tests/sim/%.c,$(TBIN)/%,$(wildcard tests/sim/test_board_*.c))
UNIT_TESTS     += $(SIMBOARD_TESTS)

$(TBIN)/test_board_%: tests/sim/test_board_%.c tests/unit/unit.h $(SIMBOARD_LIB) \
                      $(BUILD)/lib/libsimphys.a $(BUILD)/lib/libfwcore.a
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_SIMBOARD) $(CHECK_CFLAGS) -Itests/unit -Ifirmware/selftest $< $(SIMBOARD_LIB) \
	  $(BUILD)/lib/libsimphys.a $(BUILD)/lib/libfwcore.a $(CHECK_LIBS) -lm $(LDFLAGS_SAN) -o $@
