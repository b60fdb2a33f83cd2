/* The robot firmware's main loop on any target of firmware/hal (hal.h): the serial link with
   table playback and the on-chip CPG (firmware/virtual/core_link.c over firmware/core).
   Build it with the target's HAL, the exported core (cpg firmware export) and core_link.c; for
   the dsPIC30F4011 with XC16 (not available here: docs/hardware.md, "A real robot"). */
#include "hal.h"
#include "link.h"

#ifndef ROBOT_NAME
#define ROBOT_NAME "redbot"
#endif

int main(void)
{
    hal_init();
    link_init(ROBOT_NAME);
    for (;;) {
        uint8_t rx[64];
        size_t n;
        while ((n = hal_uart_read(rx, sizeof rx)) > 0)  /* the HAL buffers bytes between ticks */
            for (size_t i = 0; i < n; i++)
                link_rx_byte(rx[i]);
        hal_tick_wait();
        link_tick(0, 0);
    }
}
