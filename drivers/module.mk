# drivers/: the MIT actuator and pitch-sensor codecs, the CAN transport, the driver state machine;
# hrl-can. The VM test of the real SocketCAN path: make test-can-vm.
LIBS += drivers
drivers_SRCS := drivers/can_mit.c drivers/can_signal.c drivers/can_transport.c drivers/actuator.c \
                drivers/actuator_mit.c \
                drivers/can_config.c drivers/can_driver.c drivers/can_probe.c

UNIT_TESTS += test_can_codec
test_can_codec_SRCS := tests/unit/test_can_codec.c
test_can_codec_DEPS := drivers common lcmtypes

UNIT_TESTS += test_can_driver
test_can_driver_SRCS := tests/unit/test_can_driver.c
test_can_driver_DEPS := vcan drivers common lcmtypes

BINS += hrl-can
hrl-can_SRCS := drivers/hrl_can_main.c
hrl-can_DEPS := drivers common lcmtypes

# the bring-up tool: who answers on which id, in which reply convention
BINS += hrl-can-probe
hrl-can-probe_SRCS := drivers/hrl_can_probe_main.c drivers/probe_motion.c
hrl-can-probe_DEPS := drivers common lcmtypes

# its pure parts: the dead-man, hold and jog, measure
UNIT_TESTS += test_can_probe
test_can_probe_SRCS := tests/unit/test_can_probe.c drivers/probe_motion.c
test_can_probe_DEPS := common

# the bus between hrl-can-probe and hrl-vrobot for its tests (a decoded log of every frame): built
# with the unit tests into build/tests, never installed
PROBE_TAP := $(B)/tests/probe_tap
PROBE_TAP_OBJ := $(call obj,tests/integration/probe_tap.c)
$(PROBE_TAP): $(PROBE_TAP_OBJ) $(call libfiles,drivers common lcmtypes)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $^ $(LDLIBS)
$(PROBE_TAP_OBJ): | $(GEN)/.stamp
-include $(PROBE_TAP_OBJ:.o=.d)
unit-tests: $(PROBE_TAP)

# The helper of the CAN integration and VM tests (posture player, log checker): built with the unit
# tests into build/tests, never installed.
CAN_VMTOOL := $(B)/tests/can_vmtool
CAN_VMTOOL_OBJ := $(call obj,tests/vm/can_vmtool.c)
$(CAN_VMTOOL): $(CAN_VMTOOL_OBJ) $(call libfiles,drivers common lcmtypes)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $^ $(LDLIBS)
$(CAN_VMTOOL_OBJ): | $(GEN)/.stamp
-include $(CAN_VMTOOL_OBJ:.o=.d)
unit-tests: $(CAN_VMTOOL)

INTEGRATION_TESTS += tests/integration/can_stack.sh tests/integration/can_probe.sh tests/integration/can_config.sh \
                     tests/integration/can_probe_hold.sh tests/integration/can_probe_measure.sh

# The bus between hrl-can and hrl-vrobot for the CAN fault tests (flood, faults, bus-off, e-stop):
# built with the unit tests into build/tests, never installed.
CAN_TAP := $(B)/tests/can_tap
CAN_TAP_OBJ := $(call obj,tests/integration/can_tap.c)
$(CAN_TAP): $(CAN_TAP_OBJ) $(call libfiles,drivers common lcmtypes)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $^ $(LDLIBS)
$(CAN_TAP_OBJ): | $(GEN)/.stamp
-include $(CAN_TAP_OBJ:.o=.d)
unit-tests: $(CAN_TAP)
INTEGRATION_TESTS += tests/integration/fault_can.sh

BENCHES += bench_can
bench_can_SRCS := bench/bench_can.c
bench_can_DEPS := vcan drivers common lcmtypes

# The real SocketCAN path in a VM (Debian kernel under qemu TCG): `make test-can-vm` alone, and in
# make test / make bench when qemu is installed. It skips when the kernel package cannot be fetched,
# unless HRL_REQUIRE_VM=1.
.PHONY: test-can-vm
test-can-vm: bins $(CAN_VMTOOL)
	tests/vm/can_vm.sh
ifneq ($(shell command -v qemu-system-x86_64 2>/dev/null),)
INTEGRATION_TESTS += tests/vm/can_vm.sh
BENCH_SCRIPTS += bench/can_vm.sh
# integration tests run in a namespace without network: the kernel package is fetched before, here
.PHONY: can-vm-kernel
can-vm-kernel:
	@tests/vm/fetch-kernel.sh build/vm >/dev/null || echo "can-vm-kernel: no kernel package: the VM test will skip"
test-integration run-integration-tests bench: can-vm-kernel
endif
