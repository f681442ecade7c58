# sim/physics/ref_plant.mk: the one source list of the reference plant
# (sim/physics/ref_plant.h, the plant the firmware core's default gains are
# tuned on). Read by the top Makefile before the other fragments, so that
# each program that closes the core's loop on it (build/bin/jaco2-node, the
# unit tests, the self-test scenario on the host and in the Cortex-M4F image,
# the benches) compiles this list with its own flags. It is also part of
# libsimphys (sim/physics/rules.mk), whose suite test_phys_refplant tests it.
REFPLANT_SRC := sim/physics/ref_plant.c
REFPLANT_HDR := sim/physics/ref_plant.h $(GEN)/jaco2_arm.h
REFPLANT_INC := -I$(dir $(REFPLANT_SRC))
