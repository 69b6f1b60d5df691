# learn/: the learning core (INGnet in C++/Eigen behind a C header, actor-critic, lower level,
# Q(lambda), plain baseline, rewards, checkpoint format). Pure libraries; the nodes are listed apart.
LIBS += learn
learn_SRCS := learn/serial.c learn/rewards.c learn/ingnet.cpp learn/ingnet_ref.c \
              learn/actor_critic.c learn/lower.c learn/qlambda.c learn/plain.c

UNIT_TESTS += test_ingnet
test_ingnet_SRCS := tests/unit/test_ingnet.c
test_ingnet_DEPS := learn common

UNIT_TESTS += test_actor_critic
test_actor_critic_SRCS := tests/unit/test_actor_critic.c
test_actor_critic_DEPS := learn common

UNIT_TESTS += test_qlambda
test_qlambda_SRCS := tests/unit/test_qlambda.c
test_qlambda_DEPS := learn common

UNIT_TESTS += test_learn_lower
test_learn_lower_SRCS := tests/unit/test_learn_lower.c
test_learn_lower_DEPS := learn common

UNIT_TESTS += test_learn_plain
test_learn_plain_SRCS := tests/unit/test_learn_plain.c
test_learn_plain_DEPS := learn common

BENCHES += bench_learn
bench_learn_SRCS := bench/bench_learn.c
bench_learn_DEPS := learn common
