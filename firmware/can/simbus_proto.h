/*
 * simbus_proto.h -- messages on the simulated bus's Unix SOCK_SEQPACKET
 * socket (one message per packet; docs/simbus.md describes the protocol).
 * Both ends are on the same machine: native byte order, no padding games
 * (fixed-size fields, checked by static asserts).
 */
#ifndef JACO2_CAN_SIMBUS_PROTO_H
#define JACO2_CAN_SIMBUS_PROTO_H

#include <stdint.h>
#include <linux/can.h>

#define SBP_VERSION 1u

enum sbp_type {
    SBP_HELLO = 1,   /* c->s: struct sbp_hello (first message) */
    SBP_WELCOME = 2, /* s->c: struct sbp_welcome */
    SBP_FRAME = 3,   /* c->s: frame to send; s->c: frame delivered */
    SBP_DONE = 4,    /* c->s: lockstep: done until hdr.time_ns (hdr.epoch) */
    SBP_TICK = 5,    /* s->c: lockstep: time reached hdr.time_ns */
    SBP_CTL = 6,     /* c->s: control command, text */
    SBP_REPLY = 7,   /* s->c: its answer, text ("error: ..." on failure) */
    SBP_ERROR = 8,   /* s->c: a message was refused, text */
    SBP_FILTER = 9,  /* c->s: receive filters, n x struct can_filter */
    SBP_ERRSTATE = 10, /* s->c: this client's controller state, struct
                          sbp_errstate (after the welcome and when it
                          changes; a client may ignore it) */
    SBP_WAKE_FILTER = 11, /* c->s: lockstep, CANBUS_LS_WAKE_ON_RX: the frames
                             that wake this client, n x struct can_filter
                             (default: every frame it receives) */
};

#define SBP_F_FD 0x01u /* SBP_FRAME: the frame is a CAN FD frame */

struct sbp_hdr {
    uint8_t type;
    uint8_t flags;
    uint16_t len;     /* bytes after the header */
    uint32_t epoch;   /* lockstep wake-up counter of this client */
    uint64_t time_ns; /* bus time of the event */
    uint32_t from;    /* SBP_FRAME s->c: sender's client number */
    uint32_t pad;
};
_Static_assert(sizeof(struct sbp_hdr) == 24, "sbp_hdr layout");

enum sbp_role { SBP_ROLE_NODE = 0, SBP_ROLE_CTL = 1 };

struct sbp_hello {
    uint32_t version;
    uint32_t role;
    uint32_t lockstep; /* enum canbus_lockstep */
    uint32_t recv_own;
    char name[32];
};

struct sbp_welcome {
    uint32_t version;
    uint32_t client_id;
    uint32_t lockstep; /* the bus runs a lockstep clock */
    uint32_t fd;       /* the bus carries CAN FD */
    uint32_t bitrate;
    uint32_t dbitrate;
    uint64_t time_ns;  /* bus time now */
};

/* SBP_ERRSTATE: the fault confinement of the client it is sent to (ISO
 * 11898-1), as its CAN controller would report it. Sent after the welcome,
 * then when the state changes, when it goes bus-off, and when a counter
 * has moved by SBP_ERRSTATE_STEP or more since the last one, or to 0. */
enum sbp_err_state { SBP_ERR_ACTIVE = 0, SBP_ERR_PASSIVE = 1, SBP_ERR_BUS_OFF = 2 };
#define SBP_ERRSTATE_STEP 8u

struct sbp_errstate {
    uint32_t state;         /* enum sbp_err_state */
    uint32_t tec;           /* transmit error counter */
    uint32_t rec;           /* receive error counter */
    uint32_t bus_off_count; /* times it went bus-off since it connected */
};
_Static_assert(sizeof(struct sbp_errstate) == 16, "sbp_errstate layout");

#define SBP_TEXT_MAX 8192
#define SBP_MSG_MAX (sizeof(struct sbp_hdr) + SBP_TEXT_MAX)

#endif /* JACO2_CAN_SIMBUS_PROTO_H */
