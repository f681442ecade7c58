# firmware/selftest: one deterministic scenario of the firmware core
# (fw_scenario.c) built twice -- into the qemu Cortex-M4F image (the board's
# main calls it; that build is in firmware/firmware.mk) and into a host program -- so that the suite firmware_arm can
# check that both targets compute the same thing, tick for tick.
SCEN_HOST := $(TBIN)/fw_scenario_host
ALL_TARGETS += $(SCEN_HOST)

$(SCEN_HOST): firmware/selftest/fw_scenario.c firmware/selftest/fw_scenario_host.c \
              firmware/selftest/fw_scenario.h $(FW_LIB)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_FW) -Ifirmware/selftest firmware/selftest/fw_scenario.c \
	  firmware/selftest/fw_scenario_host.c $(FW_LIB) $(LDFLAGS_SAN) -o $@

