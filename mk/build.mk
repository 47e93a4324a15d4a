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

# Library: everything but main, the tests and their fakes (README, Layout:
# the folders and the direction of their includes).
LIB_DIRS := base vo fusion map mosaic protocol hal hal/linux hal/emu hal/sim drivers dataset \
            firmware/config firmware/runtime firmware/pipeline firmware/mapping firmware/link firmware/robot app
LIB_SRCS := $(filter-out app/main.cpp,$(foreach d,$(LIB_DIRS),$(wildcard $(d)/*.cpp)))
LIB_OBJS := $(LIB_SRCS:%.cpp=$(BUILD)/obj/%.o)
LIB      := $(BUILD)/libsuelo.a

# The station (suelo station) is a laptop tool: host builds only, with
# libwebsockets and the page embedded from station/page.html.
ifneq ($(VARIANT),armhf)
LIB_OBJS += $(patsubst %.cpp,$(BUILD)/obj/%.o,$(wildcard station/*.cpp)) $(BUILD)/obj/gen/station_page.o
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
LIB_SRCS := $(filter-out app/board_calibration.cpp,$(LIB_SRCS))
LIB_OBJS := $(LIB_SRCS:%.cpp=$(BUILD)/obj/%.o)
endif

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

MAIN := $(BUILD)/suelo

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

.PHONY: all main tests benches tools test bench kernel-helpers
.SECONDARY:
all: main tests benches tools
main: $(MAIN)
tests: $(TEST_BINS)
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

$(LIB): $(LIB_OBJS)
	@mkdir -p $(@D)
	$(call msg,AR,$@)
	$(Q)rm -f $@ && $(AR) rcs $@ $^

$(MAIN): $(BUILD)/obj/app/main.o $(LIB)
	$(call msg,LINK,$@)
	$(Q)$(CXX) $(CXXFLAGS) $(MAIN_LDFLAGS) $(LDFLAGS) $^ $(LIBS) -o $@

$(BUILD)/tests/%: $(BUILD)/obj/tests/%.o $(TEST_SUPPORT_OBJS) $(LIB)
	@mkdir -p $(@D)
	$(call msg,LINK,$@)
	$(Q)$(CXX) $(CXXFLAGS) $(LDFLAGS) $^ $(LIBS) -lcmocka -lutil -o $@

# Static on ARM like the firmware: the instruction counter maps the guest's
# addresses to the symbol table, which a loaded PIE would offset.
$(BUILD)/bench/%: $(BUILD)/obj/bench/%.o $(LIB)
	@mkdir -p $(@D)
	$(call msg,LINK,$@)
	$(Q)$(CXX) $(CXXFLAGS) $(MAIN_LDFLAGS) $(LDFLAGS) $^ $(LIBS) $(BENCH_LIBS) -o $@

$(BUILD)/tools/qemu_icount: $(BUILD)/obj/bench/arm_budget/qemu_icount.o
	@mkdir -p $(@D)
	$(call msg,LINK,$@)
	$(Q)$(CXX) $(CXXFLAGS) $(LDFLAGS) $^ -o $@

kernel-helpers: $(KT_BINS)

$(BUILD)/kernel/%: $(BUILD)/obj/tests/kernel/%.o $(KT_SUPPORT_OBJS) $(LIB)
	@mkdir -p $(@D)
	$(call msg,LINK,$@)
	$(Q)$(CXX) $(CXXFLAGS) $(MAIN_LDFLAGS) $(LDFLAGS) $^ $(LIBS) -o $@

# The test runner needs the main binary too (CLI tests run it).
test: $(TEST_BINS) $(MAIN)
	@SUELO_CMD="$(RUN_WRAPPER) $(abspath $(MAIN))" SUELO_ARM_BIN="$(abspath build/armhf/suelo)" \
	    tests/run.sh "$(VARIANT)" "$(RUN_WRAPPER)" $(TEST_BINS)

bench: $(BENCH_BINS)
	@for b in $(BENCH_BINS); do $(RUN_WRAPPER) $$b || exit 1; done

-include $(shell find $(BUILD)/obj -name '*.d' 2>/dev/null)
