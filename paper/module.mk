# paper/: `make paper` runs every experiment of the paper (scripts/paper.sh, one hrl-train process
# per experiment and seed, PAPER_JOBS at a time, resumable) and writes docs/results.md and its plots
# (scripts/paper-report.sh). The report is written even when a run failed; make still fails then.
#   make paper PAPER_JOBS=2 PAPER_ARGS="--seeds 3"      make paper-quick (a smoke, 2 seeds x 30 trials)
PAPER_JOBS ?= $(shell nproc 2>/dev/null || echo 2)
PAPER_OUT  ?= runs/paper
PAPER_ARGS ?=
.PHONY: paper-quick
paper: $(B)/bin/hrl-train $(B)/bin/hrl-report
	@st=0; scripts/paper.sh -o $(PAPER_OUT) -j $(PAPER_JOBS) --bin $(B)/bin/hrl-train $(PAPER_ARGS) || st=1; \
	  scripts/paper-report.sh -i $(PAPER_OUT) -o docs/results.md --keep docs/results/earlier.md || st=1; exit $$st
paper-quick: $(B)/bin/hrl-train $(B)/bin/hrl-report
	@st=0; scripts/paper.sh --quick -o runs/paper-quick -j $(PAPER_JOBS) --bin $(B)/bin/hrl-train $(PAPER_ARGS) || st=1; \
	  scripts/paper-report.sh -i runs/paper-quick -o runs/paper-quick/report/results.md \
	    --title "Smoke run (paper.sh --quick): plumbing, not results" || st=1; exit $$st

INTEGRATION_TESTS += tests/integration/paper_quick.sh tests/integration/paper_schedule.sh
