# sim/physics/: the simulated arm's physics (actuator plants, arm gravity,
# inertia and accelerometers) and the firmware's reference plant (ref_plant.c,
# whose numbers are in firmware/od/jaco2_arm.py (REF_PLANT_*, generated into jaco2_arm.h); its source list is
# sim/physics/ref_plant.mk) as a host static library, and its Check suites
# tests/sim/test_phys_*.c (one program each, run by `make test`).
SIMPHYS_SRC := $(wildcard sim/physics/*.c)
SIMPHYS_OBJ := $(patsubst sim/physics/%.c,$(OBJ)/simphys/%.o,$(SIMPHYS_SRC))
SIMPHYS_LIB := $(BUILD)/lib/libsimphys.a
SIMPHYS_HDR := $(wildcard sim/physics/*.h) $(REFPLANT_HDR)
CFLAGS_SIM  := -std=c11 $(WARN) $(OPTFLAGS) $(SAN) -Isim/physics -Ifirmware/include -I$(GEN)

ALL_TARGETS += $(SIMPHYS_LIB)

$(OBJ)/simphys/%.o: sim/physics/%.c $(SIMPHYS_HDR) $(ARMSPEC_HDR)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_SIM) -c $< -o $@

$(SIMPHYS_LIB): $(SIMPHYS_OBJ)
	@mkdir -p $(@D)
	rm -f $@
	ar rcs $@ $^

SIMPHYS_TEST_SRC := $(wildcard tests/sim/test_phys_*.c)
SIMPHYS_TESTS    := $(patsubst tests/sim/%.c,$(TBIN)/%,$(SIMPHYS_TEST_SRC))
UNIT_TESTS       += $(SIMPHYS_TESTS)

$(TBIN)/test_phys_%: tests/sim/test_phys_%.c $(wildcard tests/sim/*.h) tests/unit/unit.h $(SIMPHYS_LIB) \
                     $(ARMSPEC_HDR)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_SIM) $(CHECK_CFLAGS) -Itests/unit -Itests/sim $< $(SIMPHYS_LIB) \
	  $(CHECK_LIBS) -lm $(LDFLAGS_SAN) -o $@

# The benchmark's program: the same library built optimised, no sanitizers.
SIMPHYS_BENCH := $(TBIN)/bench_simphys
ALL_TARGETS += $(SIMPHYS_BENCH)
$(SIMPHYS_BENCH): tests/bench/bench_simphys.c $(SIMPHYS_SRC) $(SIMPHYS_HDR) $(ARMSPEC_HDR)
	@mkdir -p $(@D)
	$(CC) -std=c11 $(WARN) -O2 -Isim/physics -Ifirmware/include -I$(GEN) tests/bench/bench_simphys.c $(SIMPHYS_SRC) -lm -o $@

# Cross-check against the host's kinematics (C++): tests/sim/test_phys_xkin.cpp
# linked with both libraries.
SIMPHYS_XKIN := $(TBIN)/test_phys_xkin
UNIT_TESTS   += $(SIMPHYS_XKIN)
$(SIMPHYS_XKIN): tests/sim/test_phys_xkin.cpp tests/unit/unit.h $(SIMPHYS_HDR) $(SIMPHYS_LIB) \
                 $(BUILD)/lib/libjaco2kin.a
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS_HOST) -Isim/physics -I$(GEN) -Ihost/kin -isystem /usr/include/eigen3 $(CHECK_CFLAGS) \
	  -Itests/unit $< $(SIMPHYS_LIB) $(BUILD)/lib/libjaco2kin.a $(CHECK_LIBS) -lm $(LDFLAGS_SAN) -o $@
