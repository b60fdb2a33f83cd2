# The virtual RedBot. `make host` / `make m3` build into $(OUT) (default build/); cpg.hardware.virtual
# runs these with OUT set to a cache directory holding the generated virtual_config.h.
# CORE_SRC: the on-chip CPG sources (default no_core.c: START in CPG mode is refused; with a controller
# cpg.hardware.virtual passes the exported core, its cpg_params.c and core_link.c); CORE_CFLAGS its -I flags.
OUT ?= build
CONFIG_DIR ?= $(OUT)
CORE_SRC ?= no_core.c
CORE_CFLAGS ?=
LINK_SRC = ../link/link.c ../link/cobs.c ../link/crc16.c
COMMON_SRC = $(LINK_SRC) servo_model.c
WARN = -Wall -Wextra -Werror -std=c11 -ffp-contract=off
M3_CC ?= arm-none-eabi-gcc
M3_FLAGS = -mcpu=cortex-m3 -mthumb -O2 -ffreestanding -fno-builtin -nostdlib

.PHONY: host m3
host: $(OUT)/virtual_redbot
m3: $(OUT)/virtual_redbot_m3.elf

$(OUT)/virtual_redbot: host_main.c $(COMMON_SRC) $(CORE_SRC) $(CONFIG_DIR)/virtual_config.h ../link/*.h servo_model.h
	mkdir -p $(OUT)
	$(CC) $(WARN) -O2 -D_GNU_SOURCE -I$(CONFIG_DIR) $(CORE_CFLAGS) -o $@ host_main.c $(COMMON_SRC) $(CORE_SRC)

$(OUT)/virtual_redbot_m3.elf: m3/main.c m3/startup.c m3/link.ld $(COMMON_SRC) $(CORE_SRC) $(CONFIG_DIR)/virtual_config.h ../link/*.h servo_model.h
	mkdir -p $(OUT)
	$(M3_CC) $(WARN) $(M3_FLAGS) -I$(CONFIG_DIR) $(CORE_CFLAGS) -T m3/link.ld -o $@ m3/main.c m3/startup.c $(COMMON_SRC) $(CORE_SRC) -lgcc
