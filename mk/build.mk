# One build variant of suelo. Invoked by the top-level Makefile as
#   make -f mk/build.mk VARIANT=host|san|armhf <target>
# Every variant builds the same sources into build/$(VARIANT)/.
VARIANT ?= host
BUILD   := build/$(VARIANT)

CXX        := g++
AR         := ar
ARCH_FLAGS :=
MAIN_LDFLAGS :=
RUN_WRAPPER :=
OPT        := -O2 -g

ifeq ($(VARIANT),armhf)
include toolchain/armhf.mk
endif
ifeq ($(VARIANT),san)
OPT        := -O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all
SAN_LDFLAGS := -fsanitize=address,undefined
endif

EIGEN_CFLAGS := -isystem /usr/include/eigen3
CPPFLAGS := -I. $(EIGEN_CFLAGS) -DSUELO_VARIANT=\"$(VARIANT)\"
CXXFLAGS := -std=c++17 $(OPT) $(ARCH_FLAGS) -ffp-contract=off -Wall -Wextra -Werror -Wshadow \
            -pthread -MMD -MP
LDFLAGS  := -pthread $(SAN_LDFLAGS)
LIBS     := -lgpiod -lturbojpeg -lpng16 -lz -linih -lnettle -lm

# One static library per layer (toolchain/check_layers.sh, the table the
# includes are checked against; README, Layout): build/VARIANT/lib/libL.a
# of the layer's folder's own sources (folder/*.cpp). LAYERS is bottom up,
# LAYER_USES_L the layers L may use, top down: linked after L and in that
# order, never grouped, so the linker resolves calls downwards only.
$(BUILD)/layers.mk: toolchain/check_layers.sh
	@mkdir -p $(@D)
	$(Q)bash toolchain/check_layers.sh --make > $@.tmp && mv $@.tmp $@
include $(BUILD)/layers.mk

