# sim/: the ODE model of the robot (library), hrl-sim (process), the robot model's and config's
# tests, the simulator's validation tests and its benchmark. sim/vcan/ has its own module.mk.
UNIT_TESTS += test_robot test_config
test_robot_SRCS := tests/unit/test_robot.c
test_robot_DEPS := common
test_config_SRCS := tests/unit/test_config.c
test_config_DEPS := common

LIBS += sim
sim_SRCS := sim/sim.c sim/sim_node.c

UNIT_TESTS += test_sim
test_sim_SRCS := tests/unit/test_sim.c
test_sim_DEPS := sim common lcmtypes

UNIT_TESTS += test_sim_node
test_sim_node_SRCS := tests/unit/test_sim_node.c
test_sim_node_DEPS := sim common lcmtypes

BINS += hrl-sim
hrl-sim_SRCS := sim/hrl_sim_main.c
hrl-sim_DEPS := sim common lcmtypes

# The integration test's LCM peer: a test program, not installed, so not in BINS.
SIM_PROBE_OBJ := $(call obj,tests/integration/sim_probe.c)
$(SIM_PROBE_OBJ): | $(GEN)/.stamp
-include $(SIM_PROBE_OBJ:.o=.d)
$(B)/tests/sim_probe: $(SIM_PROBE_OBJ) $(call libfiles,common lcmtypes)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $^ $(LDLIBS)
unit-tests: $(B)/tests/sim_probe
INTEGRATION_TESTS += tests/integration/sim_smoke.sh

BENCHES += bench_sim
bench_sim_SRCS := bench/bench_sim.c
bench_sim_DEPS := sim common lcmtypes
