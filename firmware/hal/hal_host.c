/* Host HAL: a process on Linux/macOS stands in for the robot (tests, virtual robot).
 *
 * Servo pulses and ADC readings live in arrays a virtual robot reads and writes;
 * the UART is a pair of file descriptors (default: none; hal_host_uart_fds() sets e.g.
 * a pseudo-terminal); the tick waits on CLOCK_MONOTONIC when real time is asked for.
 */
#define _POSIX_C_SOURCE 200809L
#include "hal.h"
#include "hal_host.h"

#include <poll.h>
#include <time.h>
#include <unistd.h>

uint16_t hal_host_pulse_us[HAL_HOST_CHANNELS];
uint16_t hal_host_adc[HAL_HOST_CHANNELS];
uint32_t hal_host_ticks;

static int uart_in = -1, uart_out = -1, realtime;
static struct timespec next_tick;

void hal_host_uart_fds(int in_fd, int out_fd) { uart_in = in_fd; uart_out = out_fd; }

void hal_host_realtime(int on)
{
    realtime = on;
    clock_gettime(CLOCK_MONOTONIC, &next_tick);
}

void hal_init(void)
{
    uint8_t c;
    for (c = 0; c < HAL_HOST_CHANNELS; ++c) {
        hal_host_pulse_us[c] = 1500;
        hal_host_adc[c] = 512;
    }
    hal_host_ticks = 0;
    clock_gettime(CLOCK_MONOTONIC, &next_tick);
}

void hal_servo_write_us(uint8_t channel, uint16_t pulse_us)
{
    if (channel < HAL_HOST_CHANNELS)
        hal_host_pulse_us[channel] = pulse_us;
}

uint16_t hal_adc_read(uint8_t channel) { return channel < HAL_HOST_CHANNELS ? hal_host_adc[channel] : 0; }

size_t hal_uart_write(const uint8_t *data, size_t n)
{
    ssize_t w;
    if (uart_out < 0)
        return n;  /* no port: bytes go nowhere, as on a robot with nothing attached */
    w = write(uart_out, data, n);
    return w < 0 ? 0 : (size_t)w;
}

size_t hal_uart_read(uint8_t *data, size_t max)
{
    struct pollfd p;
    ssize_t r;
    if (uart_in < 0 || max == 0)
        return 0;
    p.fd = uart_in;
    p.events = POLLIN;
    if (poll(&p, 1, 0) <= 0 || !(p.revents & POLLIN))
        return 0;
    r = read(uart_in, data, max);
    return r < 0 ? 0 : (size_t)r;
}

void hal_tick_wait(void)
{
    ++hal_host_ticks;
    if (!realtime)
        return;
    next_tick.tv_nsec += (long)HAL_TICK_US * 1000L;
    while (next_tick.tv_nsec >= 1000000000L) {
        next_tick.tv_nsec -= 1000000000L;
        ++next_tick.tv_sec;
    }
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next_tick, NULL) != 0) {
    }
}
