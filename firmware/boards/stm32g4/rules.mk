# firmware/boards/stm32g4: the STM32G474 reference board (FDCAN, SysTick,
# IWDG, parameters in flash; docs/porting.md). Two builds of its sources:
#  - the image, build/arm/fw-stm32g474-node.elf: the whole node (firmware
#    core, CANopen stack, node loop: build/arm/libfwcore.a) with the board,
#    arm-none-eabi like the Cortex-M4F build above it (firmware/firmware.mk);
#    `make test` builds it with firmware-arm-build, suite firmware_stm32
#    prints its size;
#  - the FDCAN driver on the host against the register model of
#    tests/stm32/fdcan_model.c: the unit program build/tests/test_stm32_fdcan.
# Needs firmware/firmware.mk (ARM_*), tests/tests.mk and the reference plant.
STM32_DIR  := firmware/boards/stm32g4
STM32_SRC  := $(STM32_DIR)/main.c $(STM32_DIR)/startup.c $(STM32_DIR)/fdcan.c \
              $(STM32_DIR)/flash_store.c $(REFPLANT_SRC)
STM32_HDR  := $(wildcard $(STM32_DIR)/*.h)
STM32_OBJ  := $(patsubst %.c,$(ARM)/stm32/%.o,$(notdir $(STM32_SRC)))
STM32_ELF  := $(ARM)/fw-stm32g474-node.elf

$(ARM)/stm32/%.o: $(STM32_DIR)/%.c $(STM32_HDR) $(FW_HDRS) $(FW_GEN) $(REFPLANT_HDR) $(STM32_DIR)/rules.mk
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_CFLAGS) -I$(STM32_DIR) $(REFPLANT_INC) -c $< -o $@

$(ARM)/stm32/%.o: $(dir $(REFPLANT_SRC))%.c $(REFPLANT_HDR) $(FW_HDRS)
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_CFLAGS) $(REFPLANT_INC) -c $< -o $@

$(STM32_ELF): $(STM32_OBJ) $(ARM)/libfwcore.a $(STM32_DIR)/stm32g474.ld
	$(ARM_CC) $(ARM_CPU) -nostartfiles -specs=nano.specs -specs=nosys.specs -T $(STM32_DIR)/stm32g474.ld \
	  -Wl,--gc-sections -Wl,-Map,$(ARM)/fw-stm32g474.map $(STM32_OBJ) $(ARM)/libfwcore.a -lm -o $@

firmware-arm-build: $(STM32_ELF)

# The driver's host test: fdcan.c with its register access into the model.
STM32_TEST := $(TBIN)/test_stm32_fdcan
UNIT_TESTS += $(STM32_TEST)

$(STM32_TEST): tests/stm32/test_stm32_fdcan.c tests/stm32/fdcan_model.c tests/stm32/fdcan_model.h \
               $(STM32_DIR)/fdcan.c $(STM32_HDR) tests/unit/unit.h $(FW_LIB)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_FW) $(CHECK_CFLAGS) -DFDCAN_REG_MODEL -I$(STM32_DIR) -Itests/stm32 -Itests/unit \
	  tests/stm32/test_stm32_fdcan.c tests/stm32/fdcan_model.c $(STM32_DIR)/fdcan.c $(FW_LIB) \
	  $(CHECK_LIBS) -lm $(LDFLAGS_SAN) -o $@
