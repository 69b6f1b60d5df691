# drivers/: the MIT actuator and pitch-sensor codecs, the CAN transport, the driver state machine;
# hrl-can. The VM test of the real SocketCAN path: make test-can-vm.
LIBS += drivers
drivers_SRCS := drivers/can_mit.c drivers/can_signal.c drivers/can_transport.c \
                drivers/can_config.c drivers/can_driver.c

UNIT_TESTS += test_can_codec
test_can_codec_SRCS := tests/unit/test_can_codec.c
test_can_codec_DEPS := drivers common lcmtypes

UNIT_TESTS += test_can_driver
test_can_driver_SRCS := tests/unit/test_can_driver.c
test_can_driver_DEPS := vcan drivers common lcmtypes

BINS += hrl-can
hrl-can_SRCS := drivers/hrl_can_main.c
hrl-can_DEPS := drivers common lcmtypes
