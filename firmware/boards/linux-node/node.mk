# firmware/boards/linux-node: build/bin/jaco2-node (after firmware/od/rules.mk:
# it uses $(OD_HDRS)).
NODE_DIR  := firmware/boards/linux-node
# The board's sources and the reference plant (sim/physics/ref_plant.mk).
NODE_SRC  := $(wildcard $(NODE_DIR)/*.c) $(REFPLANT_SRC)
NODE_OBJ  := $(patsubst %.c,$(OBJ)/linux-node/%.o,$(notdir $(NODE_SRC)))
NODE_BIN  := $(BIN)/jaco2-node
NODE_DEP  := $(wildcard $(NODE_DIR)/*.h firmware/include/*.h firmware/canopen/*.h firmware/node/*.h) $(REFPLANT_HDR) $(OD_HDRS) $(CAN_HDR)
NODE_CC    = $(CC) $(filter-out -std=c11,$(CFLAGS_FW)) -std=gnu11 -I$(NODE_DIR) $(REFPLANT_INC) $(CAN_INC)

$(OBJ)/linux-node/%.o: $(NODE_DIR)/%.c $(NODE_DEP)
	@mkdir -p $(@D)
	$(NODE_CC) -c $< -o $@

$(OBJ)/linux-node/%.o: $(dir $(REFPLANT_SRC))%.c $(NODE_DEP)
	@mkdir -p $(@D)
	$(NODE_CC) -c $< -o $@

$(NODE_BIN): $(NODE_OBJ) $(FW_LIB) $(CAN_LIB)
	@mkdir -p $(@D)
	$(CC) $(NODE_OBJ) $(FW_LIB) $(CAN_LIB) -lm $(LDFLAGS_SAN) -o $@

ALL_TARGETS += $(NODE_BIN)
