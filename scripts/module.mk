# scripts/: the start scripts. run-robot.sh needs a robot; its test runs it against stand-ins.
INTEGRATION_TESTS += tests/integration/robot_script.sh
INTEGRATION_TESTS += tests/integration/sim_script.sh
# the robot stack end to end against hrl-vrobot over the unix socket (docs/operating.md 2.6)
INTEGRATION_TESTS += tests/integration/robot_stack.sh

# make robot-demo: Section 4 through the hardware stack, without hardware (scripts/robot-demo.sh):
# hrl-train learns 3.1, then run-robot.sh drives hrl-vrobot through hrl-can in real time
.PHONY: robot-demo
ROBOT_DEMO_SEED ?= 1
robot-demo:
	@scripts/install-deps.sh
	@$(MAKE) --no-print-directory bins
	scripts/netns-run.sh scripts/robot-demo.sh -s $(ROBOT_DEMO_SEED)
# the scripts' -h texts, value options without a value, install-deps' options, make help, Ctrl-C's report
INTEGRATION_TESTS += tests/integration/script_cli.sh
