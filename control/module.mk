# control/: the servo law and its node logic (library), hrl-servo (process), their tests and bench.
UNIT_TESTS += test_rt
test_rt_SRCS := tests/unit/test_rt.c
test_rt_DEPS := common

LIBS += control
control_SRCS := control/servo.c

UNIT_TESTS += test_servo
test_servo_SRCS := tests/unit/test_servo.c
test_servo_DEPS := control common lcmtypes

BINS += hrl-servo
hrl-servo_SRCS := control/servo_main.c
hrl-servo_DEPS := control common lcmtypes

# The peer of the integration tests and the bench (plant, learner, checker): built with the unit
# tests into build/tests, so `make test` and `make bench` have it, and never installed.
SERVO_PEER := $(B)/tests/servo_peer
SERVO_PEER_OBJ := $(call obj,tests/integration/servo_peer.c)
$(SERVO_PEER): $(SERVO_PEER_OBJ) $(call libfiles,control common lcmtypes)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $^ $(LDLIBS)
$(SERVO_PEER_OBJ): | $(GEN)/.stamp
-include $(SERVO_PEER_OBJ:.o=.d)
unit-tests: $(SERVO_PEER)

# One forged datagram of each kind into a running lockstep stack (tests/integration/stack_forged.sh)
FORGE_ONCE := $(B)/tests/forge_once
FORGE_ONCE_OBJ := $(call obj,tests/integration/forge_once.c)
$(FORGE_ONCE): $(FORGE_ONCE_OBJ) $(call libfiles,common lcmtypes)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $^ $(LDLIBS)
$(FORGE_ONCE_OBJ): | $(GEN)/.stamp
-include $(FORGE_ONCE_OBJ:.o=.d)
unit-tests: $(FORGE_ONCE)

INTEGRATION_TESTS += tests/integration/servo_clocked.sh tests/integration/servo_lockstep.sh
# issue 17: the lockstep protocol against an operator's long e-stop, a second stack, crossed limits,
# one forged datagram
INTEGRATION_TESTS += tests/integration/operator_hold.sh tests/integration/two_stacks.sh tests/integration/stack_limits.sh \
  tests/integration/stack_forged.sh

BENCHES += bench_servo
bench_servo_SRCS := bench/bench_servo.c
bench_servo_DEPS := control common lcmtypes
BENCH_SCRIPTS += bench/servo_latency.sh
