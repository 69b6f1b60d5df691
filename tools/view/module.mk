# tools/view/: hrl-view, the live window (GTK 3 for the window, cairo for the drawing). The drawing
# is a library (a state fed with decoded messages, a draw function into a cairo context, no I/O),
# unit-tested on an image surface; the program adds LCM and the window, or a headless --screenshot.
VIEW_PKGS := gtk+-3.0
ifneq ($(shell pkg-config --exists $(VIEW_PKGS) 2>/dev/null && echo yes),yes)
ifeq ($(filter deps clean help,$(MAKECMDGOALS)),)
$(info Missing libraries for hrl-view (pkg-config: $(VIEW_PKGS)); run: scripts/install-deps.sh)
endif
endif
VIEW_CFLAGS := $(shell pkg-config --cflags $(VIEW_PKGS) 2>/dev/null)
VIEW_LIBS := $(shell pkg-config --libs $(VIEW_PKGS) 2>/dev/null)
CAIRO_LIBS := $(shell pkg-config --libs cairo fontconfig 2>/dev/null)

LIBS += view
view_SRCS := tools/view/view.c

BINS += hrl-view
hrl-view_SRCS := tools/view/hrl_view_main.c
hrl-view_DEPS := view report learn common lcmtypes

UNIT_TESTS += test_view
test_view_SRCS := tests/unit/test_view.c
test_view_DEPS := view report learn common lcmtypes

$(call obj,$(view_SRCS) $(hrl-view_SRCS) $(test_view_SRCS)): CPPFLAGS += $(VIEW_CFLAGS)
$(B)/bin/hrl-view: LDLIBS += $(VIEW_LIBS)
$(B)/tests/test_view: LDLIBS += $(CAIRO_LIBS)

# The screenshot test's publisher: a test program, not installed, so not in BINS.
VIEW_PUB_OBJ := $(call obj,tests/integration/view_pub.c)
$(VIEW_PUB_OBJ): | $(GEN)/.stamp
-include $(VIEW_PUB_OBJ:.o=.d)
$(B)/tests/view_pub: $(VIEW_PUB_OBJ) $(call libfiles,report learn common lcmtypes)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $^ $(LDLIBS)
unit-tests: $(B)/tests/view_pub
INTEGRATION_TESTS += tests/integration/view_screenshot.sh
