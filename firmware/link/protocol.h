/* The RedBot serial link, protocol version 3 (versions 1 and 2 still spoken): constants shared by the firmware and docs/protocol.md.
   cpg/hardware/protocol.py mirrors every number here; tests/test_hardware_protocol.py checks that. */
#ifndef LINK_PROTOCOL_H
#define LINK_PROTOCOL_H

#ifndef LINK_PROTOCOL_VERSION
#define LINK_PROTOCOL_VERSION 3  /* v3: SET_DRIVE, LOAD_PARAMS, PARAMS_APPLIED (re-tuning while running) */
#endif
#define LINK_PROTOCOL_MIN_VERSION 1  /* the oldest version this firmware still speaks (v1: SAMPLE without switches) */
#define LINK_SAMPLE_V1_BYTES 47
#define LINK_SAMPLE_V2_BYTES 48      /* v1's body + u8 switch bits (v3: the same) */
#define LINK_DRIVE_MAX_Q16 (1000L * 65536L)  /* SET_DRIVE: |drive| <= 1000 (Q16.16) */

#define LINK_JOINTS 4           /* left_hip, left_knee, right_hip, right_knee */
#ifndef LINK_TABLE_ROWS
#define LINK_TABLE_ROWS 512     /* playback table capacity (rows of LINK_JOINTS angles) */
#endif
#define LINK_MAX_BODY 240       /* bytes of message body in one frame */
#define LINK_TICK_US 20000u     /* servo tick */
#define LINK_WATCHDOG_TICKS 25  /* 0.5 s without a valid host frame while running -> stop */

/* Message types: host -> robot below 0x80, robot -> host from 0x80. */
enum link_msg {
    MSG_HELLO = 0x01,       /* u16 host protocol version */
    MSG_HEARTBEAT = 0x02,   /* empty */
    MSG_SET_PARAM = 0x03,   /* u8 id, i32 value */
    MSG_TABLE_BEGIN = 0x04, /* u16 rows: clears the table */
    MSG_TABLE_CHUNK = 0x05, /* u16 offset, u8 n, n x LINK_JOINTS x i16 centidegrees */
    MSG_START = 0x06,       /* u8 mode */
    MSG_STOP = 0x07,        /* empty */
    MSG_STREAM = 0x08,      /* u8 on, u8 decimation (>= 1) */
    MSG_SET_DRIVE = 0x09,   /* v3: i32 drive level, Q16.16: the controller's `drive` input from the next tick */
    MSG_LOAD_PARAMS = 0x0A, /* v3: u8 parameter set, u32 its id: applied at the next period boundary */
    MSG_ACK = 0x80,         /* u8 type, u8 seq, u8 state, u8 reason, u32 tick, u16 overruns, u16 table rows filled */
    MSG_HELLO_REPLY = 0x81, /* u16 version, u8 joints, u16 table capacity, u32 tick_us, u8 flags, u8 neurons, char[] name */
    MSG_SAMPLE = 0x82,      /* see link.c: send_sample */
    MSG_ERROR = 0x83,       /* u8 code, u8 offending type, u8 offending seq, u16 detail */
    MSG_BOOT = 0x84,        /* u16 version: sent once after every reset */
    MSG_PARAMS_APPLIED = 0x85, /* v3: u8 parameter set, u32 run_tick of its first tick, u32 tick */
};

enum link_state { STATE_IDLE = 0, STATE_TABLE = 1, STATE_CPG = 2 };
enum link_mode { MODE_TABLE = 1, MODE_CPG = 2 };

/* Why the robot is idle (the state's reason byte). */
enum link_reason { REASON_BOOT = 0, REASON_HOST_STOP = 1, REASON_WATCHDOG = 2, REASON_RUNNING = 3 };

enum link_error {
    ERR_UNKNOWN_TYPE = 1,
    ERR_BAD_LENGTH = 2,
    ERR_BAD_OFFSET = 3,
    ERR_EMPTY_TABLE = 4,
    ERR_COBS = 5,
    ERR_CRC = 6,
    ERR_WATCHDOG = 7,
    ERR_VERSION = 8,
    ERR_BAD_PARAM = 9,
    ERR_BAD_MODE = 10,
    ERR_FRAME_TOO_LONG = 11,
    ERR_BUSY = 12,
    ERR_NOT_READY = 13,
    ERR_UNKNOWN_SET = 14,   /* LOAD_PARAMS: the firmware holds another parameter set there (detail: the set) */
};

/* SET_PARAM ids; j = joint 0..3. */
#define PARAM_WATCHDOG_TICKS 0x01
#define PARAM_CAL_GAIN(j) (0x10 + (j))    /* actual = gain * commanded + offset; gain in 1/65536 */
#define PARAM_CAL_OFFSET(j) (0x20 + (j))  /* offset, centidegrees */
#define PARAM_HOME(j) (0x30 + (j))        /* the stopped pose, centidegrees */
#define PARAM_NEUTRAL(j) (0x40 + (j))     /* joint angle at a 1500 us pulse, centidegrees */

/* Servo pulse and potentiometer conventions (docs/protocol.md, "Angles"). */
/* The joints' mechanical stops in centidegrees (left_hip, left_knee, right_hip, right_knee; thesis
   angles: hips +-90 deg about vertical, knees 60 .. 180 deg): the link clamps every command to
   them before it becomes a pulse, whatever the host sent or the on-chip CPG computed. */
#define LINK_MECH_MIN_CDEG {-9000, 6000, -9000, 6000}
#define LINK_MECH_MAX_CDEG {9000, 18000, 9000, 18000}
#define LINK_PULSE_CENTRE_US 1500
#define LINK_PULSE_US_PER_DEG 10
#define LINK_PULSE_MIN_US 600
#define LINK_PULSE_MAX_US 2400
#define LINK_ADC_CENTRE 512
#define LINK_ADC_MAX 1023
#define LINK_ADC_SPAN_DEG 270   /* the potentiometer's electrical range over 0..1023 */

#define HELLO_FLAG_CPG 0x01     /* the firmware carries an on-chip CPG */

#endif
