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
