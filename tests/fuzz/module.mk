# tests/fuzz/: reliability tests (issue 9). The fault tests' LCM tool, the fault_*.sh integration
# tests, libFuzzer targets (clang only: `make fuzz-build`, `make fuzz-short`) and `make soak`.
FAULT_GARBAGE := $(B)/tests/fault_garbage
FAULT_GARBAGE_OBJ := $(call obj,tests/integration/fault_garbage.c)
$(FAULT_GARBAGE_OBJ): | $(GEN)/.stamp
-include $(FAULT_GARBAGE_OBJ:.o=.d)
$(FAULT_GARBAGE): $(FAULT_GARBAGE_OBJ) $(call libfiles,common lcmtypes)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $^ $(LDLIBS)
unit-tests: $(FAULT_GARBAGE)
INTEGRATION_TESTS += tests/integration/fault_garbage.sh tests/integration/fault_flood.sh
INTEGRATION_TESTS += tests/integration/fault_kill.sh tests/integration/fault_disk.sh
INTEGRATION_TESTS += tests/integration/fault_net.sh tests/integration/security.sh tests/integration/operator_resume.sh

# ---- libFuzzer targets (clang only) ---------------------------------------------------------------
# Sources are rebuilt with clang and the fuzzer's coverage and ASan/UBSan instrumentation into
# build/fuzz/ (the gcc objects are not instrumented). `make fuzz-short` runs each target for
# FUZZ_SECONDS (default 7 s each); tests/fuzz/run.sh is the runner.
FUZZ_CC  ?= clang
FUZZ_CXX ?= clang++
HAVE_FUZZ := $(shell command -v $(FUZZ_CC) >/dev/null 2>&1 && command -v $(FUZZ_CXX) >/dev/null 2>&1 && echo yes)
FZ := build/fuzz
FUZZ_SAN := -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer
FUZZ_FLAGS := -O1 -g $(FUZZ_SAN) -fsanitize=fuzzer-no-link -Wall -Wno-unused-parameter
FUZZ_LIB_SRCS := $(common_SRCS) $(learn_SRCS) $(learnnode_SRCS) $(control_SRCS) $(sim_SRCS) \
                 $(drivers_SRCS) $(vcan_SRCS) $(wildcard tools/report_*.c) tools/ctl_logic.c
FUZZ_TARGETS := fuzz_config fuzz_ckpt fuzz_nodes fuzz_can fuzz_lcm fuzz_report fuzz_resend fuzz_ctl
fz_obj = $(patsubst %.cpp,$(FZ)/obj/%.o,$(patsubst %.c,$(FZ)/obj/%.o,$(1)))
FUZZ_LIB_OBJS := $(call fz_obj,$(FUZZ_LIB_SRCS) $(LCMTYPES_C))
$(FZ)/obj/%.o: %.c | $(GEN)/.stamp
	@mkdir -p $(@D)
	$(FUZZ_CC) $(CPPFLAGS) -std=gnu11 $(FUZZ_FLAGS) -c -o $@ $<
$(FZ)/obj/%.o: %.cpp | $(GEN)/.stamp
	@mkdir -p $(@D)
	$(FUZZ_CXX) $(CPPFLAGS) -std=c++17 $(FUZZ_FLAGS) $(shell pkg-config --cflags eigen3 2>/dev/null) -c -o $@ $<
# kept between builds (as prerequisites of a pattern rule they would be intermediate, deleted
# after every link and all rebuilt the next time)
.SECONDARY: $(FUZZ_LIB_OBJS) $(patsubst %,$(FZ)/obj/tests/fuzz/%.o,$(FUZZ_TARGETS))
$(FZ)/%: $(FZ)/obj/tests/fuzz/%.o $(FUZZ_LIB_OBJS)
	$(FUZZ_CXX) $(FUZZ_SAN) -fsanitize=fuzzer -o $@ $^ $(LDLIBS)
-include $(wildcard $(FZ)/obj/*/*.d $(FZ)/obj/*/*/*.d)

.PHONY: fuzz fuzz-build fuzz-short fuzz-long soak
fuzz: fuzz-long
ifeq ($(HAVE_FUZZ),yes)
fuzz-build: $(addprefix $(FZ)/,$(FUZZ_TARGETS))
fuzz-short: fuzz-build
	tests/fuzz/run.sh $${FUZZ_SECONDS:-7} $(FUZZ_TARGETS)
fuzz-long: fuzz-build
	tests/fuzz/run.sh $${FUZZ_SECONDS:-600} $(FUZZ_TARGETS)
# in make test only where clang and libFuzzer exist
test-integration: fuzz-short
else
fuzz-build fuzz-short fuzz-long:
	@echo "fuzz: $(FUZZ_CC)/$(FUZZ_CXX) not found (scripts/install-deps.sh installs clang); skipped"
endif

# make soak: the long runs (bench/soak.sh), never in CI
soak: all $(if $(HAVE_FUZZ),fuzz-build)
	scripts/netns-run.sh bench/soak.sh
