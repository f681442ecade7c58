# firmware/core-bench: the per-tick cost of the firmware core. The core is
# built once more, without sanitizers, at -O2 (what a board would ship), and
# linked into a small driver (with the reference plant) that
# tests/bench/bench_fw_tick.sh runs under valgrind --tool=callgrind.

FWB_DIR   := $(BUILD)/bench/fwcore
FWB_OBJ   := $(patsubst firmware/core/%.c,$(FWB_DIR)/%.o,$(FW_SRC))
FWB_BIN   := $(BIN)/fw_tick_bench
FWB_FLAGS := -std=c11 $(WARN) -g -O2 $(FW_FPFLAGS) -DFW_CFG_TICK_HZ=$(FW_TICK_HZ) \
             -Ifirmware/include -Ifirmware/core -I$(GEN)

ALL_TARGETS += $(FWB_BIN)

$(FWB_DIR)/%.o: firmware/core/%.c $(wildcard firmware/include/*.h firmware/core/*.h) $(FW_GEN)
	@mkdir -p $(@D)
	$(CC) $(FWB_FLAGS) -c $< -o $@

# The CANopen stack, for tests/bench/co_tick_bench (firmware/od/rules.mk).
$(FWB_DIR)/%.o: firmware/canopen/%.c $(FW_HDRS) $(FW_GEN)
	@mkdir -p $(@D)
	$(CC) $(FWB_FLAGS) -Ifirmware/canopen -c $< -o $@

$(FWB_BIN): firmware/core-bench/fw_tick_bench.c $(FWB_OBJ) $(REFPLANT_SRC) $(REFPLANT_HDR)
	@mkdir -p $(@D)
	$(CC) $(FWB_FLAGS) $(REFPLANT_INC) $< $(REFPLANT_SRC) $(FWB_OBJ) -o $@
