# tests/: every tests/unit/test_*.c is one Check suite, linked against the
# host build of the firmware core (with ASan + UBSan), with the reference plant
# (sim/physics/ref_plant.mk). tests/unit/unit.h gives each suite the same
# closing line ("<suite>: N passed, N failed").
UNIT_SRC   := $(wildcard tests/unit/test_*.c)
UNIT_TESTS += $(patsubst tests/unit/%.c,$(TBIN)/%,$(UNIT_SRC))
UNIT_HELP  := $(wildcard tests/unit/*.h tests/unit/support/*.c)
UNIT_SUPP  := $(wildcard tests/unit/support/*.c)

$(TBIN)/test_%: tests/unit/test_%.c $(UNIT_HELP) $(REFPLANT_SRC) $(REFPLANT_HDR) $(FW_LIB)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_FW) $(CHECK_CFLAGS) -Ifirmware/core -Ifirmware/selftest -Itests/unit $(REFPLANT_INC) $< $(UNIT_SUPP) \
	  $(REFPLANT_SRC) $(FW_LIB) $(CHECK_LIBS) -lm $(LDFLAGS_SAN) -o $@

# Programs the non-unit suites run (tests/suites.txt).
TOOL_SRC   := $(wildcard tests/vcan/*.c)
ALL_TARGETS += $(patsubst tests/vcan/%.c,$(TBIN)/%,$(TOOL_SRC))

$(TBIN)/%: tests/vcan/%.c
	@mkdir -p $(@D)
	$(CC) -std=gnu11 $(WARN) $(OPTFLAGS) $(SAN) $< $(LDFLAGS_SAN) -o $@

# The C side of the LCM smoke test.
ALL_TARGETS += $(TBIN)/lcm_echo
$(TBIN)/lcm_echo: tests/lcm/lcm_echo.c
	@mkdir -p $(@D)
	$(CC) -std=gnu11 $(WARN) $(OPTFLAGS) $(SAN) $(LCM_CFLAGS) $< $(LCM_LIBS) $(LDFLAGS_SAN) -o $@
