# firmware/selftest: one deterministic scenario of the firmware core
# (fw_scenario.c, on the reference plant sim/physics/ref_plant.c) built twice
# -- into the qemu Cortex-M4F image (the board's main calls it; that build is
# in firmware/firmware.mk) and into a host program -- so that the suite
# firmware_arm can check that both targets compute the same thing, tick for
# tick.
SCEN_HOST := $(TBIN)/fw_scenario_host
ALL_TARGETS += $(SCEN_HOST)

$(SCEN_HOST): firmware/selftest/fw_scenario.c firmware/selftest/fw_scenario_host.c \
              firmware/selftest/fw_scenario.h $(REFPLANT_SRC) $(REFPLANT_HDR) $(FW_LIB)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_FW) -Ifirmware/selftest $(REFPLANT_INC) firmware/selftest/fw_scenario.c \
	  firmware/selftest/fw_scenario_host.c $(REFPLANT_SRC) $(FW_LIB) $(LDFLAGS_SAN) -o $@

