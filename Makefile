# Top-level build. Every library through pkg-config; out of tree into build/ (build/san/ for the
# sanitizer build of the tests). Each folder adds its libraries, programs and tests in its module.mk.
# `make help` lists the targets.
.DEFAULT_GOAL := all
SHELL := /bin/bash

PREFIX  ?= /usr/local
DESTDIR ?=
SAN     ?= 0
ifeq ($(SAN),1)
B := build/san
SANFLAGS := -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all
else
B := build
SANFLAGS :=
endif
GEN := build/gen

# Dependencies are checked once, with a clear message, before anything is compiled.
PKGS := lcm ode eigen3 check inih
HAVE_PKGS := $(shell pkg-config --exists $(PKGS) 2>/dev/null && echo yes)
ifneq ($(HAVE_PKGS),yes)
ifeq ($(filter deps clean help,$(MAKECMDGOALS)),)
$(info Missing libraries (pkg-config: $(PKGS)); run: scripts/install-deps.sh  (make run does it for you))
endif
endif

OPT      ?= -O2
WARN     := -Wall -Wextra -Werror -Wno-format-truncation  # truncated error texts are fine
CPPFLAGS := -I. -I$(GEN) $(shell pkg-config --cflags lcm ode inih 2>/dev/null) -MMD -MP
CFLAGS   := -std=gnu11 $(OPT) -g $(WARN) $(SANFLAGS) -fno-strict-aliasing
CXXFLAGS := -std=c++17 $(OPT) -g $(WARN) $(SANFLAGS) -fno-exceptions -fno-rtti \
            $(shell pkg-config --cflags eigen3 2>/dev/null)
LDFLAGS  := $(SANFLAGS) -pthread
LDLIBS   := $(shell pkg-config --libs lcm ode inih 2>/dev/null) -lstdc++ -lm -lrt
CHECK_LIBS := $(shell pkg-config --libs check 2>/dev/null)

# ---- registries filled by the module.mk files -------------------------------------------------
#   LIBS += name          name_SRCS := a.c b.cpp             -> $(B)/lib/libhrl_name.a
#   BINS += prog          prog_SRCS := main.c  prog_DEPS := libs, highest first   -> $(B)/bin/prog
#   UNIT_TESTS += t       t_SRCS, t_DEPS (linked with Check)  -> $(B)/tests/t, run by make test
#   BENCHES += b          b_SRCS, b_DEPS                      -> $(B)/bench/b, run by make bench
#   DIAGS += d            d_SRCS, d_DEPS                      -> $(B)/diag/d, diagnostics (make diag)
LIBS :=
BINS :=
UNIT_TESTS :=
BENCHES :=
DIAGS :=
INTEGRATION_TESTS :=   # scripts run by make test after the unit tests (in the private network)
BENCH_SCRIPTS :=       # scripts run by make bench after the bench programs

obj = $(patsubst %.cpp,$(B)/obj/%.o,$(patsubst %.c,$(B)/obj/%.o,$(1)))
libfile = $(B)/lib/libhrl_$(1).a
libfiles = $(foreach l,$(1),$(call libfile,$(l)))

