# The virtual RedBot. `make host` / `make m3` build into $(OUT) (default build/); cpg.hardware.virtual
# runs these with OUT set to a cache directory holding the generated virtual_config.h.
# CORE_SRC: the on-chip CPG sources (default no_core.c: START in CPG mode is refused; with controllers
# cpg.hardware.virtual passes core_link.c and one object per parameter set, built by `make slot`);
# CORE_CFLAGS its -I flags (core_slots.h). `make slot SLOT_TARGET=host|m3 SLOT_OBJ=... SLOT_SRC=...
# SLOT_CFLAGS=...`: one parameter set (core_slot.c and an exported core, symbols renamed) as one object.
OUT ?= build
CONFIG_DIR ?= $(OUT)
CORE_SRC ?= no_core.c
CORE_CFLAGS ?=
LINK_SRC = ../link/link.c ../link/cobs.c ../link/crc16.c
COMMON_SRC = $(LINK_SRC) servo_model.c
WARN = -Wall -Wextra -Werror -std=c11 -ffp-contract=off
M3_CC ?= arm-none-eabi-gcc
M3_FLAGS = -mcpu=cortex-m3 -mthumb -O2 -ffreestanding -fno-builtin -nostdlib

SLOT_TARGET ?= host
.PHONY: host m3 slot
host: $(OUT)/virtual_redbot
m3: $(OUT)/virtual_redbot_m3.elf

$(OUT)/virtual_redbot: host_main.c $(COMMON_SRC) $(CORE_SRC) $(CONFIG_DIR)/virtual_config.h ../link/*.h servo_model.h
	mkdir -p $(OUT)
	$(CC) $(WARN) -O2 -D_GNU_SOURCE -I$(CONFIG_DIR) $(CORE_CFLAGS) -o $@ host_main.c $(COMMON_SRC) $(CORE_SRC)

$(OUT)/virtual_redbot_m3.elf: m3/main.c m3/startup.c m3/link.ld $(COMMON_SRC) $(CORE_SRC) $(CONFIG_DIR)/virtual_config.h ../link/*.h servo_model.h
	mkdir -p $(OUT)
	$(M3_CC) $(WARN) $(M3_FLAGS) -I$(CONFIG_DIR) $(CORE_CFLAGS) -T m3/link.ld -o $@ m3/main.c m3/startup.c $(COMMON_SRC) $(CORE_SRC) -lgcc

slot:
ifeq ($(SLOT_TARGET),m3)
	$(M3_CC) $(WARN) $(M3_FLAGS) $(SLOT_CFLAGS) -r -o $(SLOT_OBJ) $(SLOT_SRC)
else
	$(CC) $(WARN) -O2 $(SLOT_CFLAGS) -r -nostdlib -o $(SLOT_OBJ) $(SLOT_SRC)
endif
