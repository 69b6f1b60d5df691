# sim/vcan/: the virtual CAN robot (the plant behind the MIT motor and pitch-sensor protocol) and
# hrl-vrobot, which puts the ODE sim behind it on a CAN interface of its own.
LIBS += vcan
vcan_SRCS := sim/vcan/vcan.c

BINS += hrl-vrobot
hrl-vrobot_SRCS := sim/vcan/vrobot_main.c
hrl-vrobot_DEPS := sim vcan drivers common lcmtypes

UNIT_TESTS += test_can_vrobot
test_can_vrobot_SRCS := tests/unit/test_can_vrobot.c
test_can_vrobot_DEPS := vcan drivers common lcmtypes
