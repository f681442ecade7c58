# firmware/od/: the object dictionary's one source of truth (jaco2_od.py) and
# its generator. make builds from it the C tables of the firmware
# (build/gen/co_od_gen.h, co_od_table.h), the host's C++ header of the node's
# codes (build/gen/jaco2_od_host.hpp: EMCY table with classes, error register
# bits, SDO aborts, every entry's type, access, range and unit for `jaco2 sdo`;
# included by host/canopen/protocol.h), the EDS files and docs/protocol.md
# (into build/gen/od/; the shipped copies firmware/od/eds/*.eds and
# docs/protocol.md must equal them: suite od_generated, `make od-update`), and
# from the master's PDO maps (firmware/od/jaco2_pdo.py) the host's
# build/gen/jaco2_pdo_map.hpp and one DCF per map and node (firmware/od/dcf/),
# and with the physical units (firmware/od/jaco2_units.py) one DBC per map
# (firmware/od/dbc/, gen_dbc.py) and the host's build/gen/jaco2_units.hpp.
# The arm's numbers (firmware/od/jaco2_arm.py, which jaco2_od.py reads too)
# give build/gen/jaco2_arm.h (JACO2_* macros for C and C++: firmware, host,
# simulator, tests) and docs/arm.md (shipped, compared the same way).

OD_PY      := python3
ARMSPEC_SRC := firmware/od/jaco2_arm.py firmware/od/gen_arm.py firmware/od/gen_od.py
ARMSPEC_HDR := $(GEN)/jaco2_arm.h
ARMSPEC_DOC_GEN := $(GEN)/od/arm.md
OD_SRC     := firmware/od/jaco2_od.py firmware/od/gen_od.py firmware/od/protocol.md.in \
              firmware/od/jaco2_arm.py firmware/od/jaco2_units.py
# The master's PDO maps: the host's header, the DCFs and docs/protocol.md only
# (the firmware's tables do not depend on them).
OD_PDO_SRC := firmware/od/jaco2_pdo.py
OD_HDRS    := $(GEN)/co_od_gen.h $(GEN)/co_od_table.h $(ARMSPEC_HDR)
OD_KINDS   := big small finger
OD_EDS_GEN := $(patsubst %,$(GEN)/od/eds/jaco2_%.eds,$(OD_KINDS))
OD_DOC_GEN := $(GEN)/od/protocol.md
OD_EDS     := $(patsubst %,firmware/od/eds/jaco2_%.eds,$(OD_KINDS))

FW_GEN += $(OD_HDRS)
# firmware.mk read its pattern rules (and their $(FW_GEN) prerequisite) before
# this fragment was included, so the objects' dependency on the generated
# headers is stated here as well.
$(FW_OBJ) $(ARM_OBJ) $(ARM_BOBJ): $(OD_HDRS)

$(ARMSPEC_HDR): $(ARMSPEC_SRC)
	@mkdir -p $(@D)
	$(OD_PY) firmware/od/gen_arm.py --c $(GEN)

$(ARMSPEC_DOC_GEN): $(ARMSPEC_SRC)
	@mkdir -p $(@D)
	$(OD_PY) firmware/od/gen_arm.py --doc $@

$(GEN)/co_od_table.h: $(GEN)/co_od_gen.h
$(GEN)/co_od_gen.h: $(OD_SRC) $(OD_PDO_SRC)
	@mkdir -p $(@D)
	$(OD_PY) firmware/od/gen_od.py --c $(GEN)

# The host's headers: the node's codes (jaco2_od_host.hpp, included by
# host/canopen/protocol.h) and the master's PDO maps (jaco2_pdo_map.hpp, by
# host/canopen/master.h); host/rules.mk puts $(GEN) on the host's include path.
OD_HOST_HDR := $(GEN)/jaco2_od_host.hpp $(GEN)/jaco2_pdo_map.hpp $(GEN)/jaco2_units.hpp
$(OD_HOST_HDR) &: $(OD_SRC) $(OD_PDO_SRC)
	@mkdir -p $(GEN)
	$(OD_PY) firmware/od/gen_od.py --host $(GEN)

# One DCF per map of jaco2_pdo.py and node (shipped: firmware/od/dcf/).
OD_DCF_STAMP := $(GEN)/od/dcf/.stamp
$(OD_DCF_STAMP): $(OD_SRC) $(OD_PDO_SRC)
	rm -rf $(GEN)/od/dcf && mkdir -p $(@D)
	$(OD_PY) firmware/od/gen_od.py --dcf $(GEN)/od/dcf
	@touch $@

# One DBC per map of jaco2_pdo.py (shipped: firmware/od/dbc/).
OD_DBC_STAMP := $(GEN)/od/dbc/.stamp
$(OD_DBC_STAMP): $(OD_SRC) $(OD_PDO_SRC) firmware/od/gen_dbc.py
	rm -rf $(GEN)/od/dbc && mkdir -p $(@D)
	$(OD_PY) firmware/od/gen_od.py --dbc $(GEN)/od/dbc
	@touch $@

$(OD_EDS_GEN) $(OD_DOC_GEN) &: $(OD_SRC) $(OD_PDO_SRC)
	@mkdir -p $(GEN)/od/eds
	$(OD_PY) firmware/od/gen_od.py --eds $(GEN)/od/eds --doc $(OD_DOC_GEN)

ALL_TARGETS += $(OD_HDRS) $(OD_HOST_HDR) $(OD_EDS_GEN) $(OD_DOC_GEN) $(ARMSPEC_DOC_GEN) $(OD_DCF_STAMP) $(OD_DBC_STAMP)

.PHONY: od-update
od-update: $(OD_EDS_GEN) $(OD_DOC_GEN) $(ARMSPEC_DOC_GEN) $(OD_DCF_STAMP) $(OD_DBC_STAMP)
	@mkdir -p firmware/od/eds docs
	cp $(OD_EDS_GEN) firmware/od/eds/
	rm -rf firmware/od/dcf && cp -r $(GEN)/od/dcf firmware/od/dcf && rm -f firmware/od/dcf/.stamp
	rm -rf firmware/od/dbc && cp -r $(GEN)/od/dbc firmware/od/dbc && rm -f firmware/od/dbc/.stamp
	cp $(OD_DOC_GEN) docs/protocol.md
	cp $(ARMSPEC_DOC_GEN) docs/arm.md


# Cost of the CANopen layer per tick (tests/bench/bench_canopen.sh): the core
# and the stack at -O2 without sanitizers (the objects of firmware/core-bench).
CO_BENCH     := $(BIN)/co_tick_bench
CO_BENCH_OBJ := $(patsubst firmware/core/%.c,$(BUILD)/bench/fwcore/%.o,$(FW_SRC)) \
                $(patsubst firmware/canopen/%.c,$(BUILD)/bench/fwcore/%.o,$(FWCO_SRC))
$(CO_BENCH_OBJ): $(OD_HDRS)
$(CO_BENCH): tests/bench/co_tick_bench.c $(CO_BENCH_OBJ) $(REFPLANT_SRC) $(REFPLANT_HDR)
	@mkdir -p $(@D)
	$(CC) -std=c11 $(WARN) -g -O2 $(FW_FPFLAGS) -DFW_CFG_TICK_HZ=$(FW_TICK_HZ) -Ifirmware/include \
	  -Ifirmware/canopen -I$(GEN) $(REFPLANT_INC) $< $(REFPLANT_SRC) $(CO_BENCH_OBJ) -lm -o $@
ALL_TARGETS += $(CO_BENCH)
