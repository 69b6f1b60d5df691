# scripts/: the start scripts. run-robot.sh needs a robot; its test runs it against stand-ins.
INTEGRATION_TESTS += tests/integration/robot_script.sh
INTEGRATION_TESTS += tests/integration/sim_script.sh
