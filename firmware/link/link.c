/* Robot side of the serial link (protocol version 3, versions 1 and 2 still spoken: docs/protocol.md). No heap, no float. */
#include "link.h"
#include "cobs.h"
#include "crc16.h"

#define RX_MAX COBS_MAX_ENCODED(LINK_MAX_BODY + 4)
#define TX_MAX (COBS_MAX_ENCODED(LINK_MAX_BODY + 4) + 1)

uint16_t link_announced_version = LINK_PROTOCOL_VERSION;
uint16_t link_min_version = LINK_PROTOCOL_MIN_VERSION;

__attribute__((weak)) uint8_t hal_switches_read(void) { return 0; }

static struct {
    const char *name;
    uint8_t state, reason, host_ok, switches;
    uint16_t version;  /* the version agreed in HELLO (0 before: v1 SAMPLEs) */
    uint32_t tick, run_tick;
    uint16_t overruns, late_us;
    uint8_t tx_seq;
    uint8_t last_type, last_seq, have_last;
    uint8_t stream_on, decimation;
    uint16_t watchdog_ticks, silent_ticks;
    uint16_t table_rows, table_fill;
    int16_t table[LINK_TABLE_ROWS][LINK_JOINTS];
    int32_t cal_gain[LINK_JOINTS], cal_offset[LINK_JOINTS];
    int16_t home[LINK_JOINTS], neutral[LINK_JOINTS];
    int16_t cmd[LINK_JOINTS];
    uint16_t pulse[LINK_JOINTS], adc[LINK_JOINTS];
    uint64_t spikes;
    int32_t drive_q16;  /* SET_DRIVE: the controller's drive input */
} r;

static uint8_t rx_buf[RX_MAX];
static size_t rx_len;
static uint8_t rx_overflow;

static void put16(uint8_t *p, uint16_t v) { p[0] = (uint8_t)v; p[1] = (uint8_t)(v >> 8); }
static void put32(uint8_t *p, uint32_t v) { put16(p, (uint16_t)v); put16(p + 2, (uint16_t)(v >> 16)); }
static uint16_t get16(const uint8_t *p) { return (uint16_t)(p[0] | (p[1] << 8)); }
static uint32_t get32(const uint8_t *p) { return (uint32_t)get16(p) | ((uint32_t)get16(p + 2) << 16); }

static void send(uint8_t type, const uint8_t *body, size_t n)
{
    uint8_t raw[LINK_MAX_BODY + 4], out[TX_MAX];
    raw[0] = type;
    raw[1] = r.tx_seq++;
    for (size_t i = 0; i < n; i++)
        raw[2 + i] = body[i];
    put16(raw + 2 + n, crc16_ccitt(raw, 2 + n, 0xFFFF));
    size_t len = cobs_encode(raw, n + 4, out);
    out[len++] = 0;
    hal_uart_write(out, len);
}

static void send_error(uint8_t code, uint8_t type, uint8_t seq, uint16_t detail)
{
    uint8_t b[5] = {code, type, seq, 0, 0};
    put16(b + 3, detail);
    send(MSG_ERROR, b, sizeof b);
}

static void send_ack(uint8_t type, uint8_t seq)
{
    uint8_t b[12] = {type, seq, r.state, r.reason};
    put32(b + 4, r.tick);
    put16(b + 8, r.overruns);
    put16(b + 10, r.table_fill);
    send(MSG_ACK, b, sizeof b);
}

static void send_hello_reply(void)
{
    uint8_t b[11 + 16];
    size_t n = 11;
    put16(b, r.version);
    b[2] = LINK_JOINTS;
    put16(b + 3, LINK_TABLE_ROWS);
    put32(b + 5, LINK_TICK_US);
    b[9] = link_core_neurons() > 0 ? HELLO_FLAG_CPG : 0;
    b[10] = (uint8_t)link_core_neurons();
    for (const char *c = r.name; c && *c && n < sizeof b; c++)
        b[n++] = (uint8_t)*c;
    send(MSG_HELLO_REPLY, b, n);
}

static const int16_t mech_min_cdeg[LINK_JOINTS] = LINK_MECH_MIN_CDEG;
static const int16_t mech_max_cdeg[LINK_JOINTS] = LINK_MECH_MAX_CDEG;

/* A command clamped to the joint's mechanical stops (protocol.h). */
static int16_t in_mechanical_range(uint8_t j, int16_t centideg)
{
    if (centideg < mech_min_cdeg[j])
        return mech_min_cdeg[j];
    if (centideg > mech_max_cdeg[j])
        return mech_max_cdeg[j];
    return centideg;
}

