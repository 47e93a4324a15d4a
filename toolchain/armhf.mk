# Cross settings for the robot: ASUS Tinker Board (RK3288, Cortex-A17, NEON),
# Debian armhf. Included by mk/build.mk when VARIANT=armhf.
CROSS        := arm-linux-gnueabihf-
CXX          := $(CROSS)g++
CC           := $(CROSS)gcc
AR           := $(CROSS)ar
ARCH_FLAGS   := -mcpu=cortex-a17 -mfpu=neon-vfpv4 -mfloat-abi=hard
# Everything is built with this one compiler: the GCC 7.1 ABI note is noise.
ARCH_FLAGS   += -Wno-psabi
# 64-bit file offsets on the 32-bit target: recordings grow past 2 GiB, and
# readdir() on a 64-bit-hash file system (ext4 seen through qemu-user, NFS)
# fails with EOVERFLOW without it. (time_t stays 32-bit: bookworm's armhf
# libraries are built that way.)
ARCH_FLAGS   += -D_FILE_OFFSET_BITS=64
PKG_LIBDIR   := /usr/lib/arm-linux-gnueabihf
# The firmware ships as one static binary; test binaries link dynamically
# against the armhf multiarch libraries (libcmocka has no static archive) and
# run under qemu-user. The loader prefix is / (the multiarch libc6:armhf), not
# /usr/arm-linux-gnueabihf: that prefix pairs the cross package's ld.so
# (glibc 2.36-8) with the multiarch libc (2.36-9+deb12uN) pulled in by
# libstdc++, and any program that starts a thread then crashes.
MAIN_LDFLAGS := -static
QEMU         := qemu-arm-static -L /
RUN_WRAPPER  := $(QEMU)
