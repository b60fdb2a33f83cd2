/* The virtual RedBot, host build: the link firmware and the servo model on a pseudo-terminal.
   Prints "port /dev/pts/N" on stdout, then ticks every 20 ms (clock_nanosleep, TIMER_ABSTIME).
   SIGUSR1 resets the firmware (the servos keep their position, as after a brown-out);
   SIGTERM/SIGINT end the process. Option --announce-version N (tests) overrides the version.
   Option --plant-fds R W: an external plant (cpg.hardware.physics_plant) is the robot's body and
   its clock: each line "S a0 a1 a2 a3 switches" read from fd R is the start of a tick (the ADC
   counts and switch bits the firmware reads in it); after the tick the firmware answers
   "P p0 p1 p2 p3 state" (the pulse widths, us, and link_state(): 0 idle, 1 table, 2 CPG) on fd W; the plant
   steps no physics before the first running tick (docs/hardware.md, "The physics plant"). The servo model
   is not used then. */

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "../link/link.h"
#include "servo_model.h"

static int master_fd = -1;
static volatile sig_atomic_t reset_requested, quit_requested;
static unsigned long tx_dropped;

size_t hal_uart_write(const uint8_t *data, size_t n)
{
    size_t total = n;
    while (n > 0) {
        ssize_t w = write(master_fd, data, n);
        if (w < 0) {
            if (errno == EINTR)
                continue;
            tx_dropped += n;  /* nobody reading: the bytes are lost, as on a real wire */
            return total - n;
        }
        data += w;
        n -= (size_t)w;
    }
    return total;
}

static int plant_in = -1, plant_out = -1;  /* the external plant's pipes (--plant-fds), -1: the servo model */
static uint16_t plant_adc[4], plant_pulse[4];
static uint8_t plant_switches;

void hal_servo_write_us(uint8_t joint, uint16_t pulse_us)
{
    if (plant_in >= 0)
        plant_pulse[joint & 3] = pulse_us;
    else
        servo_model_set_pulse(joint, pulse_us);
}
uint16_t hal_adc_read(uint8_t joint) { return plant_in >= 0 ? plant_adc[joint & 3] : servo_model_adc(joint); }
uint8_t hal_switches_read(void) { return plant_switches; }

/* Reads what the plant sent; returns 1 when a whole "S ..." line (a tick) has arrived, -1 when the plant is gone. */
static int plant_poll(void)
{
    static char line[128];
    static size_t len;
    char c;
    for (;;) {
        ssize_t r = read(plant_in, &c, 1);
        if (r == 0)
            return -1;
        if (r < 0)
            return errno == EAGAIN || errno == EINTR ? 0 : -1;
        if (c != '\n') {
            if (len + 1 < sizeof line)
                line[len++] = c;
            continue;
        }
        line[len] = 0;
        len = 0;
        unsigned a[4], sw;
        if (sscanf(line, "S %u %u %u %u %u", &a[0], &a[1], &a[2], &a[3], &sw) == 5) {
            for (int j = 0; j < 4; j++)
                plant_adc[j] = (uint16_t)(a[j] > 1023 ? 1023 : a[j]);
            plant_switches = (uint8_t)sw;
            return 1;
        }
    }
}

static void plant_send_pulses(void)
{
    char out[64];
    int n = snprintf(out, sizeof out, "P %u %u %u %u %u\n", plant_pulse[0], plant_pulse[1], plant_pulse[2], plant_pulse[3],
                     (unsigned)link_state());
    if (write(plant_out, out, (size_t)n) < 0)
        quit_requested = 1;
}

/* The plant is the clock: serve the UART until its next tick line, then tick and answer with the pulses. */
static void run_with_plant(void)
{
    while (!quit_requested) {
        struct pollfd p[2] = {{master_fd, POLLIN, 0}, {plant_in, POLLIN, 0}};
        if (poll(p, 2, 100) <= 0)
            continue;
        if (p[0].revents & POLLIN) {
            uint8_t buf[256];
            ssize_t n = read(master_fd, buf, sizeof buf);
            for (ssize_t i = 0; i < n; i++)
                link_rx_byte(buf[i]);
        }
        if (p[1].revents & (POLLIN | POLLHUP)) {
            int got = plant_poll();
            if (got < 0)
                return;
            if (got == 1) {
                if (reset_requested) {
                    reset_requested = 0;
                    link_init("virtual-host");
                }
                link_tick(0, 0);
                plant_send_pulses();
            }
        }
    }
}

