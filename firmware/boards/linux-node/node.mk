# firmware/boards/linux-node: build/bin/jaco2-node (included by firmware/od/rules.mk).
NODE_DIR  := firmware/boards/linux-node
NODE_SRC  := $(wildcard $(NODE_DIR)/*.c)
NODE_OBJ  := $(patsubst $(NODE_DIR)/%.c,$(OBJ)/linux-node/%.o,$(NODE_SRC))
NODE_BIN  := $(BIN)/jaco2-node

$(OBJ)/linux-node/%.o: $(NODE_DIR)/%.c $(wildcard $(NODE_DIR)/*.h firmware/include/*.h firmware/canopen/*.h firmware/node/*.h) $(OD_HDRS)
	@mkdir -p $(@D)
	$(CC) $(filter-out -std=c11,$(CFLAGS_FW)) -std=gnu11 -I$(NODE_DIR) -c $< -o $@

$(NODE_BIN): $(NODE_OBJ) $(FW_LIB)
	@mkdir -p $(@D)
	$(CC) $(NODE_OBJ) $(FW_LIB) -lm $(LDFLAGS_SAN) -o $@

ALL_TARGETS += $(NODE_BIN)
