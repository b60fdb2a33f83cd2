/* The virtual RedBot on a Cortex-M3 under QEMU (mps2-an385): CMSDK UART0 (interrupt-driven
   receive into a ring buffer), timer0 every 20 ms at 25 MHz, wfi between events. Run with
   -icount shift=5,align=on,sleep=on so that 2^5 ns per instruction (31.25 MIPS, a dsPIC's budget)
   keeps the emulation in real time. */
#include <stdint.h>
#include "../../link/link.h"
#include "../servo_model.h"

#define REG(addr) (*(volatile uint32_t *)(addr))
#define UART0 0x40004000u
#define UART_DATA REG(UART0 + 0x00)
#define UART_STATE REG(UART0 + 0x04)
#define UART_CTRL REG(UART0 + 0x08)
#define UART_INTCLEAR REG(UART0 + 0x0C)
#define UART_BAUDDIV REG(UART0 + 0x10)
#define TIMER0 0x40000000u
#define TIMER_CTRL REG(TIMER0 + 0x00)
#define TIMER_VALUE REG(TIMER0 + 0x04)
#define TIMER_RELOAD REG(TIMER0 + 0x08)
#define TIMER_INTCLEAR REG(TIMER0 + 0x0C)
#define NVIC_ISER0 REG(0xE000E100u)
#define CLOCK_HZ 25000000u
#define TICK_COUNTS (CLOCK_HZ / 1000000u * LINK_TICK_US)

static volatile uint8_t rx_ring[256];
static volatile uint8_t rx_head, rx_tail;
static volatile uint32_t ticks_due;
static volatile uint8_t tx_ring[1024];
static volatile uint16_t tx_head, tx_tail;
#define TX_MASK 1023u

void uart0_rx_handler(void)
{
    UART_INTCLEAR = 2;  /* clear first: QEMU delivers the next byte synchronously on the DATA read */
    while (UART_STATE & 2) {
        uint8_t b = (uint8_t)UART_DATA;
        uint8_t next = (uint8_t)(rx_head + 1);
        if (next != rx_tail) {  /* a full ring drops the byte; the CRC catches the frame */
            rx_ring[rx_head] = b;
            rx_head = next;
        }
    }
}

void timer0_handler(void)
{
    TIMER_INTCLEAR = 1;
    ticks_due++;
}

/* Transmit from a ring buffer, one byte per TX interrupt: polling the UART's MMIO under icount
   would burn emulated time and let the emulation fall behind real time. */
static void tx_next(void)
{
    if (tx_tail != tx_head && !(UART_STATE & 1)) {
        UART_DATA = tx_ring[tx_tail];
        tx_tail = (uint16_t)((tx_tail + 1) & TX_MASK);
    }
}

void uart0_tx_handler(void)
{
    UART_INTCLEAR = 1;
    tx_next();
}

size_t hal_uart_write(const uint8_t *data, size_t n)
{
    size_t i;
    __asm volatile("cpsid i");
    for (i = 0; i < n; i++) {
        uint16_t next = (uint16_t)((tx_head + 1) & TX_MASK);
        if (next == tx_tail)
            break;  /* a full ring drops the rest: the host sees a damaged frame and a seq gap */
        tx_ring[tx_head] = data[i];
        tx_head = next;
    }
    tx_next();
    __asm volatile("cpsie i");
    return i;
}

void hal_servo_write_us(uint8_t joint, uint16_t pulse_us) { servo_model_set_pulse(joint, pulse_us); }
uint16_t hal_adc_read(uint8_t joint) { return servo_model_adc(joint); }

int main(void)
{
    UART_BAUDDIV = 217;  /* 115200 baud at 25 MHz */
    UART_CTRL = 1 | 2 | 4 | 8;  /* TX, RX, TX and RX interrupts */
    TIMER_RELOAD = TICK_COUNTS - 1;
    TIMER_VALUE = TICK_COUNTS - 1;
    TIMER_CTRL = 1 | 8;
    NVIC_ISER0 = (1u << 0) | (1u << 1) | (1u << 8);
    servo_model_init();
    link_init("virtual-qemu-m3");
    for (;;) {
        __asm volatile("cpsid i");
        uint32_t due = ticks_due;
        ticks_due = 0;
        uint8_t has_rx = rx_head != rx_tail;
        if (!due && !has_rx)
            __asm volatile("wfi");  /* an interrupt wakes the core even with PRIMASK set */
        __asm volatile("cpsie i");
        while (rx_head != rx_tail) {
            link_rx_byte(rx_ring[rx_tail]);
            rx_tail = (uint8_t)(rx_tail + 1);
        }
        if (due) {
            uint32_t late_us = (TICK_COUNTS - 1 - TIMER_VALUE) / (CLOCK_HZ / 1000000u);
            servo_model_advance_us(due * LINK_TICK_US);
            link_tick((uint16_t)late_us, (uint16_t)(due - 1));
        }
    }
}
