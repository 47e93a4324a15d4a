# libFuzzer targets for the parsers fed from outside (tests/fuzz/).
# Invoked by the top-level Makefile as
#   make -f mk/fuzz.mk all          build build/fuzz/fuzz_<name>
#   make -f mk/fuzz.mk fuzz         fuzz each for FUZZ_SECONDS, merge the corpus
#   make -f mk/fuzz.mk test         the short, deterministic run of `make test`
# Debian's clang-14 (libFuzzer is in libclang-rt-14-dev). The sources under
# test are built with coverage, ASan and UBSan; only the target binaries link
# libFuzzer's main. Each target lists the few sources it needs, so the fuzz
# build compiles a dozen files, not the whole library.
BUILD := build/fuzz
CXX   := clang++-14

SAN      := -fsanitize=address,undefined -fno-sanitize-recover=all
CPPFLAGS := -I. -isystem /usr/include/eigen3 -DSUELO_VARIANT=\"fuzz\"
# The project's warnings, less one clang has and GCC does not: config.cpp's
# unused kNoMin/kNoMax constants (GCC does not warn on unused constexpr).
CXXFLAGS := -std=c++17 -O1 -g -fno-omit-frame-pointer -ffp-contract=off $(SAN) \
            -fsanitize=fuzzer-no-link -Wall -Wextra -Werror -Wshadow -Wno-unused-const-variable \
            -MMD -MP
LDFLAGS  := $(SAN) -fsanitize=fuzzer

# name: sources besides tests/fuzz/fuzz_<name>.cpp, and libraries.
SRCS_mavlink         := protocol/mavlink.cpp
LIBS_mavlink         := -lnettle
SRCS_command_link    := protocol/mavlink.cpp firmware/link/command_link.cpp hal/fake/loopback_datagram.cpp
LIBS_command_link    := -lnettle
SRCS_config          := firmware/config/config.cpp hal/datagram.cpp
LIBS_config          := -linih
SRCS_dataset         := dataset/euroc_dataset.cpp
LIBS_dataset         :=
SRCS_mjpeg           := drivers/mjpeg_decoder.cpp
LIBS_mjpeg           := -lturbojpeg
SRCS_png             := drivers/png_decoder.cpp
LIBS_png             := -lpng16 -lz
SRCS_telemetry_reader := station/telemetry_reader.cpp protocol/mavlink.cpp
LIBS_telemetry_reader := -lnettle
SRCS_route           := firmware/robot/route_follower.cpp
LIBS_route           :=
SRCS_signing_key     := protocol/signing_key.cpp
LIBS_signing_key     :=
SRCS_tum             := dataset/tum_file.cpp
LIBS_tum             :=
SRCS_mosaic_file     := station/mosaic_file.cpp station/bounded_json.cpp
LIBS_mosaic_file     := -lpng16 -lz
SRCS_map_file        := map/map_file.cpp map/packed_floor.cpp
LIBS_map_file        := -lz
SRCS_page_message    := station/page_message.cpp station/drive_control.cpp station/bounded_json.cpp
LIBS_page_message    :=
SRCS_mosaic_chunk    := station/mosaic_file.cpp station/bounded_json.cpp
LIBS_mosaic_chunk    := -lpng16 -lz

# Every outside file is read through base/input_file and every output
# written through base/durable_file: each target links both.
BASE_SRCS := base/input_file.cpp base/durable_file.cpp

TARGETS := mavlink command_link config dataset mjpeg png telemetry_reader route signing_key tum \
           mosaic_file map_file page_message mosaic_chunk
BINS    := $(TARGETS:%=$(BUILD)/fuzz_%)

ifeq ($(V),1)
Q :=
msg = @true
else
Q := @
msg = @printf '  %-6s %s\n' $(1) $(2)
endif

# The seed corpora's generator (tests/fuzz/make_seeds.cpp): a plain program.
SEED_SRCS := tests/fuzz/make_seeds.cpp protocol/mavlink.cpp firmware/config/config.cpp hal/datagram.cpp \
             firmware/link/telemetry.cpp hal/fake/byte_pipe.cpp hal/fake/loopback_datagram.cpp \
             map/map_file.cpp map/packed_floor.cpp $(BASE_SRCS)
SEED_LIBS := -lturbojpeg -lpng16 -lz -linih -lnettle

.PHONY: all fuzz test seeds
.SECONDARY:
all: $(BINS)

$(BUILD)/obj/%.o: %.cpp
	@mkdir -p $(@D)
	$(call msg,CXX,fuzz/$<)
	$(Q)$(CXX) $(CPPFLAGS) $(CXXFLAGS) -c $< -o $@

# One link rule per target: its own object plus the sources it lists.
define fuzz_target
$(BUILD)/fuzz_$(1): $(BUILD)/obj/tests/fuzz/fuzz_$(1).o $(SRCS_$(1):%.cpp=$(BUILD)/obj/%.o) \
                    $(BASE_SRCS:%.cpp=$(BUILD)/obj/%.o)
	$$(call msg,LINK,$$@)
	$$(Q)$$(CXX) $$(CXXFLAGS) $$(LDFLAGS) $$^ $$(LIBS_$(1)) -o $$@
endef
$(foreach t,$(TARGETS),$(eval $(call fuzz_target,$(t))))

$(BUILD)/make_seeds: $(SEED_SRCS:%.cpp=$(BUILD)/obj/%.o)
	$(call msg,LINK,$@)
	$(Q)$(CXX) $(CXXFLAGS) $(SAN) $^ $(SEED_LIBS) -o $@

# Rewrites tests/fuzz/corpus/*/seed-* (by hand, when an encoder changes).
seeds: $(BUILD)/make_seeds
	@$(BUILD)/make_seeds tests/fuzz/corpus

FUZZ_SECONDS ?= 60
fuzz: $(BINS)
	@tests/fuzz/run.sh fuzz $(FUZZ_SECONDS) $(TARGETS)

test: $(BINS)
	@tests/fuzz/run.sh test 0 $(TARGETS)

-include $(shell find $(BUILD)/obj -name '*.d' 2>/dev/null)