/* Pulse width for a joint angle: the calibration inverts actual = gain * commanded + offset. */
static uint16_t pulse_for(uint8_t j, int16_t centideg)
{
    int32_t want = (int32_t)centideg - r.cal_offset[j];
    int32_t commanded = (int32_t)(((int64_t)want * 65536) / r.cal_gain[j]);
    int32_t us = LINK_PULSE_CENTRE_US + ((commanded - r.neutral[j]) * LINK_PULSE_US_PER_DEG) / 100;
    if (us < LINK_PULSE_MIN_US)
        us = LINK_PULSE_MIN_US;
    if (us > LINK_PULSE_MAX_US)
        us = LINK_PULSE_MAX_US;
    return (uint16_t)us;
}

static void stop(uint8_t reason)
{
    r.state = STATE_IDLE;
    r.reason = reason;
    for (uint8_t j = 0; j < LINK_JOINTS; j++) {  /* straighten the legs at once, not at the next tick */
        r.cmd[j] = in_mechanical_range(j, r.home[j]);
        r.pulse[j] = pulse_for(j, r.cmd[j]);
        hal_servo_write_us(j, r.pulse[j]);
    }
}

void link_init(const char *target_name)
{
    uint8_t *p = (uint8_t *)&r;
    for (size_t i = 0; i < sizeof r; i++)
        p[i] = 0;
    rx_len = 0;
    rx_overflow = 0;
    r.name = target_name;
    r.decimation = 1;
    r.watchdog_ticks = LINK_WATCHDOG_TICKS;
    for (uint8_t j = 0; j < LINK_JOINTS; j++) {
        r.cal_gain[j] = 65536;
        r.home[j] = (j % 2) ? 18000 : 0;      /* hips 0 deg, knees 180 deg: straight legs */
        r.neutral[j] = (j % 2) ? 13500 : 0;
    }
    link_core_init();
    stop(REASON_BOOT);
    uint8_t b[2];
    put16(b, link_announced_version);
    send(MSG_BOOT, b, 2);
}

static int set_param(uint8_t id, int32_t value)
{
    uint8_t j = id & 0x0F;
    if (id == PARAM_WATCHDOG_TICKS && value >= 1 && value <= 1000) {
        r.watchdog_ticks = (uint16_t)value;
        return 1;
    }
    if (j >= LINK_JOINTS)
        return 0;
    switch (id & 0xF0) {
    case 0x10:
        if (value < 32768 || value > 131072)  /* gain 0.5 .. 2 */
            return 0;
        r.cal_gain[j] = value;
        return 1;
    case 0x20:
        if (value < -9000 || value > 9000)
            return 0;
        r.cal_offset[j] = value;
        return 1;
    case 0x30:
        if (value < -18000 || value > 36000)
            return 0;
        r.home[j] = (int16_t)value;
        return 1;
    case 0x40:
        if (value < -18000 || value > 36000)
            return 0;
        r.neutral[j] = (int16_t)value;
        return 1;
    }
    return 0;
}

