# learn/node/: the trial logic of the lower and upper levels as pure nodes, and their processes.
LIBS += learnnode
learnnode_SRCS := learn/node/learner_node.c learn/node/planner_node.c
