/* The virtual RedBot on a Cortex-M3 under QEMU (mps2-an385): CMSDK UART0 (interrupt-driven
   receive into a ring buffer), timer0 every 20 ms at 25 MHz, wfi between events. Run with
   -icount shift=5,align=on,sleep=on so that 2^5 ns per instruction (31.25 MIPS, a dsPIC's budget)
   keeps the emulation in real time.
   External plant (cpg.hardware.physics_plant, `--plant physics`): UART1 carries the lines of
   host_main.c's --plant-fds; the first "S ..." line there turns the timer off and the plant becomes
   the clock (a tick per line, the pulses and link_state() answered on UART1). Without a plant UART1 stays silent
   and the servo model and timer0 run as before: one firmware image for both plants. */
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
#define UART1 0x40005000u
#define UART1_DATA REG(UART1 + 0x00)
#define UART1_STATE REG(UART1 + 0x04)
#define UART1_CTRL REG(UART1 + 0x08)
#define UART1_INTCLEAR REG(UART1 + 0x0C)
#define UART1_BAUDDIV REG(UART1 + 0x10)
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

static volatile uint8_t plant_ring[256];
static volatile uint8_t plant_head, plant_tail;
static uint8_t plant_mode, plant_switches;
static uint16_t plant_adc[4], plant_pulse[4];

void uart1_rx_handler(void)
{
    UART1_INTCLEAR = 2;
    while (UART1_STATE & 2) {
        uint8_t b = (uint8_t)UART1_DATA;
        uint8_t next = (uint8_t)(plant_head + 1);
        if (next != plant_tail) {
            plant_ring[plant_head] = b;
            plant_head = next;
        }
    }
}

static void plant_put(const char *s, uint8_t n)
{
    for (uint8_t i = 0; i < n; i++) {
        while (UART1_STATE & 1)
            ;
        UART1_DATA = (uint8_t)s[i];
    }
}

static void plant_send_pulses(void)
{
    char out[32];
    uint8_t n = 0;
    out[n++] = 'P';
    for (int j = 0; j < 4; j++) {
        char digits[6];
        uint8_t k = 0;
        uint16_t v = plant_pulse[j];
        do {
            digits[k++] = (char)('0' + v % 10);
            v /= 10;
        } while (v);
        out[n++] = ' ';
        while (k)
            out[n++] = digits[--k];
    }
    out[n++] = ' ';
    out[n++] = (char)('0' + link_state());  /* 0 idle, 1 table, 2 CPG */
    out[n++] = '\n';
    plant_put(out, n);
}

/* Consumes the plant's bytes; 1 when a whole "S a0 a1 a2 a3 switches" line has been read. */
static int plant_line(void)
{
    static uint32_t field[6];
    static uint8_t nfield, in_number, is_s;
    while (plant_tail != plant_head) {
        char c = (char)plant_ring[plant_tail];
        plant_tail = (uint8_t)(plant_tail + 1);
        if (c == 'S') {
            is_s = 1;
            nfield = 0;
            in_number = 0;
        } else if (c >= '0' && c <= '9') {
            if (!in_number && nfield < 6)
                field[nfield++] = 0;
            in_number = 1;
            if (nfield)
                field[nfield - 1] = field[nfield - 1] * 10u + (uint32_t)(c - '0');
        } else if (c == '\n') {
            int ok = is_s && nfield == 5;
            is_s = 0;
            in_number = 0;
            if (ok) {
                for (int j = 0; j < 4; j++)
                    plant_adc[j] = (uint16_t)(field[j] > 1023u ? 1023u : field[j]);
                plant_switches = (uint8_t)field[4];
                return 1;
            }
        } else {
            in_number = 0;
        }
    }
    return 0;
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

void hal_servo_write_us(uint8_t joint, uint16_t pulse_us)
{
    plant_pulse[joint & 3] = pulse_us;
    servo_model_set_pulse(joint, pulse_us);
}
uint16_t hal_adc_read(uint8_t joint) { return plant_mode ? plant_adc[joint & 3] : servo_model_adc(joint); }
uint8_t hal_switches_read(void) { return plant_switches; }

int main(void)
{
    UART_BAUDDIV = 217;  /* 115200 baud at 25 MHz */
    UART_CTRL = 1 | 2 | 4 | 8;  /* TX, RX, TX and RX interrupts */
    TIMER_RELOAD = TICK_COUNTS - 1;
    TIMER_VALUE = TICK_COUNTS - 1;
    TIMER_CTRL = 1 | 8;
    UART1_BAUDDIV = 217;
    UART1_CTRL = 1 | 2 | 8;  /* TX, RX, RX interrupt */
    NVIC_ISER0 = (1u << 0) | (1u << 1) | (1u << 2) | (1u << 8);
    servo_model_init();
    link_init("virtual-qemu-m3");
    for (;;) {
        __asm volatile("cpsid i");
        uint32_t due = ticks_due;
        ticks_due = 0;
        uint8_t has_rx = rx_head != rx_tail || plant_head != plant_tail;
        if (!due && !has_rx)
            __asm volatile("wfi");  /* an interrupt wakes the core even with PRIMASK set */
        __asm volatile("cpsie i");
        while (rx_head != rx_tail) {
            link_rx_byte(rx_ring[rx_tail]);
            rx_tail = (uint8_t)(rx_tail + 1);
        }
        if (plant_tail != plant_head && plant_line()) {
            if (!plant_mode) {
                plant_mode = 1;
                TIMER_CTRL = 0;  /* the plant is the clock from now on */
            }
            link_tick(0, 0);
            plant_send_pulses();
            continue;
        }
        if (due && !plant_mode) {
            uint32_t late_us = (TICK_COUNTS - 1 - TIMER_VALUE) / (CLOCK_HZ / 1000000u);
            servo_model_advance_us(due * LINK_TICK_US);
            link_tick((uint16_t)late_us, (uint16_t)(due - 1));
        }
    }
}
