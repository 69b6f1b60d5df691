# tools/train/: hrl-train, the one-process experiment runner (composes sim, control and learn).
LIBS += train
train_SRCS := tools/train/train.c

BINS += hrl-train
hrl-train_SRCS := tools/train/hrl_train_main.c
hrl-train_DEPS := train learnnode learn control sim common lcmtypes

INTEGRATION_TESTS += tests/integration/stack_equals_train.sh tests/integration/train_ckpt.sh
BENCH_SCRIPTS += bench/train_speed.sh bench/stack_speed.sh
