/* dsPIC30F4011 special function registers used by hal_dspic30f4011.c.
 *
 * Under Microchip XC16 the device header provides them. Anywhere else (host tests)
 * they are plain variables, defined by the test program, so that the HAL's register
 * arithmetic can be checked against the datasheet's formulas; DSPIC_WAIT_HOOK() runs
 * inside every wait loop so a test can play the hardware's part (set a flag).
 */
#ifndef DSPIC30F4011_REGS_H
#define DSPIC30F4011_REGS_H

#if defined(__XC16__)
#include <xc.h>
#define DSPIC_WAIT_HOOK() ((void)0)
#else
#include <stdint.h>
#define DSPIC_REGISTERS(X) \
    X(T2CON) X(TMR2) X(PR2) X(IFS0) \
    X(OC1CON) X(OC1R) X(OC1RS) X(OC2CON) X(OC2R) X(OC2RS) \
    X(OC3CON) X(OC3R) X(OC3RS) X(OC4CON) X(OC4R) X(OC4RS) \
    X(U1MODE) X(U1STA) X(U1BRG) X(U1TXREG) X(U1RXREG) \
    X(ADCON1) X(ADCON2) X(ADCON3) X(ADCHS) X(ADPCFG) X(ADCSSL) X(ADCBUF0) \
    X(TRISB) X(TRISD) X(TRISF) X(PORTB) X(PORTF)
#define DSPIC_DECLARE(name) extern volatile uint16_t name;
DSPIC_REGISTERS(DSPIC_DECLARE)
#undef DSPIC_DECLARE
void dspic_wait_hook(void);
#define DSPIC_WAIT_HOOK() dspic_wait_hook()
#endif

#endif