static void dispatch(uint8_t type, uint8_t seq, const uint8_t *b, size_t n)
{
    if (r.have_last && type == r.last_type && seq == r.last_seq && type != MSG_HEARTBEAT) {
        send_ack(type, seq);  /* a retry of the command just executed: acknowledge, do not repeat it */
        return;
    }
    switch (type) {
    case MSG_HELLO:
        if (n != 2)
            goto bad_length;
        if (get16(b) < link_min_version || get16(b) > link_announced_version) {
            r.host_ok = 0;
            send_error(ERR_VERSION, type, seq, link_announced_version);
            return;
        }
        r.host_ok = 1;
        r.version = get16(b);  /* the host's version, one this firmware speaks: the session speaks it */
        send_hello_reply();
        return;
    case MSG_HEARTBEAT:
        if (n != 0)
            goto bad_length;
        break;
    case MSG_SET_PARAM:
        if (n != 5)
            goto bad_length;
        if (r.state != STATE_IDLE && (b[0] & 0xF0) != 0x30) {
            send_error(ERR_BUSY, type, seq, b[0]);
            return;
        }
        if (!set_param(b[0], (int32_t)get32(b + 1))) {
            send_error(ERR_BAD_PARAM, type, seq, b[0]);
            return;
        }
        if (r.state == STATE_IDLE)
            stop(r.reason);  /* the stopped pose follows a new calibration or home at once */
        break;
    case MSG_TABLE_BEGIN:
        if (n != 2)
            goto bad_length;
        if (r.state != STATE_IDLE) {
            send_error(ERR_BUSY, type, seq, 0);
            return;
        }
        if (get16(b) > LINK_TABLE_ROWS) {
            send_error(ERR_BAD_OFFSET, type, seq, LINK_TABLE_ROWS);
            return;
        }
        r.table_rows = get16(b);
        r.table_fill = 0;
        break;
    case MSG_TABLE_CHUNK: {
        if (n < 3 || n != 3 + (size_t)b[2] * LINK_JOINTS * 2)
            goto bad_length;
        uint16_t offset = get16(b), rows = b[2];
        if (r.state != STATE_IDLE) {
            send_error(ERR_BUSY, type, seq, offset);
            return;
        }
        if (offset > r.table_fill || offset + rows > r.table_rows) {
            send_error(ERR_BAD_OFFSET, type, seq, r.table_fill);
            return;
        }
        for (uint16_t i = 0; i < rows; i++)
            for (uint8_t j = 0; j < LINK_JOINTS; j++)
                r.table[offset + i][j] = (int16_t)get16(b + 3 + 2 * (i * LINK_JOINTS + j));
        if (offset + rows > r.table_fill)
            r.table_fill = offset + rows;
        break;
    }
    case MSG_START:
        if (n != 1)
            goto bad_length;
        if (!r.host_ok) {
            send_error(ERR_NOT_READY, type, seq, 0);
            return;
        }
        if (b[0] == MODE_TABLE) {
            if (r.table_rows == 0 || r.table_fill < r.table_rows) {
                send_error(ERR_EMPTY_TABLE, type, seq, r.table_fill);
                return;
            }
            r.state = STATE_TABLE;
        } else if (b[0] == MODE_CPG && link_core_neurons() > 0) {
            link_core_reset();
            r.state = STATE_CPG;
        } else {
            send_error(ERR_BAD_MODE, type, seq, b[0]);
            return;
        }
        r.reason = REASON_RUNNING;
        r.run_tick = 0;
        r.silent_ticks = 0;
        break;
    case MSG_STOP:
        if (n != 0)
            goto bad_length;
        stop(REASON_HOST_STOP);
        break;
    case MSG_STREAM:
        if (n != 2)
            goto bad_length;
        if (b[1] == 0) {
            send_error(ERR_BAD_PARAM, type, seq, 0);
            return;
        }
        r.stream_on = b[0] ? 1 : 0;
        r.decimation = b[1];
        break;
    case MSG_SET_DRIVE:
        if (r.version < 3)
            goto unknown;  /* what a robot of the session's version answers */
        if (n != 4)
            goto bad_length;
        if ((int32_t)get32(b) > LINK_DRIVE_MAX_Q16 || (int32_t)get32(b) < -LINK_DRIVE_MAX_Q16) {
            send_error(ERR_BAD_PARAM, type, seq, 0);
            return;
        }
        r.drive_q16 = (int32_t)get32(b);
        break;
    case MSG_LOAD_PARAMS: {
        if (r.version < 3)
            goto unknown;
        if (n != 5)
            goto bad_length;
        int code = link_core_load(b[0], get32(b + 1), r.state == STATE_CPG);
        if (code) {
            send_error((uint8_t)code, type, seq, b[0]);
            return;
        }
        break;
    }
    default:
    unknown:
        send_error(ERR_UNKNOWN_TYPE, type, seq, 0);
        return;
    }
    r.last_type = type;
    r.last_seq = seq;
    r.have_last = 1;
    send_ack(type, seq);
    return;
bad_length:
    send_error(ERR_BAD_LENGTH, type, seq, (uint16_t)n);
}

static void handle_frame(void)
{
    uint8_t raw[RX_MAX];
    int n = cobs_decode(rx_buf, rx_len, raw);
    if (n < 0) {
        send_error(ERR_COBS, 0, 0, (uint16_t)rx_len);
        return;
    }
    if (n < 4) {
        send_error(ERR_BAD_LENGTH, 0, 0, (uint16_t)n);
        return;
    }
    if (crc16_ccitt(raw, (size_t)n - 2, 0xFFFF) != get16(raw + n - 2)) {
        send_error(ERR_CRC, raw[0], raw[1], 0);
        return;
    }
    r.silent_ticks = 0;  /* any valid host frame keeps the watchdog quiet */
    dispatch(raw[0], raw[1], raw + 2, (size_t)n - 4);
}

