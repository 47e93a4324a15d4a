# suelo - visual-inertial odometry firmware for small ground robots.
#
#   make            host build: build/host/suelo (every command: replay, sim, tools)
#   make arm        the robot's binary: build/armhf/suelo (static, ARMv7-A NEON;
#                   the robot's commands, no simulator, sweep or mosaic)
#   make test       every test: host, ASan+UBSan, ARM under qemu-arm-static, and a
#                   short, seeded run of each libFuzzer target (tests/fuzz/)
#   make check-layers   fails on an #include that points up (README, Layout)
#   make test-kernel    the Linux backends against the robot's own kernel (Debian's
#                   armmp 6.1) and real drivers under qemu-system-arm (~2 min)
#   make test-host | test-san | test-arm | test-fuzz | test-kernel    one part alone
#                   (test-fuzz: a short, fixed run of each libFuzzer target)
#   make fuzz       each fuzz target for FUZZ_SECONDS (60), then the committed corpus
#                   (tests/fuzz/corpus/) minimized again; FUZZ_TARGETS="config dataset" for some
#   make demo       the simulated robot drives the thesis's rectangle circuit:
#                   metrics against the truth, trajectories and a plot in build/demo/
#   make bench      benchmarks (numbers, never pass/fail)
#   make bench-arm-budget   ARM instructions per frame and per stage, counted
#                   under qemu-arm-static: the robot's budget (a few minutes)
#   make probe      the attacks found by probing from outside, replayed (a minute)
#   make envelope   the odometry on the simulator's floor zoo: one row per
#                   condition, and the fastest speed that holds (minutes)
#   make format     clang-format the tree;  make clean
#
# Each target first runs toolchain/setup.sh, which installs whatever a fresh
# Debian bookworm machine lacks (and does nothing when all is there).
SHELL := /bin/bash
BUILD_MK = --no-print-directory -f mk/build.mk
SOURCES = $(shell git ls-files --cached --others --exclude-standard '*.cpp' '*.h' 2>/dev/null || find base vo fusion protocol hal drivers dataset firmware station app tests bench -name '*.cpp' -o -name '*.h')

.PHONY: demo deploy all host arm arm-main check-layers test test-host test-san test-arm test-fuzz test-kernel fuzz bench bench-arm \
        bench-arm-budget envelope probe setup setup-host format format-check clean
.DEFAULT_GOAL := host

all: host arm

setup:
	@bash toolchain/setup.sh

# The host build's packages alone: `make demo` waits for no cross compiler,
# browser, clang or OpenCV (`make test` installs those).
setup-host:
	@bash toolchain/setup.sh host

host: setup
	@$(MAKE) $(BUILD_MK) VARIANT=host all

arm: setup
	@$(MAKE) $(BUILD_MK) VARIANT=armhf all

# The README's first command: set up, build, and run `suelo sim` on the
# rectangle circuit (20 x 12 cm). DEMO_ROUTE=square etc. for another.
DEMO_ROUTE ?= rect
demo: setup-host
	@$(MAKE) $(BUILD_MK) VARIANT=host main
	@mkdir -p build/demo
	@./build/host/suelo sim --route $(DEMO_ROUTE) \
	    --trajectory build/demo/$(DEMO_ROUTE).tum --truth build/demo/$(DEMO_ROUTE)-truth.tum \
	    --plot build/demo/$(DEMO_ROUTE).svg

# Installs onto a mounted SD card's root file system (see README).
deploy: setup
	@[ -n "$(SDROOT)" ] || { echo "make deploy: set SDROOT=/path/to/the/mounted/rootfs" >&2; exit 2; }
	@$(MAKE) $(BUILD_MK) VARIANT=armhf main
	@$(MAKE) $(BUILD_MK) VARIANT=host main
	@bash toolchain/deploy.sh "$(SDROOT)" build/armhf/suelo build/host/suelo

# The probe and the kernel test last, on the binaries the runs before built
# (a second make building build/host or build/armhf beside them would race
# on their objects).
test: check-layers test-host test-san test-arm test-fuzz
	@bash tests/probe/run.sh
	@$(MAKE) $(BUILD_MK) VARIANT=armhf kernel-helpers
	@bash tests/kernel/run.sh build/host/suelo build/armhf/kernel
	@echo "make test: layers, host, sanitizer, ARM, fuzz, probe and kernel runs all passed"

check-layers:
	@bash toolchain/check_layers.sh

# The deploy test installs the robot's binary: it is built first, once, as
# a prerequisite of its own (with make -j the test runs go in parallel, and
# two makes building build/armhf at once race on its objects and archive).
arm-main: setup
	@$(MAKE) $(BUILD_MK) VARIANT=armhf main

test-host: setup arm-main
	@$(MAKE) $(BUILD_MK) VARIANT=host test

test-san: setup arm-main
	@$(MAKE) $(BUILD_MK) VARIANT=san test

test-arm: setup arm-main
	@$(MAKE) $(BUILD_MK) VARIANT=armhf test

# One boot of Debian's armhf kernel with the firmware and its helpers
# (tests/kernel/run.sh; README: The kernel in the loop).
test-kernel: setup arm-main
	@$(MAKE) $(BUILD_MK) VARIANT=host main
	@$(MAKE) $(BUILD_MK) VARIANT=armhf kernel-helpers
	@bash tests/kernel/run.sh build/host/suelo build/armhf/kernel

FUZZ_MK = --no-print-directory -f mk/fuzz.mk
test-fuzz: setup
	@$(MAKE) $(FUZZ_MK) test

FUZZ_SECONDS ?= 60
fuzz: setup
	@$(MAKE) $(FUZZ_MK) fuzz FUZZ_SECONDS=$(FUZZ_SECONDS) $(if $(FUZZ_TARGETS),TARGETS="$(FUZZ_TARGETS)")

bench: setup
	@$(MAKE) $(BUILD_MK) VARIANT=host bench

bench-arm: setup
	@$(MAKE) $(BUILD_MK) VARIANT=armhf bench

# BUDGET_CONFIG=FILE counts the replay with that configuration; BUDGET_MAP=1
# with the floor map.
BUDGET_FRAMES ?= 24
bench-arm-budget: setup
	@$(MAKE) $(BUILD_MK) VARIANT=host main tools
	@$(MAKE) $(BUILD_MK) VARIANT=armhf main benches
	@BUDGET_MAP=$(BUDGET_MAP) bash bench/arm_budget/run.sh $(BUDGET_FRAMES) $(BUDGET_CONFIG)

# The attacks found by probing from outside (issue 24), replayed against the
# built binaries: fails if any comes back (tests/probe/run.sh; loopback only).
probe: setup-host
	@$(MAKE) $(BUILD_MK) VARIANT=host main
	@bash tests/probe/run.sh

# The odometry's envelope on the simulator's floor zoo (bench/envelope/run.sh).
ENVELOPE_ROUTE ?= square
envelope: setup-host
	@$(MAKE) $(BUILD_MK) VARIANT=host main
	@bash bench/envelope/run.sh $(ENVELOPE_ROUTE)

format:
	clang-format -i $(SOURCES)

format-check:
	clang-format --dry-run --Werror $(SOURCES)

clean:
	rm -rf build