static void on_signal(int sig)
{
    if (sig == SIGUSR1)
        reset_requested = 1;
    else
        quit_requested = 1;
}

static int64_t ns_of(const struct timespec *t) { return (int64_t)t->tv_sec * 1000000000 + t->tv_nsec; }
static struct timespec ts_of(int64_t ns) { struct timespec t = {ns / 1000000000, ns % 1000000000}; return t; }

int main(int argc, char **argv)
{
    for (int i = 1; i + 1 < argc; i++)
        if (strcmp(argv[i], "--announce-version") == 0)  /* speak that version only, as another firmware would */
            link_announced_version = link_min_version = (uint16_t)atoi(argv[++i]);
        else if (strcmp(argv[i], "--plant-fds") == 0 && i + 2 < argc) {
            plant_in = atoi(argv[++i]);
            plant_out = atoi(argv[++i]);
            fcntl(plant_in, F_SETFL, fcntl(plant_in, F_GETFL) | O_NONBLOCK);
        }
    master_fd = posix_openpt(O_RDWR | O_NOCTTY);
    if (master_fd < 0 || grantpt(master_fd) || unlockpt(master_fd)) {
        perror("virtual redbot: pseudo-terminal");
        return 1;
    }
    const char *slave_name = ptsname(master_fd);
    int slave_fd = open(slave_name, O_RDWR | O_NOCTTY);  /* kept open: a late client gets no EIO */
    struct termios tio;
    if (slave_fd < 0 || tcgetattr(slave_fd, &tio)) {
        perror("virtual redbot: slave side");
        return 1;
    }
    cfmakeraw(&tio);
    tcsetattr(slave_fd, TCSANOW, &tio);
    fcntl(master_fd, F_SETFL, fcntl(master_fd, F_GETFL) | O_NONBLOCK);
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGUSR1, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGINT, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);
    prctl(PR_SET_PDEATHSIG, SIGTERM);  /* a host killed outright takes its virtual robot with it */

    servo_model_init();
    link_init("virtual-host");
    printf("port %s\n", slave_name);
    fflush(stdout);
    if (plant_in >= 0) {
        run_with_plant();
        close(slave_fd);
        close(master_fd);
        return 0;
    }

    const int64_t period = (int64_t)LINK_TICK_US * 1000;
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    int64_t deadline = ns_of(&now) + period, last_tick = ns_of(&now);
    while (!quit_requested) {
        for (;;) {  /* serve bytes until the tick is due */
            clock_gettime(CLOCK_MONOTONIC, &now);
            int64_t left = deadline - ns_of(&now);
            if (left <= 0 || quit_requested)
                break;
            struct pollfd p = {master_fd, POLLIN, 0};
            int ms = (int)((left + 999999) / 1000000);
            if (poll(&p, 1, ms) > 0 && (p.revents & POLLIN)) {
                uint8_t buf[256];
                ssize_t n = read(master_fd, buf, sizeof buf);
                for (ssize_t i = 0; i < n; i++)
                    link_rx_byte(buf[i]);
            } else if (ms > 1) {
                struct timespec d = ts_of(deadline);
                clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &d, NULL);
            }
        }
        if (reset_requested) {
            reset_requested = 0;
            link_init("virtual-host");
        }
        clock_gettime(CLOCK_MONOTONIC, &now);
        int64_t late = ns_of(&now) - deadline;
        uint16_t skipped = late >= period ? (uint16_t)(late / period) : 0;
        deadline += period * (1 + skipped);
        servo_model_advance_us((uint32_t)((ns_of(&now) - last_tick) / 1000));
        last_tick = ns_of(&now);
        link_tick((uint16_t)((late % period) / 1000), skipped);
    }
    close(slave_fd);
    close(master_fd);
    return 0;
}
