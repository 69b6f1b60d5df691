# Message types: lcm-gen makes C (into build/gen, never committed) and a Java jar for lcm-spy.
LCM_TYPES := $(wildcard lcmtypes/*.lcm)
JAR := build/hrl_types.jar

$(GEN)/.stamp: $(LCM_TYPES) lcmtypes/module.mk
	@rm -rf $(GEN) && mkdir -p $(GEN)
	lcm-gen -c --c-cpath $(GEN) --c-hpath $(GEN) $(LCM_TYPES)
	@touch $@
# lcm-gen writes one .c per type; listing them needs the stamp first, so name them from the .lcm files
LCMTYPES_C := $(patsubst lcmtypes/%.lcm,$(GEN)/hrl_%.c,$(LCM_TYPES))
$(LCMTYPES_C): $(GEN)/.stamp

LIBS += lcmtypes
lcmtypes_SRCS := $(LCMTYPES_C)

$(JAR): $(LCM_TYPES)
	@rm -rf build/java && mkdir -p build/java/src build/java/classes
	lcm-gen -j --jpath build/java/src $(LCM_TYPES)
	javac -nowarn -cp /usr/share/java/lcm.jar -d build/java/classes $$(find build/java/src -name '*.java')
	jar cf $@ -C build/java/classes .
# lcm-gen's code leaves some parameters unused
$(call obj,$(LCMTYPES_C)): CFLAGS += -Wno-unused-parameter
