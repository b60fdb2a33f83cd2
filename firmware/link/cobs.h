/* COBS framing (Cheshire & Baker 1999): a frame is COBS(payload) followed by one 0x00. */
#ifndef LINK_COBS_H
#define LINK_COBS_H
#include <stddef.h>
#include <stdint.h>

/* Worst-case encoded size of n payload bytes (without the 0x00 delimiter). */
#define COBS_MAX_ENCODED(n) ((n) + (n) / 254 + 1)

/* Encode n bytes into out (room for COBS_MAX_ENCODED(n)); returns the encoded length. */
size_t cobs_encode(const uint8_t *in, size_t n, uint8_t *out);

/* Decode n encoded bytes (no delimiter) into out (room for n); returns the decoded length,
   or -1 if the input is not valid COBS (a zero byte, or a code running past the end). */
int cobs_decode(const uint8_t *in, size_t n, uint8_t *out);

#endif