# The station (suelo station) is a laptop tool: host builds only, with
# libwebsockets and the page embedded from station/page.html.
ifeq ($(VARIANT),armhf)
LAYERS := $(filter-out station,$(LAYERS))
else
CPPFLAGS += -DSUELO_HAVE_STATION
LIBS     += -lwebsockets
endif
# The board calibration (suelo calibrate --squares) links OpenCV: host
# builds only, never the robot's static ARM binary.
ifneq ($(VARIANT),armhf)
CPPFLAGS += -DSUELO_HAVE_OPENCV
LIBS     += -lopencv_calib3d -lopencv_imgproc -lopencv_core
$(BUILD)/obj/app/board_calibration.o: CPPFLAGS += -isystem /usr/include/opencv4
else
HOST_ONLY_SRCS := app/board_calibration.cpp
endif
lib_of      = $(BUILD)/lib/lib$(subst /,_,$(1)).a
# Layer L's library and those it uses, in link order.
libs_from   = $(call lib_of,$(1)) $(foreach u,$(filter $(LAYERS),$(LAYER_USES_$(1))),$(call lib_of,$(u)))
MAINS       := app/main.cpp app/laptop/main.cpp
layer_objs  = $(patsubst %.cpp,$(BUILD)/obj/%.o,$(filter-out $(MAINS) $(HOST_ONLY_SRCS),$(wildcard $(1)/*.cpp)))
$(foreach l,$(LAYERS),$(eval $(call lib_of,$(l)): $(call layer_objs,$(l))))
$(call lib_of,station): $(BUILD)/obj/gen/station_page.o
# Everything, top down: what the tests, benchmarks and the laptop's suelo link.
ALL_LIBS    := $(call libs_from,app/laptop)
ROBOT_LIBS  := $(call libs_from,app)

# The linker's own check of the layers: each library whole, with only the
# layers below that it may use (and theirs). A call upwards is an undefined
# reference there, whether or not the program's link happens to pull the
# callee in for another caller.
LAYER_CHECKS := $(LAYERS:%=$(BUILD)/layers/%.ok)

# The tests' emulated kernel, camera and links (hal/fake) are theirs alone.
TEST_SUPPORT_SRCS := $(wildcard tests/support/*.cpp hal/fake/*.cpp)
TEST_SUPPORT_OBJS := $(TEST_SUPPORT_SRCS:%.cpp=$(BUILD)/obj/%.o)
TEST_SRCS := $(wildcard tests/test_*.cpp)
ifeq ($(VARIANT),armhf)
TEST_SRCS := $(filter-out tests/test_station.cpp tests/test_station_reader.cpp tests/test_calibrate_board.cpp,$(TEST_SRCS))
endif
TEST_BINS := $(TEST_SRCS:tests/%.cpp=$(BUILD)/tests/%)

BENCH_SRCS := $(wildcard bench/bench_*.cpp)
# bench_orb compares patch selection with OpenCV's ORB (thesis Table 6.1):
# host only, and the one program linked with OpenCV (the firmware and the
# tests never are).
ifeq ($(VARIANT),armhf)
BENCH_SRCS := $(filter-out bench/bench_orb.cpp,$(BENCH_SRCS))
endif
BENCH_BINS := $(BENCH_SRCS:bench/%.cpp=$(BUILD)/bench/%)
$(BUILD)/obj/bench/bench_orb.o: CPPFLAGS += -isystem /usr/include/opencv4
$(BUILD)/bench/bench_orb: BENCH_LIBS := -lopencv_features2d -lopencv_imgproc -lopencv_core

# The robot's suelo (app/main.cpp: no simulator, sweep, mosaic or benchmark
# code) on armhf, the one deployed; the laptop's (app/laptop/main.cpp: every
# command) on the host. The ARM tests run the laptop's commands under qemu
# from build/armhf/tests/suelo.
MAIN := $(BUILD)/suelo
ifeq ($(VARIANT),armhf)
TEST_MAIN := $(BUILD)/tests/suelo
else
TEST_MAIN := $(MAIN)
endif

# Host tools: the ARM instruction counter (make bench-arm-budget).
TOOL_BINS := $(if $(filter host,$(VARIANT)),$(BUILD)/tools/qemu_icount)

# The kernel test's static ARM helpers (tests/kernel/run.sh, make test-kernel):
# each kt_*.cpp a program, linked with the library and the other sources there.
KT_MAINS := $(wildcard tests/kernel/kt_*.cpp)
KT_SUPPORT_OBJS := $(patsubst %.cpp,$(BUILD)/obj/%.o,$(filter-out $(KT_MAINS),$(wildcard tests/kernel/*.cpp)))
KT_BINS := $(KT_MAINS:tests/kernel/%.cpp=$(BUILD)/kernel/%)

# Quiet by default; `make V=1` shows the full commands.
ifeq ($(V),1)
Q :=
msg = @true
else
Q := @
msg = @printf '  %-6s %s\n' $(1) $(2)
endif

.PHONY: all main tests benches tools test bench kernel-helpers layers
.SECONDARY:
all: main tests benches tools layers
main: $(MAIN)
layers: $(LAYER_CHECKS)
tests: $(TEST_BINS) $(TEST_MAIN)
benches: $(BENCH_BINS)
tools: $(TOOL_BINS)

# The VO hot loops: -O3 lets GCC vectorize the scalar reference kernels on
# x86 (psadbw); on ARM the NEON intrinsics are used either way.
ifneq ($(VARIANT),san)
$(BUILD)/obj/vo/%.o: OPT_VO := -O3
$(BUILD)/obj/mosaic/%.o: OPT_VO := -O3
endif
# On the host, SSE4 (x86-64-v2: any x86-64 CPU since 2009) lets it use 32-bit
# vector multiplies in the Lucas-Kanade rows: 25-40 % less VO time. The
# results are the same bit for bit (integer kernels, no FP contraction).
ifeq ($(VARIANT),host)
$(BUILD)/obj/vo/%.o: OPT_VO := -O3 -march=x86-64-v2
endif

$(BUILD)/obj/%.o: %.cpp
	@mkdir -p $(@D)
	$(call msg,CXX,$(VARIANT)/$<)
	$(Q)$(CXX) $(CPPFLAGS) $(CXXFLAGS) $(OPT_VO) -c $< -o $@

$(BUILD)/gen/station_page.cpp: station/page.html
	@mkdir -p $(@D)
	$(call msg,GEN,$@)
	$(Q){ printf 'extern const char kStationPage[];\nconst char kStationPage[] = R"SUELO_PAGE('; \
	      cat $<; printf ')SUELO_PAGE";\n'; } > $@

$(BUILD)/obj/gen/station_page.o: $(BUILD)/gen/station_page.cpp
	@mkdir -p $(@D)
	$(call msg,CXX,$(VARIANT)/gen/station_page.cpp)
	$(Q)$(CXX) $(CPPFLAGS) $(CXXFLAGS) -c $< -o $@

$(BUILD)/lib/%.a:
	@mkdir -p $(@D)
	$(call msg,AR,$@)
	$(Q)rm -f $@ && $(AR) rcs $@ $^

# The linker's layer check (LAYER_CHECKS): a program of nothing but the
# layer's whole library and what it may use, linked and thrown away.
$(foreach l,$(LAYERS),$(eval $(BUILD)/layers/$(l).ok: $(BUILD)/obj/toolchain/layer_stub.o $(call libs_from,$(l))))
$(BUILD)/layers/%.ok:
	@mkdir -p $(@D)
	$(call msg,LAYER,$*)
	$(Q)$(CXX) $(CXXFLAGS) $(LDFLAGS) $< -Wl,--whole-archive $(call lib_of,$*) -Wl,--no-whole-archive \
	    $(wordlist 2,999,$(call libs_from,$*)) $(LIBS) -o $(@:.ok=.exe) && rm -f $(@:.ok=.exe) && touch $@

$(BUILD)/obj/toolchain/layer_stub.o:
	@mkdir -p $(@D)
	$(Q)echo 'int main() { return 0; }' | $(CXX) $(CXXFLAGS) -x c++ -c - -o $@

ifeq ($(VARIANT),armhf)
$(MAIN): $(BUILD)/obj/app/main.o $(ROBOT_LIBS)
	$(call msg,LINK,$@)
	$(Q)$(CXX) $(CXXFLAGS) $(MAIN_LDFLAGS) $(LDFLAGS) $^ $(LIBS) -o $@
$(TEST_MAIN): $(BUILD)/obj/app/laptop/main.o $(ALL_LIBS)
	@mkdir -p $(@D)
	$(call msg,LINK,$@)
	$(Q)$(CXX) $(CXXFLAGS) $(MAIN_LDFLAGS) $(LDFLAGS) $^ $(LIBS) -o $@
else
$(MAIN): $(BUILD)/obj/app/laptop/main.o $(ALL_LIBS)
	$(call msg,LINK,$@)
	$(Q)$(CXX) $(CXXFLAGS) $(MAIN_LDFLAGS) $(LDFLAGS) $^ $(LIBS) -o $@
endif

$(BUILD)/tests/%: $(BUILD)/obj/tests/%.o $(TEST_SUPPORT_OBJS) $(ALL_LIBS)
	@mkdir -p $(@D)
	$(call msg,LINK,$@)
	$(Q)$(CXX) $(CXXFLAGS) $(LDFLAGS) $^ $(LIBS) -lcmocka -lutil -o $@

# Static on ARM like the firmware: the instruction counter maps the guest's
# addresses to the symbol table, which a loaded PIE would offset.
$(BUILD)/bench/%: $(BUILD)/obj/bench/%.o $(ALL_LIBS)
	@mkdir -p $(@D)
	$(call msg,LINK,$@)
	$(Q)$(CXX) $(CXXFLAGS) $(MAIN_LDFLAGS) $(LDFLAGS) $^ $(LIBS) $(BENCH_LIBS) -o $@

$(BUILD)/tools/qemu_icount: $(BUILD)/obj/bench/arm_budget/qemu_icount.o
	@mkdir -p $(@D)
	$(call msg,LINK,$@)
	$(Q)$(CXX) $(CXXFLAGS) $(LDFLAGS) $^ -o $@

kernel-helpers: $(KT_BINS)

$(BUILD)/kernel/%: $(BUILD)/obj/tests/kernel/%.o $(KT_SUPPORT_OBJS) $(ALL_LIBS)
	@mkdir -p $(@D)
	$(call msg,LINK,$@)
	$(Q)$(CXX) $(CXXFLAGS) $(MAIN_LDFLAGS) $(LDFLAGS) $^ $(LIBS) -o $@

# The test runner needs the main binary too (CLI tests run it).
test: $(TEST_BINS) $(TEST_MAIN) $(MAIN)
	@SUELO_CMD="$(RUN_WRAPPER) $(abspath $(TEST_MAIN))" SUELO_ARM_BIN="$(abspath build/armhf/suelo)" \
	    tests/run.sh "$(VARIANT)" "$(RUN_WRAPPER)" $(TEST_BINS)

bench: $(BENCH_BINS)
	@for b in $(BENCH_BINS); do $(RUN_WRAPPER) $$b || exit 1; done

-include $(shell find $(BUILD)/obj -name '*.d' 2>/dev/null)
