# learn/node/: the trial logic of the lower and upper levels as pure nodes, and their processes.
LIBS += learnnode
learnnode_SRCS := learn/node/learner_node.c learn/node/planner_node.c learn/node/ckpt.c

BINS += hrl-learner
hrl-learner_SRCS := learn/node/hrl_learner_main.c
hrl-learner_DEPS := learnnode learn common lcmtypes

BINS += hrl-planner
hrl-planner_SRCS := learn/node/hrl_planner_main.c
hrl-planner_DEPS := learnnode learn common lcmtypes

UNIT_TESTS += test_nodes
test_nodes_SRCS := tests/unit/test_nodes.c
test_nodes_DEPS := learnnode learn common lcmtypes

UNIT_TESTS += test_serial
test_serial_SRCS := tests/unit/test_serial.c
test_serial_DEPS := learnnode learn common lcmtypes

UNIT_TESTS += test_ckpt_split
test_ckpt_split_SRCS := tests/unit/test_ckpt_split.c
test_ckpt_split_DEPS := learnnode learn common lcmtypes
