# bench/diag_*.c: diagnostics of the stand-up investigation (docs/notebook/investigation-standup.md,
# docs/notebook/feasibility-standup.md, docs/notebook/standup.md): the simulator and the servo law alone, no LCM.
DIAGS += diag_reach diag_feasible
diag_reach_SRCS := bench/diag_reach.c
diag_reach_DEPS := control sim common lcmtypes
diag_feasible_SRCS := bench/diag_feasible.c
diag_feasible_DEPS := control sim common lcmtypes
BENCH_SCRIPTS += bench/paper_bound.sh
