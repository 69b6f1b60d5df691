# sim/vcan/: the virtual CAN robot (the plant behind the MIT motor and pitch-sensor protocol) and
# hrl-vrobot, which puts the ODE sim behind it on a CAN interface of its own.
LIBS += vcan
vcan_SRCS := sim/vcan/vcan.c

BINS += hrl-vrobot
hrl-vrobot_SRCS := sim/vcan/vrobot_main.c
hrl-vrobot_DEPS := sim vcan drivers common lcmtypes
