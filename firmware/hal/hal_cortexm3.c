/* Cortex-M3 HAL for QEMU's mps2-an385 board (CMSDK peripherals).
 *
 * UART0 (0x40004000) at 115200 baud from the 25 MHz peripheral clock; the tick is
 * APB timer1 (0x40001000) reloading every 20 ms; the board has no servo PWM or ADC,
 * so pulses are kept in an array and the ADC reads mid-scale (documented in
 * docs/firmware.md). Timer0 is left free for instruction counting (bench_main.c).
 */
#include "hal.h"

#define PCLK_HZ 25000000u
#define REG(addr) (*(volatile uint32_t *)(addr))
#define UART0_DATA REG(0x40004000u)
#define UART0_STATE REG(0x40004004u)
#define UART0_CTRL REG(0x40004008u)
#define UART0_INTCLEAR REG(0x4000400Cu)
#define UART0_BAUDDIV REG(0x40004010u)
#define TIMER1_CTRL REG(0x40001000u)
#define TIMER1_VALUE REG(0x40001004u)
#define TIMER1_RELOAD REG(0x40001008u)
#define TIMER1_INTCLEAR REG(0x4000100Cu)
#define TIMER1_INTSTATUS REG(0x4000100Cu)

#define SERVO_CHANNELS 8
volatile uint16_t hal_m3_pulse_us[SERVO_CHANNELS];

void hal_init(void)
{
    UART0_BAUDDIV = PCLK_HZ / HAL_UART_BAUD;   /* 217 */
    UART0_CTRL = 0x3u;                          /* TX and RX enable */
    TIMER1_RELOAD = PCLK_HZ / 1000000u * HAL_TICK_US - 1u;
    TIMER1_VALUE = PCLK_HZ / 1000000u * HAL_TICK_US - 1u;
    TIMER1_CTRL = 0x1u | 0x8u;                  /* enable, interrupt flag (polled) */
}

void hal_servo_write_us(uint8_t channel, uint16_t pulse_us)
{
    if (channel < SERVO_CHANNELS)
        hal_m3_pulse_us[channel] = pulse_us;
}

uint16_t hal_adc_read(uint8_t channel)
{
    (void)channel;
    return 512u;
}

size_t hal_uart_write(const uint8_t *data, size_t n)
{
    size_t k;
    for (k = 0; k < n; ++k) {
        while (UART0_STATE & 0x1u) {
        }
        UART0_DATA = data[k];
    }
    return n;
}

size_t hal_uart_read(uint8_t *data, size_t max)
{
    size_t k = 0;
    while (k < max && (UART0_STATE & 0x2u)) {
        UART0_INTCLEAR = 0x2u;   /* clear before reading DATA (QEMU delivers the next byte on the read) */
        data[k++] = (uint8_t)UART0_DATA;
    }
    return k;
}

void hal_tick_wait(void)
{
    while (!(TIMER1_INTSTATUS & 0x1u)) {
    }
    TIMER1_INTCLEAR = 0x1u;
}
