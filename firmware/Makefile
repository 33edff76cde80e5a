# make -C firmware          host binary for software-in-the-loop (build/host/snake_ctrl)
#                           CTRL=DIR BUILD=DIR: another exported controller, built into another folder
# make -C firmware asan     the same with AddressSanitizer and UBSan (build/asan/snake_ctrl)
# make -C firmware mcu      the target's image for QEMU (build/TARGET/snake_mcu.elf; TARGET=m4f, the
#                           default: Cortex-M4F on mps2-an386; m3, m0, rv32, rv32f: the table below)
# make -C firmware mcu-test the parity vectors on the target, under QEMU
# make -C firmware mcu-pil  the processor-in-the-loop image: SLCAN on the target's UART
#                           (build/TARGET/snake_pil.elf; snake-sil --target mcu --board TARGET runs it)
# make -C firmware check    unit tests of the application core through a fake port, and of the SLCAN
#                           codec with a seeded random driver (ASan, UBSan)
# make -C firmware generate re-export generated/ from the shipped model and the DBC
# make -C firmware lint     cppcheck over the core, the ports, the tests and the generated C
# make -C firmware help     this list, and the targets
CC ?= gcc
PYTHON ?= ../.venv/bin/python
MODEL ?= ../models/nav/best.pkl
WARN ?= -std=c99 -Wall -Wextra -Werror -pedantic -Wdouble-promotion -Wconversion -Wshadow -ffp-contract=off
# The twin's bits need a*b+c rounded after the product and after the sum; float contraction
# (GCC's gnu modes, -ffp-contract=fast) fuses them, into VFMA on the M4F. Refuse to build so.
ifneq ($(filter -ffp-contract=fast -ffp-contract=on -ffast-math,$(WARN)),)
$(error firmware: the flags turn float contraction on ($(filter -ffp-contract=fast -ffp-contract=on -ffast-math,$(WARN))): the controller would not compute the twin's bits)
endif
ifeq ($(filter -ffp-contract=off,$(WARN)),)
$(error firmware: the flags lack -ffp-contract=off: the controller would not compute the twin's bits where the compiler fuses a*b+c)
endif
# CTRL: the folder of the exported controller (controller.c, controller.h, controller_twin.py);
# BUILD: where images go. snake-bench mcu builds a folded export into its own BUILD.
CTRL ?= generated
BUILD ?= build
INC := -Icore -I$(CTRL) -Igenerated
CORE := core/snake_app.c $(CTRL)/controller.c generated/snake_bus.c
HOST_CFLAGS := $(WARN) -O2 $(INC)

# The targets, one row each: make -C firmware mcu TARGET=NAME (default m4f) builds NAME's parity
# image (snake_mcu.elf) and its measurement image (snake_measure.elf) into $(BUILD)/NAME; every
# target builds with WARN's -ffp-contract=off (checked above) and the same generated controller.
#   m4f   Cortex-M4F, hard float        QEMU mps2-an386
#   m3    Cortex-M3, soft float (libgcc) QEMU mps2-an385 (the AN386's memory map and CMSDK UART)
#   m0    Cortex-M0, soft float          QEMU microbit (nRF51822: 256 KB flash, 16 KB RAM)
#   rv32  RV32IMAC, soft float           QEMU sifive_e (SiFive E31)
#   rv32f RV32IMAFC, hard float (F)      QEMU virt
TARGETS := m4f m3 m0 rv32 rv32f
TARGET ?= m4f
m4f_PREFIX := arm-none-eabi-
m4f_ARCH := -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard
m4f_LD := port/mcu/mps2.ld
m4f_START := port/mcu/startup_cortex_m.c
m4f_QEMU := qemu-system-arm -M mps2-an386 -cpu cortex-m4
m3_PREFIX := arm-none-eabi-
m3_ARCH := -mcpu=cortex-m3 -mthumb -mfloat-abi=soft
m3_LD := port/mcu/mps2.ld
m3_START := port/mcu/startup_cortex_m.c
m3_QEMU := qemu-system-arm -M mps2-an385 -cpu cortex-m3
m0_PREFIX := arm-none-eabi-
m0_ARCH := -mcpu=cortex-m0 -mthumb -mfloat-abi=soft
m0_LD := port/mcu/microbit.ld
m0_START := port/mcu/startup_cortex_m.c
m0_QEMU := qemu-system-arm -M microbit
rv32_PREFIX := riscv64-unknown-elf-
rv32_ARCH := -march=rv32imac -mabi=ilp32 -mcmodel=medlow
rv32_HEADERS := --specs=picolibc.specs  # picolibc's headers (the codec includes math.h); nothing of it is linked
rv32_LD := port/mcu/sifive_e.ld
rv32_START := port/mcu/startup_rv32.c
rv32_QEMU := qemu-system-riscv32 -M sifive_e
rv32f_PREFIX := riscv64-unknown-elf-
rv32f_ARCH := -march=rv32imafc -mabi=ilp32f -mcmodel=medany
rv32f_HEADERS := --specs=picolibc.specs
rv32f_LD := port/mcu/riscv_virt.ld
rv32f_START := port/mcu/startup_rv32.c
rv32f_QEMU := qemu-system-riscv32 -M virt -bios none
ifeq ($(filter $(TARGET),$(TARGETS)),)
$(error firmware: TARGET=$(TARGET) is not one of $(TARGETS))
endif

T_CC := $($(TARGET)_PREFIX)gcc
T_SIZE := $($(TARGET)_PREFIX)size
T_ARCH := $($(TARGET)_ARCH)
T_QEMU := $($(TARGET)_QEMU)
T_BUILD := $(BUILD)/$(TARGET)
T_PACKAGES := $(if $(filter rv32 rv32f,$(TARGET)),gcc-riscv64-unknown-elf picolibc-riscv64-unknown-elf qemu-system-misc,gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm)
MCU_CFLAGS := $(WARN) $(T_ARCH) $($(TARGET)_HEADERS) -O2 -ffunction-sections -fdata-sections -fno-tree-loop-distribute-patterns \
	-ffreestanding $(INC) -Iport/mcu -I$(T_BUILD)
MCU_LDFLAGS := -nostdlib -nostartfiles -Wl,--gc-sections -T $($(TARGET)_LD)
MCU_SRC := $(CORE) $($(TARGET)_START) port/mcu/semihost.c port/mcu/main_mcu.c port/mcu/libc_min.c
QEMU_MACHINE := $(wordlist 2,99,$(T_QEMU)) -display none -monitor none
QEMU_RUN := $(QEMU_MACHINE) -serial none -chardev stdio,id=sh0 -semihosting-config enable=on,target=native,chardev=sh0
QEMU := $(firstword $(T_QEMU))
# PIL (m4f, m3: the MPS2's CMSDK UART and SysTick; m0: the nRF51's UART and TIMER0; rv32:
# the SiFive E's UART and mcycle; rv32f: virt's NS16550A and mcycle):
# QEMU's virtual clock advances 2^ICOUNT_SHIFT ns an instruction; the image turns its clock's
# counts back into instructions with the same shift (port/mcu/pil_clock.h, by architecture). snake-sil adds
# the serial socket (-serial tcp:...) and the chardev sh0 the semihosting profile lines go to.
PIL_TARGETS := m4f m3 m0 rv32 rv32f
m4f_PIL := port/mcu/uart_cmsdk.c
m3_PIL := $(m4f_PIL)
m0_PIL := port/mcu/uart_nrf51.c
rv32_PIL := port/mcu/uart_sifive.c
rv32f_PIL := port/mcu/uart_ns16550.c
ICOUNT_SHIFT := 7
QEMU_PIL := $(QEMU_MACHINE) -icount shift=$(ICOUNT_SHIFT) -semihosting-config enable=on,target=native,chardev=sh0
PIL_SRC := $(CORE) $($(TARGET)_START) port/mcu/semihost.c port/mcu/main_pil.c port/mcu/libc_min.c port/mcu/slcan.c $($(TARGET)_PIL)

.PHONY: all help host asan check lint mcu mcu-test mcu-pil mcu-peer generate check-toolchain qemu-args qemu-pil-args mcu-cflags mcu-tool clean

all: host

# the comment this file begins with, then the targets' table
help:
	@sed -n '/^[^#]/q; s/^# \{0,1\}//p' $(firstword $(MAKEFILE_LIST))
	@echo
	@sed -n '/^# The targets, one row each/,/^[^#]/{/^#/s/^# \{0,1\}//p}' $(firstword $(MAKEFILE_LIST))

host: $(BUILD)/host/snake_ctrl

$(BUILD)/host/snake_ctrl: $(CORE) port/host/main_host.c core/snake_app.h $(CTRL)/controller.h generated/snake_bus.h
	@mkdir -p $(@D)
	$(CC) $(HOST_CFLAGS) -o $@ $(CORE) port/host/main_host.c

asan: $(BUILD)/asan/snake_ctrl

$(BUILD)/asan/snake_ctrl: $(CORE) port/host/main_host.c core/snake_app.h
	@mkdir -p $(@D)
	$(CC) $(WARN) -O1 -g -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer $(INC) \
		-o $@ $(CORE) port/host/main_host.c

CPPCHECK ?= cppcheck
lint:
	$(CPPCHECK) --quiet --std=c99 --enable=warning,style,performance,portability --error-exitcode=1 --inline-suppr \
		--suppressions-list=cppcheck.suppress -Icore -I$(CTRL) -Igenerated -Iport/mcu -DSNAKE_PIL_ICOUNT_SHIFT=$(ICOUNT_SHIFT) \
		core $(CTRL) port tests

check: $(BUILD)/check/test_snake_app $(BUILD)/check/test_slcan
	$(BUILD)/check/test_snake_app
	$(BUILD)/check/test_slcan

$(BUILD)/check/test_snake_app: $(CORE) tests/test_snake_app.c tests/check.h core/snake_app.h $(CTRL)/controller.h generated/snake_bus.h
	@mkdir -p $(@D)
	$(CC) $(WARN) -O1 -g -fsanitize=address,undefined -fno-sanitize-recover=all $(INC) -o $@ $(CORE) tests/test_snake_app.c

# the SLCAN codec of the PIL image, on the host: unit tests and a seeded random driver
$(BUILD)/check/test_slcan: port/mcu/slcan.c port/mcu/slcan.h tests/test_slcan.c tests/check.h
	@mkdir -p $(@D)
	$(CC) $(WARN) -O1 -g -fsanitize=address,undefined -fno-sanitize-recover=all -Iport/mcu -o $@ port/mcu/slcan.c tests/test_slcan.c

check-toolchain:
	@command -v $(T_CC) >/dev/null || { echo "$(T_CC) not found: apt-get install $(T_PACKAGES)"; exit 1; }

mcu: check-toolchain $(T_BUILD)/snake_mcu.elf $(T_BUILD)/snake_measure.elf

$(T_BUILD)/vectors.h: $(CTRL)/controller_twin.py
	@mkdir -p $(@D)
	$(PYTHON) -m snakeneat.export.vectors $(CTRL)/controller_twin.py $@

$(T_BUILD)/snake_mcu.elf: $(MCU_SRC) port/mcu/semihost.h $($(TARGET)_LD) $(T_BUILD)/vectors.h
	@mkdir -p $(@D)
	$(T_CC) $(MCU_CFLAGS) $(MCU_LDFLAGS) -Wl,-Map,$(T_BUILD)/snake_mcu.map -o $@ $(MCU_SRC) -lgcc
	$(T_SIZE) -A $@ | head -6

# the same program without the parity loop: what snake-bench mcu counts instructions in
$(T_BUILD)/snake_measure.elf: $(MCU_SRC) $($(TARGET)_LD) $(T_BUILD)/vectors.h
	$(T_CC) $(MCU_CFLAGS) -DSNAKE_MEASURE_ONLY $(MCU_LDFLAGS) -o $@ $(MCU_SRC) -lgcc

mcu-test: mcu
	@command -v $(QEMU) >/dev/null || { echo "$(QEMU) not found: apt-get install $(T_PACKAGES)"; exit 1; }
	timeout 120 $(QEMU) $(QEMU_RUN) -kernel $(T_BUILD)/snake_mcu.elf

# snake-bench mcu --peers: PEER=DIR holds peer_net.h (another tool's export of the same
# network), PEER_INC its headers; built with the same flags, linked with newlib's libm (a
# peer may call expf). Not a deliverable: a measurement. The M4F only.
PEER ?= $(BUILD)/peer
PEER_INC ?= $(PEER)
PEER_FLAGS ?= $(MCU_CFLAGS)
$(T_BUILD)/snake_peer.elf: port/mcu/main_peer.c $(PEER)/peer_net.h $(T_BUILD)/vectors.h $(CTRL)/controller.c
	@mkdir -p $(@D)
	$(T_CC) $(PEER_FLAGS) -I$(PEER) -isystem $(PEER_INC) $(MCU_LDFLAGS) -o $@ \
		port/mcu/main_peer.c $(CTRL)/controller.c port/mcu/startup_cortex_m.c port/mcu/semihost.c port/mcu/libc_min.c \
		-lm -lc -lgcc

mcu-peer: check-toolchain $(T_BUILD)/snake_peer.elf

mcu-pil: check-toolchain $(T_BUILD)/snake_pil.elf

$(T_BUILD)/snake_pil.elf: $(PIL_SRC) $($(TARGET)_LD) port/mcu/slcan.h port/mcu/uart.h port/mcu/pil_clock.h port/mcu/pil_clock_*.h core/snake_app.h
	@test -n "$(filter $(TARGET),$(PIL_TARGETS))" || { echo "mcu-pil: TARGET=$(TARGET) has no PIL port (a UART and a clock: $(PIL_TARGETS))"; exit 1; }
	@mkdir -p $(@D)
	$(T_CC) $(MCU_CFLAGS) -DSNAKE_PIL_ICOUNT_SHIFT=$(ICOUNT_SHIFT) $(MCU_LDFLAGS) -Wl,-Map,$(T_BUILD)/snake_pil.map \
		-o $@ $(PIL_SRC) -lgcc
	$(T_SIZE) -A $@ | head -6

# the shipped model in the form the firmware carries (folded where every node is identity/sum,
# else table-driven): either computes what snake-train evaluated, bit for bit
generate:
	$(PYTHON) -m snakeneat.export.cli $(MODEL) --fold-when-affine -o generated/controller.c
	$(PYTHON) -m snakeneat.export.bus_codec generated

# the one definition of how TARGET's image runs under QEMU; snake-bench mcu and snake-sil read it
# from here: the emulator, then its arguments
qemu-args:
	@echo $(QEMU) $(QEMU_RUN)

qemu-pil-args:
	@echo $(QEMU) $(QEMU_PIL)

# the target's binutils prefix (nm, size), for snake-bench mcu
mcu-tool:
	@echo $($(TARGET)_PREFIX)

# the target's compiler flags, for tools that compile against them (snake-bench mcu --peers)
mcu-cflags:
	@echo $(MCU_CFLAGS)

clean:
	rm -rf $(BUILD)
