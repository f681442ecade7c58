# firmware/: the portable C11 core (firmware/core, public API in
# firmware/include), the CANopen stack (firmware/canopen) and the node main
# loop (firmware/node) built for the host, with sanitizers, as a static library
# that the unit tests and the boards link; and the Cortex-M4F build.

FW_SRC   := $(wildcard firmware/core/*.c)
# The CANopen stack (firmware/canopen) and the node main loop with its frame
# queues (firmware/node), in the same archive.
FWCO_SRC := $(wildcard firmware/canopen/*.c)
FWNODE_SRC := $(wildcard firmware/node/*.c)
# The HAL checks a board runs on itself, and the line builder they and the
# self-test scenario report with (firmware/selftest), in the same archive.
FWCHECK_SRC := firmware/selftest/hal_check.c firmware/selftest/line.c
FW_HDRS  := $(wildcard firmware/include/*.h firmware/core/*.h firmware/canopen/*.h \
              firmware/node/*.h firmware/selftest/*.h)
FW_OBJ   := $(patsubst firmware/core/%.c,$(OBJ)/fw/%.o,$(FW_SRC)) \
            $(patsubst firmware/canopen/%.c,$(OBJ)/fw/%.o,$(FWCO_SRC)) \
            $(patsubst firmware/node/%.c,$(OBJ)/fw/%.o,$(FWNODE_SRC)) \
            $(patsubst firmware/selftest/%.c,$(OBJ)/fw/%.o,$(FWCHECK_SRC))
FW_LIB   := $(BUILD)/lib/libfwcore.a
# Generated headers/sources the core needs (the object dictionary fragment adds
# to this); every core object waits for them.
FW_GEN   ?=

ALL_TARGETS += $(FW_LIB)

$(OBJ)/fw/%.o: firmware/core/%.c $(FW_HDRS) $(FW_GEN) firmware/firmware.mk
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_FW) -Ifirmware/core -c $< -o $@

$(OBJ)/fw/%.o: firmware/canopen/%.c $(FW_HDRS) $(FW_GEN) firmware/firmware.mk
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_FW) -c $< -o $@

$(OBJ)/fw/%.o: firmware/node/%.c $(FW_HDRS) $(FW_GEN) firmware/firmware.mk
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_FW) -c $< -o $@

$(OBJ)/fw/%.o: firmware/selftest/%.c $(FW_HDRS) $(FW_GEN) firmware/firmware.mk
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_FW) -Ifirmware/selftest -c $< -o $@

$(FW_LIB): $(FW_OBJ)
	@mkdir -p $(@D)
	rm -f $@
	ar rcs $@ $^

# ---- Cortex-M4F -------------------------------------------------------------
ARM_CC     := arm-none-eabi-gcc
ARM_SIZE   := arm-none-eabi-size
ARM_CPU    := -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16
# -fstack-usage: each object's stack frames beside it (NAME.su; docs/firmware.md).
ARM_CFLAGS := -std=c11 $(WARN) -Os -g -ffunction-sections -fdata-sections -fstack-usage $(FW_FPFLAGS) \
              $(ARM_CPU) -DFW_CFG_TICK_HZ=$(FW_TICK_HZ) -Ifirmware/include -Ifirmware/core \
              -Ifirmware/canopen -Ifirmware/node -I$(GEN)
ARM        := $(BUILD)/arm
ARM_OBJ    := $(patsubst firmware/core/%.c,$(ARM)/obj/%.o,$(FW_SRC)) \
              $(patsubst firmware/canopen/%.c,$(ARM)/obj/%.o,$(FWCO_SRC)) \
              $(patsubst firmware/node/%.c,$(ARM)/obj/%.o,$(FWNODE_SRC))
ARM_BOARD  := firmware/boards/qemu-mps2
# Two images of the board. fw-mps2-an386.elf: the core's scenario
# (firmware/selftest) on the reference plant (sim/physics/ref_plant.mk).
# fw-mps2-an386-node.elf: the whole node (node_main.c) on the reference plant,
# SLCAN (firmware/can/slcan.c, portable) on UART0.
ARM_BCOMMON := $(ARM_BOARD)/startup.c $(ARM_BOARD)/semihost.c
ARM_BSRC   := $(ARM_BCOMMON) $(ARM_BOARD)/main.c firmware/selftest/fw_scenario.c \
              firmware/selftest/line.c $(REFPLANT_SRC)
ARM_NSRC   := $(ARM_BCOMMON) $(ARM_BOARD)/node_main.c $(ARM_BOARD)/cmsdk_uart.c \
              $(ARM_BOARD)/byteq.c firmware/can/slcan.c firmware/selftest/hal_check.c \
              firmware/selftest/line.c $(REFPLANT_SRC)
ARM_BOBJ   := $(patsubst %.c,$(ARM)/board/%.o,$(notdir $(ARM_BSRC)))
ARM_NOBJ   := $(patsubst %.c,$(ARM)/board/%.o,$(notdir $(ARM_NSRC)))
ARM_ELF    := $(ARM)/fw-mps2-an386.elf
ARM_NODE_ELF := $(ARM)/fw-mps2-an386-node.elf

$(ARM)/obj/%.o: firmware/core/%.c $(FW_HDRS) $(FW_GEN) firmware/firmware.mk
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_CFLAGS) -c $< -o $@

$(ARM)/obj/%.o: firmware/canopen/%.c $(FW_HDRS) $(FW_GEN) firmware/firmware.mk
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_CFLAGS) -c $< -o $@

$(ARM)/obj/%.o: firmware/node/%.c $(FW_HDRS) $(FW_GEN) firmware/firmware.mk
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_CFLAGS) -c $< -o $@

$(ARM)/board/%.o: $(ARM_BOARD)/%.c $(wildcard $(ARM_BOARD)/*.h) $(FW_HDRS) $(FW_GEN) firmware/can/slcan.h $(REFPLANT_HDR)
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_CFLAGS) -Ifirmware/selftest -Ifirmware/can $(REFPLANT_INC) -c $< -o $@

$(ARM)/board/slcan.o: firmware/can/slcan.c firmware/can/slcan.h firmware/include/fw_hal.h
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_CFLAGS) -Ifirmware/can -c $< -o $@

$(ARM)/board/%.o: firmware/selftest/%.c $(wildcard firmware/include/*.h firmware/selftest/*.h) $(REFPLANT_HDR) $(FW_GEN)
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_CFLAGS) -Ifirmware/selftest $(REFPLANT_INC) -c $< -o $@

$(ARM)/board/%.o: $(dir $(REFPLANT_SRC))%.c $(REFPLANT_HDR) $(wildcard firmware/include/*.h)
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_CFLAGS) $(REFPLANT_INC) -c $< -o $@

$(ARM)/libfwcore.a: $(ARM_OBJ)
	@mkdir -p $(@D)
	rm -f $@
	arm-none-eabi-ar rcs $@ $^

# The image: the core linked with the qemu board (semihosting console) for the
# mps2-an386 machine (Cortex-M4F). It must not contain malloc or free.
$(ARM_ELF): $(ARM_BOBJ) $(ARM)/libfwcore.a $(ARM_BOARD)/mps2-an386.ld
	$(ARM_CC) $(ARM_CPU) -nostartfiles -specs=nano.specs -specs=nosys.specs -T $(ARM_BOARD)/mps2-an386.ld \
	  -Wl,--gc-sections -Wl,-Map,$(ARM)/fw.map $(ARM_BOBJ) $(ARM)/libfwcore.a -lm -o $@

$(ARM_NODE_ELF): $(ARM_NOBJ) $(ARM)/libfwcore.a $(ARM_BOARD)/mps2-an386.ld
	$(ARM_CC) $(ARM_CPU) -nostartfiles -specs=nano.specs -specs=nosys.specs -T $(ARM_BOARD)/mps2-an386.ld \
	  -Wl,--gc-sections -Wl,-Map,$(ARM)/fw-node.map $(ARM_NOBJ) $(ARM)/libfwcore.a -lm -o $@

.PHONY: firmware-arm-build
firmware-arm-build: $(ARM)/libfwcore.a $(ARM_ELF) $(ARM_NODE_ELF)

# The types' sizes on the Cortex-M4F, as objects of those types (never linked).
ARM_PROBE := $(ARM)/probe/arm_sizeof.o
$(ARM_PROBE): tests/tools/arm_sizeof.c $(FW_HDRS) $(FW_GEN) firmware/firmware.mk
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_CFLAGS) -c $< -o $@
firmware-arm-build: $(ARM_PROBE)

firmware-arm: firmware-arm-build
	@tests/tools/arm_size.sh $(ARM)/libfwcore.a $(ARM_ELF)
	@echo "the node image (the whole node, SLCAN on UART0; docs/porting.md):"
	@$(ARM_SIZE) $(ARM_NODE_ELF) | sed 's/^/  /'
	@echo "the figures of the docs (tests/tools/doc_sizes.py; make doc-sizes writes them there):"
	@python3 tests/tools/doc_sizes.py --list

# The Cortex-M4F sizes in README.md and docs/*.md (marked spans) rewritten
# from the build; suite doc_sizes fails while one differs.
.PHONY: doc-sizes
doc-sizes: firmware-arm-build
	python3 tests/tools/doc_sizes.py --update
