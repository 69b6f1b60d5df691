# common/: robot model and kinematics, config loading, LCM and RT helpers, RNG.
LIBS += common
common_SRCS := $(wildcard common/*.c)

UNIT_TESTS += test_lcm_safe
test_lcm_safe_SRCS := tests/unit/test_lcm_safe.c
test_lcm_safe_DEPS := common lcmtypes

UNIT_TESTS += test_cli
test_cli_SRCS := tests/unit/test_cli.c
test_cli_DEPS := common
# every program's command-line conventions, --version, --print-config, run-folder provenance
INTEGRATION_TESTS += tests/integration/cli_conventions.sh
