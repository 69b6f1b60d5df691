# tools/: the operator's programs over the stack: hrl-ctl (commands, status view), hrl-report (log ->
# CSV and plots), the lcm-spy launcher (`make spy`). Report parsing is a library with unit tests.
LIBS += report
report_SRCS := tools/report_msg.c tools/report_run.c tools/report_log.c tools/report_out.c \
               tools/report_synth.c tools/report_info.c tools/report_anim.c

BINS += hrl-report
hrl-report_SRCS := tools/hrl_report.c
hrl-report_DEPS := report common lcmtypes

UNIT_TESTS += test_report
test_report_SRCS := tests/unit/test_report.c
test_report_DEPS := report common lcmtypes

BINS += hrl-ctl
hrl-ctl_SRCS := tools/hrl_ctl.c tools/ctl_logic.c
hrl-ctl_DEPS := common lcmtypes

INTEGRATION_TESTS += tests/integration/tools_replay.sh tests/integration/tools_ctl.sh \
                     tests/integration/tools_spy.sh \
                     tests/integration/tools_report.sh tests/integration/tools_report_info.sh \
                     tests/integration/tools_report_paper.sh tests/integration/tools_report_anim.sh \
                     tests/integration/tools_train_out.sh \
                     tests/integration/tools_java_decode.sh

# make spy [JOIN=RUN_DIR|PID | LOG=run.lcm] [LCM_URL=...]: lcm-spy with the project's types.
# JOIN: the private network of the stack scripts/run-sim.sh runs for that run folder (or of that
# process), named exactly, never guessed; LOG: replays it in a loop into a new private network of
# its own, never into a running stack; neither: an empty new one. HRL_NETNS=host: the robot's.
.PHONY: spy
spy: $(JAR)
	LCM_URL='$(LCM_URL)' tools/spy.sh $(if $(JOIN),--join '$(JOIN)') $(if $(LOG),--replay '$(LOG)' --loop)

# The stand-in receivers of tools_ctl.sh (latching servo and CAN driver, a TRIAL flood): built
# with the unit tests into build/tests, never installed.
CTL_PEER := $(B)/tests/ctl_peer
CTL_PEER_OBJ := $(call obj,tests/integration/ctl_peer.c)
$(CTL_PEER): $(CTL_PEER_OBJ) $(call libfiles,common lcmtypes)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $^ $(LDLIBS)
$(CTL_PEER_OBJ): | $(GEN)/.stamp
-include $(CTL_PEER_OBJ:.o=.d)
unit-tests: $(CTL_PEER)
