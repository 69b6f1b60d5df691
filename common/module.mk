# common/: robot model and kinematics, config loading, LCM and RT helpers, RNG.
LIBS += common
common_SRCS := $(wildcard common/*.c)