void link_rx_byte(uint8_t byte)
{
    if (byte == 0) {
        if (rx_overflow)
            send_error(ERR_FRAME_TOO_LONG, 0, 0, 0);
        else if (rx_len > 0)
            handle_frame();
        rx_len = 0;
        rx_overflow = 0;
        return;
    }
    if (rx_len < sizeof rx_buf)
        rx_buf[rx_len++] = byte;
    else
        rx_overflow = 1;
}

/* SAMPLE body (v1: 47 bytes): u32 tick, u32 run_tick, u8 state, u8 reason, u16 overruns, u16 late_us,
   per joint (u16 adc, u16 pulse_us, i16 command centideg), u64 spike bits, u8 joints; v2 adds u8 switches. */
static void send_sample(void)
{
    uint8_t b[LINK_SAMPLE_V2_BYTES];
    put32(b, r.tick);
    put32(b + 4, r.run_tick);
    b[8] = r.state;
    b[9] = r.reason;
    put16(b + 10, r.overruns);
    put16(b + 12, r.late_us);
    for (uint8_t j = 0; j < LINK_JOINTS; j++) {
        put16(b + 14 + 6 * j, r.adc[j]);
        put16(b + 16 + 6 * j, r.pulse[j]);
        put16(b + 18 + 6 * j, (uint16_t)r.cmd[j]);
    }
    put32(b + 38, (uint32_t)r.spikes);
    put32(b + 42, (uint32_t)(r.spikes >> 32));
    b[46] = LINK_JOINTS;
    b[47] = r.switches;
    send(MSG_SAMPLE, b, r.version >= 2 ? LINK_SAMPLE_V2_BYTES : LINK_SAMPLE_V1_BYTES);
}

/* PARAMS_APPLIED: the parameter set now in use commands from run tick `first` on. */
static void send_applied(uint32_t first)
{
    uint8_t b[9] = {link_core_slot()};
    put32(b + 1, first);
    put32(b + 5, r.tick);
    send(MSG_PARAMS_APPLIED, b, sizeof b);
}

uint8_t link_state(void) { return r.state; }

void link_tick(uint16_t late_us, uint16_t skipped)
{
    r.tick += 1u + skipped;
    r.overruns += skipped;
    r.late_us = late_us;
    for (uint8_t j = 0; j < LINK_JOINTS; j++)
        r.adc[j] = hal_adc_read(j);  /* the position reached under the previous command */
    r.switches = hal_switches_read();
    r.spikes = 0;
    if (r.state != STATE_IDLE) {
        r.silent_ticks += 1u + skipped;
        if (r.silent_ticks >= r.watchdog_ticks) {
            stop(REASON_WATCHDOG);
            send_error(ERR_WATCHDOG, 0, 0, r.silent_ticks);
        }
    }
    if (r.state == STATE_TABLE) {
        r.run_tick += skipped;  /* playback follows the clock: missed rows are skipped */
        for (uint8_t j = 0; j < LINK_JOINTS; j++)
            r.cmd[j] = r.table[r.run_tick % r.table_rows][j];
    } else if (r.state == STATE_CPG) {
        link_sensors_t now;  /* what the controller's inputs hear (after its delay): the readings of this tick */
        for (uint8_t j = 0; j < LINK_JOINTS; j++) {
            now.adc[j] = r.adc[j];
            now.neutral_cdeg[j] = r.neutral[j];
        }
        now.switches = r.switches;
        now.drive_q16 = r.drive_q16;
        for (uint16_t k = 0; k < skipped; k++) {  /* the network catches up on missed ticks */
            uint64_t lost;
            if (link_core_tick(&now, r.cmd, &lost))
                send_applied(r.run_tick + 1);
            r.spikes |= lost;
            r.run_tick++;
        }
        if (link_core_tick(&now, r.cmd, &r.spikes))
            send_applied(r.run_tick + 1);
    }
    if (r.state != STATE_IDLE) {
        for (uint8_t j = 0; j < LINK_JOINTS; j++) {
            r.cmd[j] = in_mechanical_range(j, r.cmd[j]);
            r.pulse[j] = pulse_for(j, r.cmd[j]);
            hal_servo_write_us(j, r.pulse[j]);
        }
    }
    if (r.stream_on && r.tick % r.decimation == 0)
        send_sample();
    if (r.state != STATE_IDLE)
        r.run_tick++;
}
