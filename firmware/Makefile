# make -C firmware          host binary for software-in-the-loop (build/host/snake_ctrl)
#                           CTRL=DIR BUILD=DIR: another exported controller, built into another folder
# make -C firmware asan     the same with AddressSanitizer and UBSan (build/asan/snake_ctrl)
# make -C firmware mcu      Cortex-M4F image for QEMU mps2-an386 (build/mcu/snake_mcu.elf)
# make -C firmware mcu-test the parity vectors on the target, under qemu-system-arm
# make -C firmware mcu-pil  the processor-in-the-loop image: SLCAN on UART0 (build/mcu/snake_pil.elf;
#                           snake-sil --target mcu runs it)
# make -C firmware check    unit tests of the application core through a fake port, and of the SLCAN
#                           codec with a seeded random driver (ASan, UBSan)
# make -C firmware generate re-export generated/ from the shipped model and the DBC
# make -C firmware lint     cppcheck over the core, the ports, the tests and the generated C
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

ARM_CC ?= arm-none-eabi-gcc
ARM_SIZE ?= arm-none-eabi-size
QEMU ?= qemu-system-arm
MCU_FLAGS := -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard
MCU_CFLAGS := $(WARN) $(MCU_FLAGS) -O2 -ffunction-sections -fdata-sections -fno-tree-loop-distribute-patterns \
	-ffreestanding $(INC) -Iport/mcu -I$(BUILD)/mcu
MCU_LDFLAGS := $(MCU_FLAGS) -nostdlib -nostartfiles -Wl,--gc-sections -T port/mcu/mps2_an386.ld
MCU_SRC := $(CORE) port/mcu/startup.c port/mcu/main_mcu.c port/mcu/libc_min.c
QEMU_MACHINE := -M mps2-an386 -cpu cortex-m4 -display none -monitor none
QEMU_RUN := $(QEMU_MACHINE) -serial none -chardev stdio,id=sh0 -semihosting-config enable=on,target=native,chardev=sh0
# PIL: QEMU's virtual clock advances 2^ICOUNT_SHIFT ns an instruction; the image turns SysTick
# counts (25 MHz) back into instructions with the same shift. snake-sil adds the serial
# socket (-serial tcp:...) and the chardev sh0 the semihosting profile lines go to.
ICOUNT_SHIFT := 7
QEMU_PIL := $(QEMU_MACHINE) -icount shift=$(ICOUNT_SHIFT) -semihosting-config enable=on,target=native,chardev=sh0
PIL_SRC := $(CORE) port/mcu/startup.c port/mcu/main_pil.c port/mcu/libc_min.c port/mcu/uart_cmsdk.c port/mcu/slcan.c

.PHONY: all host asan check lint mcu mcu-test mcu-pil mcu-peer generate check-arm qemu-args qemu-pil-args mcu-cflags clean

all: host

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

check-arm:
	@command -v $(ARM_CC) >/dev/null || { echo "arm-none-eabi-gcc not found: apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi"; exit 1; }

mcu: check-arm $(BUILD)/mcu/snake_mcu.elf $(BUILD)/mcu/snake_measure.elf

$(BUILD)/mcu/vectors.h: $(CTRL)/controller_twin.py
	@mkdir -p $(@D)
	$(PYTHON) -m snakeneat.export.vectors $(CTRL)/controller_twin.py $@

$(BUILD)/mcu/snake_mcu.elf: $(MCU_SRC) port/mcu/mps2_an386.ld $(BUILD)/mcu/vectors.h
	@mkdir -p $(@D)
	$(ARM_CC) $(MCU_CFLAGS) $(MCU_LDFLAGS) -Wl,-Map,$(BUILD)/mcu/snake_mcu.map -o $@ $(MCU_SRC) -lgcc
	$(ARM_SIZE) -A $@ | head -6

# the same program without the parity loop: what snake-bench mcu counts instructions in
$(BUILD)/mcu/snake_measure.elf: $(MCU_SRC) port/mcu/mps2_an386.ld $(BUILD)/mcu/vectors.h
	$(ARM_CC) $(MCU_CFLAGS) -DSNAKE_MEASURE_ONLY $(MCU_LDFLAGS) -o $@ $(MCU_SRC) -lgcc

mcu-test: mcu
	@command -v $(QEMU) >/dev/null || { echo "qemu-system-arm not found: apt-get install qemu-system-arm"; exit 1; }
	timeout 120 $(QEMU) $(QEMU_RUN) -kernel $(BUILD)/mcu/snake_mcu.elf

# snake-bench mcu --peers: PEER=DIR holds peer_net.h (another tool's export of the same
# network), PEER_INC its headers; built with the same flags, linked with newlib's libm (a
# peer may call expf). Not a deliverable: a measurement.
PEER ?= $(BUILD)/peer
PEER_INC ?= $(PEER)
PEER_FLAGS ?= $(MCU_CFLAGS)
$(BUILD)/mcu/snake_peer.elf: port/mcu/main_peer.c $(PEER)/peer_net.h $(BUILD)/mcu/vectors.h $(CTRL)/controller.c
	@mkdir -p $(@D)
	$(ARM_CC) $(PEER_FLAGS) -I$(PEER) -isystem $(PEER_INC) $(MCU_LDFLAGS) -o $@ \
		port/mcu/main_peer.c $(CTRL)/controller.c port/mcu/startup.c port/mcu/libc_min.c -lm -lc -lgcc

mcu-peer: check-arm $(BUILD)/mcu/snake_peer.elf

mcu-pil: check-arm $(BUILD)/mcu/snake_pil.elf

$(BUILD)/mcu/snake_pil.elf: $(PIL_SRC) port/mcu/mps2_an386.ld port/mcu/slcan.h port/mcu/uart_cmsdk.h core/snake_app.h
	@mkdir -p $(@D)
	$(ARM_CC) $(MCU_CFLAGS) -DSNAKE_PIL_ICOUNT_SHIFT=$(ICOUNT_SHIFT) $(MCU_LDFLAGS) -Wl,-Map,$(BUILD)/mcu/snake_pil.map \
		-o $@ $(PIL_SRC) -lgcc
	$(ARM_SIZE) -A $@ | head -6

# the shipped model in the form the firmware carries (folded where every node is identity/sum,
# else table-driven): either computes what snake-train evaluated, bit for bit
generate:
	$(PYTHON) -m snakeneat.export.cli $(MODEL) --fold-when-affine -o generated/controller.c
	$(PYTHON) -m snakeneat.export.bus_codec generated

# the one definition of how the image runs under QEMU; snake-bench mcu reads it from here
qemu-args:
	@echo $(QEMU_RUN)

qemu-pil-args:
	@echo $(QEMU_PIL)

# the target's compiler flags, for tools that compile against them (snake-bench mcu --peers)
mcu-cflags:
	@echo $(MCU_CFLAGS)

clean:
	rm -rf $(BUILD)
