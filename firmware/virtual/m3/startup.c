/* Cortex-M3 (QEMU mps2-an385) start-up: vector table, .data copy, .bss clear, and the two
   library routines gcc may call in freestanding code. */
#include <stddef.h>
#include <stdint.h>

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
int main(void);
void uart0_rx_handler(void);
void uart0_tx_handler(void);
void uart1_rx_handler(void);
void timer0_handler(void);

void reset_handler(void)
{
    uint32_t *src = &_sidata, *dst = &_sdata;
    while (dst < &_edata)
        *dst++ = *src++;
    for (dst = &_sbss; dst < &_ebss;)
        *dst++ = 0;
    main();
    for (;;)
        ;
}

static void default_handler(void)
{
    for (;;)
        ;
}

__attribute__((section(".vectors"), used)) static void (*const vectors[16 + 32])(void) = {
    [0] = (void (*)(void))&_estack,
    [1] = reset_handler,
    [2 ... 15] = default_handler,
    [16 + 0] = uart0_rx_handler,  /* UART0 RX */
    [16 + 1] = uart0_tx_handler,  /* UART0 TX */
    [16 + 2] = uart1_rx_handler,  /* UART1 RX: the external plant */
    [19 ... 23] = default_handler,
    [16 + 8] = timer0_handler,    /* TIMER0 */
    [25 ... 47] = default_handler,
};

void *memcpy(void *d, const void *s, size_t n)
{
    uint8_t *dd = d;
    const uint8_t *ss = s;
    while (n--)
        *dd++ = *ss++;
    return d;
}

void *memset(void *d, int c, size_t n)
{
    uint8_t *dd = d;
    while (n--)
        *dd++ = (uint8_t)c;
    return d;
}
