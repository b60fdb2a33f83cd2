/* dsPIC30F4011 HAL (the thesis' chip), register level; pins as in the thesis' table03.
 *
 * Clock: 7.3728 MHz crystal, PLL x16: FCY = 29.4912 MIPS (exact 115200 baud).
 * Servos: OC1..OC4 in PWM mode on Timer2 (prescaler 1:64, PR2 = FCY/64/50 - 1 = 9215,
 * a 20 ms period); OCxRS = pulse_us * FCY / 64 / 1e6. The tick is Timer2's interrupt
 * flag (T2IF, IFS0<6>), i.e. the PWM period itself. Sensors: AN2..AN5, 10-bit ADC,
 * manual sampling, auto-convert (SSRC = 111, SAMC = 31 TAD), TAD = (ADCS+1) TCY / 2
 * = 169.5 ns >= the datasheet's 154 ns. UART1: 115200 8N1, U1BRG = FCY/(16*115200) - 1 = 15.
 * Switches (table03): left foot pin 27 (RF5), right foot pin 28 (RF4), left shin pin 10 (RB8), right
 * shin pin 9 (RB7), digital inputs (ADPCFG keeps RB7/RB8 digital), read closed = low: a switch to ground
 * with a pull-up (an assumption: the thesis names the pins, not the wiring).
 * Built only by XC16 (docs/firmware.md); on the host its arithmetic is tested against
 * dspic30f4011_regs.h's variables. Channels: servo c -> OC(c+1), sensor c -> AN(c+2).
 */
#include "hal.h"
#include "dspic30f4011_regs.h"

#ifndef DSPIC_FCY_HZ
#define DSPIC_FCY_HZ 29491200UL
#endif
#define T2_PRESCALE 64UL
#define T2_COUNTS_PER_TICK (DSPIC_FCY_HZ / T2_PRESCALE / (1000000UL / HAL_TICK_US))
#define ADC_ADCS 9u      /* TAD = (9 + 1) / 2 TCY */
#define ADC_SAMC 31u
#define T2IF_BIT 0x0040u

/* Register values from the datasheet's formulas (exposed for tests). */
uint16_t dspic_pr2_value(void) { return (uint16_t)(T2_COUNTS_PER_TICK - 1UL); }
uint16_t dspic_ocrs_value(uint16_t pulse_us)
{
    return (uint16_t)(((uint32_t)pulse_us * (DSPIC_FCY_HZ / T2_PRESCALE) + 500000UL) / 1000000UL);
}
uint16_t dspic_u1brg_value(uint32_t baud) { return (uint16_t)((DSPIC_FCY_HZ + 8UL * baud) / (16UL * baud) - 1UL); }

void hal_init(void)
{
    T2CON = 0;
    TMR2 = 0;
    PR2 = dspic_pr2_value();
    OC1CON = 0; OC2CON = 0; OC3CON = 0; OC4CON = 0;
    OC1R = OC1RS = dspic_ocrs_value(1500u);
    OC2R = OC2RS = dspic_ocrs_value(1500u);
    OC3R = OC3RS = dspic_ocrs_value(1500u);
    OC4R = OC4RS = dspic_ocrs_value(1500u);
    OC1CON = 0x0006u; OC2CON = 0x0006u; OC3CON = 0x0006u; OC4CON = 0x0006u;  /* OCM = 110: PWM, Timer2 */
    IFS0 &= (uint16_t)~T2IF_BIT;
    T2CON = 0x8020u;                     /* TON, TCKPS = 10 (1:64) */
    ADPCFG = (uint16_t)~0x003Cu;         /* AN2..AN5 analog, the rest digital */
    ADCON1 = 0;
    ADCHS = 2u;
    ADCSSL = 0;
    ADCON3 = (uint16_t)((ADC_SAMC << 8) | ADC_ADCS);
    ADCON2 = 0;                          /* AVdd/AVss, one buffer, MUX A */
    ADCON1 = 0x80E0u;                    /* ADON, integer format, SSRC = 111 (auto-convert) */
    U1BRG = dspic_u1brg_value(HAL_UART_BAUD);
    U1MODE = 0x8000u;                    /* UARTEN, 8N1 */
    U1STA = 0x0400u;                     /* UTXEN */
    TRISF |= 0x0030u;                    /* RF4, RF5: the foot switches, inputs */
    TRISB |= 0x0180u;                    /* RB7, RB8: the shin switches, inputs */
}

uint8_t hal_switches_read(void)
{
    uint16_t f = PORTF, b = PORTB;
    return (uint8_t)((!(f & 0x0020u) ? 1u : 0u) | (!(f & 0x0010u) ? 2u : 0u) |   /* feet: RF5 left, RF4 right */
                     (!(b & 0x0100u) ? 4u : 0u) | (!(b & 0x0080u) ? 8u : 0u));   /* shins: RB8 left, RB7 right */
}

void hal_servo_write_us(uint8_t channel, uint16_t pulse_us)
{
    uint16_t rs = dspic_ocrs_value(pulse_us);
    switch (channel) {
    case 0: OC1RS = rs; break;
    case 1: OC2RS = rs; break;
    case 2: OC3RS = rs; break;
    case 3: OC4RS = rs; break;
    default: break;
    }
}

uint16_t hal_adc_read(uint8_t channel)
{
    ADCHS = (uint16_t)((channel + 2u) & 0x0Fu);   /* CH0SA = AN(c+2) */
    ADCON1 &= (uint16_t)~0x0001u;                 /* clear DONE */
    ADCON1 |= 0x0002u;                            /* SAMP: sample, then auto-convert */
    while (!(ADCON1 & 0x0001u))
        DSPIC_WAIT_HOOK();
    return (uint16_t)(ADCBUF0 & 0x03FFu);
}

size_t hal_uart_write(const uint8_t *data, size_t n)
{
    size_t k;
    for (k = 0; k < n; ++k) {
        while (U1STA & 0x0200u)                   /* UTXBF: transmit buffer full */
            DSPIC_WAIT_HOOK();
        U1TXREG = data[k];
    }
    return n;
}

size_t hal_uart_read(uint8_t *data, size_t max)
{
    size_t k = 0;
    while (k < max && (U1STA & 0x0001u))          /* URXDA */
        data[k++] = (uint8_t)U1RXREG;
    return k;
}

void hal_tick_wait(void)
{
    while (!(IFS0 & T2IF_BIT))
        DSPIC_WAIT_HOOK();
    IFS0 &= (uint16_t)~T2IF_BIT;
}
