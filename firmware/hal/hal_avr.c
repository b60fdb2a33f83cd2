/* AVR HAL for the ATmega2560 at 16 MHz (runs under simavr).
 *
 * Servos: Timer1 fast PWM (mode 14, TOP = ICR1 = 39999, prescaler 8: 0.5 us per
 * count, 20 ms period) on OC1A/OC1B/OC1C (PB5..PB7) and Timer3 OC3A (PE3); the tick is
 * Timer1's overflow flag (once per PWM period). ADC: AVcc reference, prescaler 128.
 * UART0: 115200 baud with U2X (UBRR0 = 16, -0.8 %).
 */
#include "hal.h"

#include <avr/io.h>

#ifndef F_CPU
#define F_CPU 16000000UL
#endif

#define PWM_TOP ((uint16_t)(F_CPU / 8UL / 50UL - 1UL))   /* 39999 */

void hal_init(void)
{
    DDRB |= (uint8_t)((1u << PB5) | (1u << PB6) | (1u << PB7));
    DDRE |= (uint8_t)(1u << PE3);
    ICR1 = PWM_TOP;
    TCCR1A = (uint8_t)((1u << COM1A1) | (1u << COM1B1) | (1u << COM1C1) | (1u << WGM11));
    TCCR1B = (uint8_t)((1u << WGM13) | (1u << WGM12) | (1u << CS11));
    ICR3 = PWM_TOP;
    TCCR3A = (uint8_t)((1u << COM3A1) | (1u << WGM31));
    TCCR3B = (uint8_t)((1u << WGM33) | (1u << WGM32) | (1u << CS31));
    ADMUX = (uint8_t)(1u << REFS0);
    ADCSRA = (uint8_t)((1u << ADEN) | (1u << ADPS2) | (1u << ADPS1) | (1u << ADPS0));
    UCSR0A = (uint8_t)(1u << U2X0);
    UBRR0 = (uint16_t)((F_CPU / (8UL * HAL_UART_BAUD)) - 1UL);
    UCSR0B = (uint8_t)((1u << TXEN0) | (1u << RXEN0));
    UCSR0C = (uint8_t)((1u << UCSZ01) | (1u << UCSZ00));
}

void hal_servo_write_us(uint8_t channel, uint16_t pulse_us)
{
    uint16_t counts = (uint16_t)(pulse_us * 2u);   /* 0.5 us per count */
    switch (channel) {
    case 0: OCR1A = counts; break;
    case 1: OCR1B = counts; break;
    case 2: OCR1C = counts; break;
    case 3: OCR3A = counts; break;
    default: break;
    }
}

uint16_t hal_adc_read(uint8_t channel)
{
    ADMUX = (uint8_t)((1u << REFS0) | (channel & 0x07u));
    ADCSRA |= (uint8_t)(1u << ADSC);
    while (ADCSRA & (1u << ADSC)) {
    }
    return ADC;
}

size_t hal_uart_write(const uint8_t *data, size_t n)
{
    size_t k;
    for (k = 0; k < n; ++k) {
        while (!(UCSR0A & (1u << UDRE0))) {
        }
        UDR0 = data[k];
    }
    return n;
}

size_t hal_uart_read(uint8_t *data, size_t max)
{
    size_t k = 0;
    while (k < max && (UCSR0A & (1u << RXC0)))
        data[k++] = UDR0;
    return k;
}

void hal_tick_wait(void)
{
    while (!(TIFR1 & (1u << TOV1))) {
    }
    TIFR1 = (uint8_t)(1u << TOV1);   /* write 1 to clear */
}