include lcmtypes/module.mk
include $(sort $(filter-out lcmtypes/module.mk,$(wildcard */module.mk */*/module.mk)))


define LIB_RULE
$(call libfile,$(1)): $(call obj,$($(1)_SRCS))
	@mkdir -p $$(@D)
	$$(AR) rcs $$@ $$^
endef
define PROG_RULE
$(2)/$(1): $(call obj,$($(1)_SRCS)) $(call libfiles,$($(1)_DEPS))
	@mkdir -p $$(@D)
	$$(CC) $$(LDFLAGS) -o $$@ $$^ $(3) $$(LDLIBS)
endef
$(foreach l,$(LIBS),$(eval $(call LIB_RULE,$(l))))
$(foreach p,$(BINS),$(eval $(call PROG_RULE,$(p),$(B)/bin,)))
$(foreach t,$(UNIT_TESTS),$(eval $(call PROG_RULE,$(t),$(B)/tests,$(CHECK_LIBS))))
$(foreach t,$(BENCHES),$(eval $(call PROG_RULE,$(t),$(B)/bench,)))
$(foreach t,$(DIAGS),$(eval $(call PROG_RULE,$(t),$(B)/diag,)))

ALL_SRCS := $(foreach x,$(LIBS) $(BINS) $(UNIT_TESTS) $(BENCHES) $(DIAGS),$($(x)_SRCS))
ALL_OBJS := $(call obj,$(ALL_SRCS))
# every object waits for the generated message headers
$(ALL_OBJS): | $(GEN)/.stamp

# The version every program prints (--version, at start, in run folders): VERSION, and the commit
# built from (`git describe --always --dirty`; "unknown" without git). The header is rewritten only
# when that changes, so a new commit recompiles common/cli.c alone.
HRL_COMMIT_NOW = $(shell git describe --always --dirty 2>/dev/null || echo unknown)
$(GEN)/hrl_version.h: FORCE | $(GEN)/.stamp
	@printf '#define HRL_VERSION "%s"\n#define HRL_COMMIT "%s"\n' "$$(cat VERSION)" "$(HRL_COMMIT_NOW)" >$@.tmp
	@if cmp -s $@.tmp $@; then rm -f $@.tmp; else mv $@.tmp $@; fi
$(B)/obj/common/cli.o build/fuzz/obj/common/cli.o: $(GEN)/hrl_version.h
# FORCE: a target with no rule and no file, so always out of date (not .PHONY: an internal name)
FORCE:

$(B)/obj/%.o: %.c
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(CFLAGS) -c -o $@ $<
$(B)/obj/%.o: %.cpp
	@mkdir -p $(@D)
	$(CXX) $(CPPFLAGS) $(CXXFLAGS) -c -o $@ $<
-include $(ALL_OBJS:.o=.d)

BIN_FILES   := $(addprefix $(B)/bin/,$(BINS))
TEST_FILES  := $(addprefix $(B)/tests/,$(UNIT_TESTS))
BENCH_FILES := $(addprefix $(B)/bench/,$(BENCHES))
DIAG_FILES  := $(addprefix $(B)/diag/,$(DIAGS))

.PHONY: all bins diag unit-tests run-unit-tests run-integration-tests test test-unit test-san test-integration bench run \
        clean install deps help paper
all: bins $(JAR) unit-tests diag
bins: $(BIN_FILES)
unit-tests: $(TEST_FILES)
# the investigation's diagnostics (docs/notebook/standup.md, docs/notebook/investigation-standup.md): built, never run by CI
diag: $(DIAG_FILES)

deps:
	scripts/install-deps.sh

# CK_FORK=yes: each test in its own process, so one crash is one failure, not the suite
run-unit-tests: $(TEST_FILES)
	@fail=0; for t in $(TEST_FILES); do \
	  CK_FORK=yes CK_VERBOSITY=$${CK_VERBOSITY:-normal} $$t || fail=1; done; exit $$fail

run-integration-tests:
	@fail=0; for s in $(INTEGRATION_TESTS); do echo "== $$s"; scripts/netns-run.sh $$s || fail=1; done; exit $$fail

test-unit: all
	$(MAKE) --no-print-directory run-unit-tests
test-san:
	$(MAKE) --no-print-directory SAN=1 OPT=-O1 run-unit-tests
test-integration: all
	$(MAKE) --no-print-directory run-integration-tests
# one after the other (make -j2 still compiles in parallel): the integration tests run real
# processes and must not compete with the sanitizer build for the two cores
test:
	$(MAKE) --no-print-directory all
	$(MAKE) --no-print-directory run-unit-tests
	$(MAKE) --no-print-directory SAN=1 OPT=-O1 run-unit-tests
	$(MAKE) --no-print-directory run-integration-tests
	$(MAKE) --no-print-directory fuzz-short
	@echo "make test: all suites passed"

# make test-slurm: the cluster path of docs/experiments.md on a one-node Slurm cluster of its own
# (slurm-wlm and munge, installed by install-deps.sh --with-slurm; every file in build/slurm-test/),
# the cluster's tables against the same runs made locally. Not in make test. SLURM_TEST_ARGS: e.g.
# --break (a different local run: must fail), --trials N, --pack N.
.PHONY: test-slurm
test-slurm:
	scripts/install-deps.sh --with-slurm
	$(MAKE) --no-print-directory all
	scripts/netns-run.sh tests/slurm/test_slurm.sh $(SLURM_TEST_ARGS)

bench: all $(BENCH_FILES)
	@for b in $(BENCH_FILES); do echo "== $$b"; $$b || exit 1; done
	@for s in $(BENCH_SCRIPTS); do echo "== $$s"; scripts/netns-run.sh $$s || exit 1; done

# make run: the paper's Section 3.1 (config/experiments/3.1-two-joint.ini) over the whole LCM stack,
# stopped at 10 stand-ups or RUN_TRIALS trials. Seed 2 stands up for the 10th time at trial 540
# (seeds 1-10: 9 of 10 do within 1000 trials, at trials 511-837; docs/notebook/standup.md section 7); the
# stack runs ~2-4x real time here. VIEW=1: hrl-view's window beside the run (HRL_VIEW for run-sim.sh).
RUN_TRIALS ?= 1000
RUN_SEED ?= 2
run:
	@scripts/install-deps.sh
	@$(MAKE) --no-print-directory all
	$(if $(VIEW),HRL_VIEW=$(VIEW) )scripts/netns-run.sh scripts/run-sim.sh -c config/experiments/3.1-two-joint.ini -s $(RUN_SEED) \
	  --set run.max_trials=$(RUN_TRIALS)

# make install PREFIX=/usr/local DESTDIR=: the programs and the launchers (hrl-run-sim, hrl-run-robot,
# hrl-spy, hrl-netns-run: scripts/hrl-launcher) in PREFIX/bin; the start scripts, spy.sh and config/
# in PREFIX/share/hrl; the types jar in PREFIX/share/java; the robot's systemd units and networkd file
# (deploy/) in PREFIX/lib/systemd/{system,network}, with PREFIX written into their paths.
LAUNCHERS := hrl-run-sim hrl-run-robot hrl-spy hrl-netns-run
I := $(DESTDIR)$(PREFIX)
install: bins $(JAR)
	install -d $(I)/bin $(I)/share/hrl/config $(I)/share/hrl/scripts/lib $(I)/share/hrl/tools \
	  $(I)/share/hrl/deploy $(I)/share/java $(I)/lib/systemd/system $(I)/lib/systemd/network
	install -m 755 $(BIN_FILES) $(I)/bin
	for l in $(LAUNCHERS); do install -m 755 scripts/hrl-launcher $(I)/bin/$$l; done
	install -m 755 scripts/run-sim.sh scripts/run-robot.sh scripts/netns-run.sh $(I)/share/hrl/scripts
	install -m 644 scripts/lib/stack-config.sh $(I)/share/hrl/scripts/lib
	install -m 755 tools/spy.sh $(I)/share/hrl/tools
	cp -r config/. $(I)/share/hrl/config/
	install -m 644 $(JAR) $(I)/share/java/
	for u in $(DEPLOY_UNITS); do sed 's|@PREFIX@|$(PREFIX)|g' $$u >$(I)/lib/systemd/system/$${u##*/}; done
	install -m 644 $(DEPLOY_NETWORK) $(I)/lib/systemd/network
	install -m 644 deploy/robot.env $(I)/share/hrl/deploy/robot.env.example

clean:
	rm -rf build

# make help: one line per target (tests/integration/script_cli.sh checks that every .PHONY target
# of the Makefile and the module.mk files has its line)
help:
	@printf '%s\n' \
	  'make, make all        build everything into build/: programs, unit tests, diagnostics, types jar' \
	  'make bins             the programs only (build/bin)' \
	  'make run              the simulated stack learns to stand up (RUN_SEED=2 RUN_TRIALS=1000, VIEW=1)' \
	  'make test             unit tests plain and under ASan/UBSan, integration tests, make fuzz-short' \
	  'make test-unit        the unit tests only (make test-san: under ASan/UBSan, build/san)' \
	  'make test-san         the unit tests under ASan/UBSan' \
	  'make test-integration the integration tests (private network; with make fuzz-short)' \
	  'make unit-tests       build the unit tests without running them' \
	  'make run-unit-tests   run the built unit tests (make run-integration-tests: the scripts)' \
	  'make run-integration-tests   run the integration scripts, each in scripts/netns-run.sh' \
	  'make bench            benchmarks that print figures (ratios measured in the same run)' \
	  'make diag             build the stand-up investigation diagnostics (build/diag; never run)' \
	  'make paper            every experiment of the paper, then docs/results.md (PAPER_JOBS, PAPER_ARGS)' \
	  'make paper-quick      smoke run of make paper, both phases, into runs/paper-quick/' \
	  'make robot-demo       Section 4 over the hardware path against hrl-vrobot (ROBOT_DEMO_SEED)' \
	  'make spy              lcm-spy with the types (JOIN=runs/<name> a running stack, LOG=run.lcm a replay)' \
	  'make soak             the long reliability runs (bench/soak.sh; never in CI)' \
	  'make fuzz-build       build the libFuzzer targets (needs clang)' \
	  'make fuzz-short       each fuzz target for FUZZ_SECONDS (default 7; in make test)' \
	  'make fuzz-long        each fuzz target for FUZZ_SECONDS (default 600)' \
	  'make fuzz             the same as make fuzz-long' \
	  'make test-can-vm      the real SocketCAN path in a qemu VM' \
	  'make test-slurm       the Slurm recipe on a one-node cluster of its own vs the same runs locally' \
	  'make can-vm-kernel    fetch the VM test kernel (before the tests, which have no network)' \
	  'make install          PREFIX=/usr/local DESTDIR=: programs, launchers (hrl-run-sim, hrl-run-robot,' \
	  '                      hrl-spy, hrl-netns-run), config, jar, systemd units (docs/operating.md 8)' \
	  'make deps             scripts/install-deps.sh: the Debian packages (root or sudo)' \
	  'make clean            remove build/' \
	  'make help             this list'
