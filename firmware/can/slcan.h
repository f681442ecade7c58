/*
 * slcan.h -- the serial-line CAN protocol (SLCAN, Lawicel's ASCII protocol)
 * both ways: a frame as its text line and back, a line assembler for a byte
 * stream, and the adapter's side of the commands. The qemu board
 * (firmware/boards/qemu-mps2) is an SLCAN adapter on its UART; the host's
 * bridge (sim/bus/slcan_bridge.c) is its other end; python-can's `slcan`
 * interface and Linux's slcand speak the same lines.
 *
 * Lines end with '\r' (a '\n' is taken as the same). Frames, classic only:
 *   tIIILDD..    standard (11-bit) data frame, III three hex digits, L 0-8
 *   TIIIIIIIILDD.. extended (29-bit) data frame
 *   rIIIL, RIIIIIIIIL   remote requests (standard, extended)
 * The adapter's commands (slcan_adapter_line): O open, L open listen-only,
 * C close, S0..S8 bit rate (closed only), sXXYY bit timing (closed only),
 * V version, N serial number, F status flags. The adapter answers '\r' (ok)
 * or '\a' (BELL: refused), a frame sent with "z\r" (t, r) or "Z\r" (T, R).
 *
 * Pure C11 (no OS header, no heap, no globals): the Cortex-M4F image links
 * it as the Linux programs do. Every function is O(line length) and may run
 * in an interrupt (it touches only what it is given).
 */
#ifndef JACO2_CAN_SLCAN_H
#define JACO2_CAN_SLCAN_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "fw_hal.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Longest line of a classic frame, with its '\r': "T" 8 id, 1 dlc, 16 data. */
#define SLCAN_LINE_MAX 27u

/* Writes the frame's line (with its '\r') into out and returns its length;
 * 0 when the frame has no SLCAN line (an FD or error frame, len above 8, an
 * identifier out of range) or cap is below the line's length. */
size_t slcan_encode(const fw_can_frame_t *f, char *out, size_t cap);

/* What slcan_parse says of a line. */
typedef enum slcan_parse_result {
    SLCAN_FRAME = 0,       /* a frame: *f written */
    SLCAN_NOT_FRAME = 1,   /* a command (not t, T, r, R): *f untouched */
    SLCAN_BAD = -1,        /* a t/T/r/R line that is malformed: *f untouched */
} slcan_parse_result_t;

/* Parses one line (without its '\r'; len its length). Hex digits of either
 * case; the length must match the digits exactly. */
slcan_parse_result_t slcan_parse(const char *line, size_t len, fw_can_frame_t *f);

/* A line assembler: bytes in, whole lines out. */
typedef struct slcan_rx {
    char line[SLCAN_LINE_MAX + 5u]; /* the longest command fits too */
    uint8_t len;
    bool overflow;                  /* the line being read was too long */
    bool done;                      /* line[0 .. len) is a complete line */
} slcan_rx_t;

/* What slcan_rx_byte says after one byte. */
typedef enum slcan_rx_result {
    SLCAN_RX_MORE = 0,     /* the line goes on */
    SLCAN_RX_LINE = 1,     /* a line is complete: rx->line[0 .. rx->len) */
    SLCAN_RX_TOO_LONG = 2, /* a line ended that did not fit: answer BELL */
} slcan_rx_result_t;

void slcan_rx_init(slcan_rx_t *rx);
/* Takes one byte. An empty line (two terminators in a row) is a line of
 * length 0 (Lawicel answers it with '\r'). The line stays valid until the
 * next call. */
slcan_rx_result_t slcan_rx_byte(slcan_rx_t *rx, uint8_t byte);

/* ---- the adapter side ---------------------------------------------------- */

/* Status flags of the F command (Lawicel's bits). */
#define SLCAN_F_RX_FULL 0x01u     /* receive queue full */
#define SLCAN_F_TX_FULL 0x02u     /* transmit queue full */
#define SLCAN_F_OVERRUN 0x08u     /* data overrun: frames were lost */

typedef struct slcan_adapter {
    bool open;          /* O or L seen, no C since */
    bool listen_only;   /* opened with L: nothing is sent */
    uint8_t bitrate;    /* S0..S8 (0xFF: set by sXXYY); the board may ignore it */
    uint8_t flags;      /* SLCAN_F_*: the board ORs in, F reports and clears */
    uint16_t version;   /* V: hardware << 8 | software, two decimal digits each */
    char serial[4];     /* N: four characters */
    uint32_t refused;   /* lines answered with BELL */
} slcan_adapter_t;

/* Closed, 1 Mbit/s (S8), no flags; version and serial as given. */
void slcan_adapter_init(slcan_adapter_t *a, uint16_t version, const char serial[4]);

/* One line from the host. Writes the answer into reply (at least 8 bytes;
 * *reply_len its length) and returns true when the line is a frame to
 * send on the bus (*f written): only while open and not listen-only. */
bool slcan_adapter_line(slcan_adapter_t *a, const char *line, size_t len, fw_can_frame_t *f,
                        char reply[8], size_t *reply_len);

#ifdef __cplusplus
}
#endif
#endif /* JACO2_CAN_SLCAN_H */
