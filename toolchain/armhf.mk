# Cross settings for the robot: ASUS Tinker Board (RK3288, Cortex-A17, NEON),
# Debian armhf. Included by mk/build.mk when VARIANT=armhf.
CROSS        := arm-linux-gnueabihf-
CXX          := $(CROSS)g++
CC           := $(CROSS)gcc
AR           := $(CROSS)ar
ARCH_FLAGS   := -mcpu=cortex-a17 -mfpu=neon-vfpv4 -mfloat-abi=hard
PKG_LIBDIR   := /usr/lib/arm-linux-gnueabihf
# The firmware ships as one static binary; test binaries link dynamically
# against the armhf multiarch libraries and run under qemu-user.
MAIN_LDFLAGS := -static
QEMU         := qemu-arm-static -L /usr/arm-linux-gnueabihf
RUN_WRAPPER  := $(QEMU)
