/*
 * canlog.h -- frames in can-utils' text conventions, so candump, canplayer,
 * cansend and cantools read what the bus writes:
 *   classic  123#DEADBEEF, 12345678#00 (extended: 8 hex digits),
 *            123#R (remote frame; 123#R4 when its DLC is 4)
 *   CAN FD   123##1DEADBEEF (the digit after ## holds the flags: BRS = 1,
 *            ESI = 2)
 *   log line (1436509052.249713) vcan0 123#DEADBEEF
 * Pure functions, no I/O.
 */
#ifndef JACO2_CAN_CANLOG_H
#define JACO2_CAN_CANLOG_H

#include <stddef.h>
#include <stdint.h>
#include <linux/can.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Longest frame text: 8 + 2 + 1 + 128 + NUL. */
#define CANLOG_FRAME_MAX 144
#define CANLOG_LINE_MAX (CANLOG_FRAME_MAX + 64)

/* Writes the frame's text into buf (>= CANLOG_FRAME_MAX); returns its length. */
size_t canlog_frame(char *buf, size_t n, const struct canfd_frame *f, int fd);

/* "(SEC.USEC) IFNAME FRAME\n" for a time in ns; returns the length. */
size_t canlog_line(char *buf, size_t n, uint64_t t_ns, const char *ifname,
                   const struct canfd_frame *f, int fd);

/*
 * Parses frame text ("123#DEADBEEF", "123##1AA", "123#R") into *f. Returns
 * CAN_MTU or CANFD_MTU by the kind of frame, or -EINVAL.
 */
int canlog_parse_frame(const char *s, struct canfd_frame *f);

#ifdef __cplusplus
}
#endif
#endif /* JACO2_CAN_CANLOG_H */
