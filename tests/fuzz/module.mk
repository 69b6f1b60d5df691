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
INTEGRATION_TESTS += tests/integration/fault_garbage.sh
INTEGRATION_TESTS += tests/integration/fault_kill.sh tests/integration/fault_disk.sh
