/*
 * canbus.h -- the one frame transport of the project: every process (nodes,
 * host, tools) sends and receives CAN frames through it, on a SocketCAN
 * interface or on the simulated bus (build/bin/jaco2-bus), chosen by a spec:
 *
 *   socketcan:IFNAME     a SocketCAN raw socket on IFNAME (vcan0, can0 ...),
 *                        classic frames (tools on the same interface that
 *                        read classic frames only see every frame)
 *   socketcan-fd:IFNAME  the same with CAN FD frames on (CAN_RAW_FD_FRAMES);
 *                        the interface must carry them (MTU 72: a vcan with
 *                        `ip link set vcan0 mtu 72`, a can0 with `fd on`)
 *   sim:PATH             the simulated bus serving the Unix socket PATH (FD
 *                        where the bus was started with a data bitrate)
 *
 * Frames are the structs SocketCAN carries (<linux/can.h>): a classic frame
 * is a struct can_frame (CAN_MTU bytes), an FD frame a struct canfd_frame
 * (CANFD_MTU bytes); as with a raw socket, the size says which it is.
 *
 * On the simulated bus with a lockstep clock, a participant (opts.lockstep)
 * advances virtual time by saying it is done until a time T
 * (canbus_done()); docs/simbus.md gives the protocol. A typical node loop:
 *
 *     uint64_t t = canbus_time_ns(bus);
 *     for (;;) {
 *         step(t);                              // may canbus_send()
 *         canbus_done(bus, t + period_ns);      // "done with this step"
 *         int r;
 *         while ((r = canbus_recv(bus, &f, -1, &meta)) > CANBUS_TICK) {
 *             handle(&f, r);                    // may canbus_send()
 *             if (WAKE_ON_RX)                   // each frame woke us:
 *                 canbus_done(bus, t + period_ns);  // done again
 *         }
 *         t = meta.time_ns;                     // r == CANBUS_TICK: t + period
 *     }
 *
 * Frames delivered up to T are read before the CANBUS_TICK of T.
 *
 * Errors: functions returning int give 0 (or a size) on success and a
 * negative errno on failure; canbus_error() then says what failed in words.
 * Not thread-safe per handle; distinct handles are independent.
 */
#ifndef JACO2_CAN_CANBUS_H
#define JACO2_CAN_CANBUS_H

#include <stddef.h>
#include <stdint.h>
#include <linux/can.h>

#ifdef __cplusplus
extern "C" {
#endif

enum canbus_kind { CANBUS_SOCKETCAN = 1, CANBUS_SIM = 2 };

#define CANBUS_NAME_MAX 32  /* client names on the sim bus, incl. NUL */
#define CANBUS_PATH_MAX 108 /* sizeof(sockaddr_un.sun_path) */
#define CANBUS_IFNAME_MAX 16 /* IFNAMSIZ */

/* The forms of a bus spec, for usage texts and messages. */
#define CANBUS_SPEC_FORMS "socketcan:IFNAME, socketcan-fd:IFNAME or sim:PATH"

struct canbus_spec {
    enum canbus_kind kind;
    int fd;                       /* socketcan-fd: CAN FD frames asked for */
    char target[CANBUS_PATH_MAX]; /* interface name or socket path */
};

/*
 * Parses `spec` without any I/O. Returns 0, or -EINVAL with a message in
 * err (e.g. "bad bus spec 'foo': expected " CANBUS_SPEC_FORMS).
 */
int canbus_spec_parse(const char *spec, struct canbus_spec *out, char *err,
                      size_t errlen);

/* Lockstep participation on the simulated bus (ignored on SocketCAN). */
enum canbus_lockstep {
    CANBUS_LS_NONE = 0,      /* never holds virtual time back */
    CANBUS_LS_WAKE_ON_RX = 1,/* participant, woken by each frame and at T */
    CANBUS_LS_WAKE_AT_T = 2, /* participant, woken only when T is reached */
};

struct canbus_opts {
    const char *name;   /* client name on the sim bus (log, ctl cut NAME);
                           NULL: "pid<PID>"; ties in arbitration of equal IDs
                           are broken by name, so give distinct names */
    enum canbus_lockstep lockstep;
    int recv_own;       /* also receive the frames this handle sent */
    int no_fd;          /* refuse CAN FD: socketcan-fd fails, an FD sim bus
                           is used with classic frames (a classic-only
                           bridge such as SLCAN) */
    int nonblock;       /* canbus_send() never blocks: -EAGAIN when the
                           transport's queue is full (a node's HAL, whose
                           control period must not wait on the bus) */
};

typedef struct canbus canbus_t;

/*
 * Opens the bus named by `spec`. opts may be NULL (defaults: zeroes).
 * Returns a handle, or NULL with the reason in err, naming the spec and the
 * failing call with strerror text ("socketcan:vcan9: no such interface",
 * "sim:/tmp/x: connect: No such file or directory (is jaco2-bus running?)");
 * errno then holds the cause (EAFNOSUPPORT: the kernel has no SocketCAN).
 */
canbus_t *canbus_open(const char *spec, const struct canbus_opts *opts,
                      char *err, size_t errlen);
void canbus_close(canbus_t *bus);

/* A descriptor that polls readable when canbus_recv() has something (-1 on a pipe). */
int canbus_fd(const canbus_t *bus);

/* Whether the bus carries CAN FD frames (sim: configured; socketcan: MTU). */
int canbus_fd_capable(const canbus_t *bus);
/* The CAN FD data phase's bitrate (bit/s) the simulated bus announced, 0
 * when not known (a classic bus, SocketCAN). */
uint32_t canbus_data_bitrate(const canbus_t *bus);

/* Bus kind, and (sim) whether the bus runs a lockstep clock. */
enum canbus_kind canbus_kind(const canbus_t *bus);
int canbus_is_lockstep(const canbus_t *bus);

/*
 * Queues one frame: `size` is CAN_MTU (struct can_frame) or CANFD_MTU
 * (struct canfd_frame). Blocks while the transport's queue is full
 * (opts.nonblock: returns -EAGAIN instead). Returns 0; -EINVAL for a
 * malformed frame (classic len > 8, FD len not a DLC length, FD on a bus
 * without FD, bad size); -EMSGSIZE is not used;
 * -ENOBUFS, -EPIPE, ... from the transport.
 */
int canbus_send(canbus_t *bus, const void *frame, size_t size);

#define CANBUS_TICK 1 /* canbus_recv(): lockstep time reached T, no frame */

struct canbus_meta {
    uint64_t time_ns;  /* bus time of the event: sim lockstep: virtual ns
                          since the bus started; otherwise CLOCK_REALTIME ns
                          (socketcan: when the frame reached the socket, the
                          kernel's time stamp, not when it was read) */
    uint32_t from;     /* sim: sender's client number; socketcan: 0 */
};

/*
 * Waits up to timeout_ms (-1: forever, 0: poll) for a frame. Returns the
 * frame's size (CAN_MTU or CANFD_MTU; the frame in *out, meta filled if
 * non-NULL), CANBUS_TICK (lockstep: the time given to canbus_done() was
 * reached; meta->time_ns is that time), 0 on timeout, or a negative errno
 * (-EPIPE: the bus went away).
 */
int canbus_recv(canbus_t *bus, struct canfd_frame *out, int timeout_ms,
                struct canbus_meta *meta);

/*
 * Done with everything up to `until_ns` (a time on canbus_time_ns()'s
 * clock); canbus_recv() returns CANBUS_TICK once that time is reached.
 * Lockstep participant: the bus may advance virtual time until then (or
 * until a frame wakes this client, in CANBUS_LS_WAKE_ON_RX); must follow
 * every wake-up (a received frame or a CANBUS_TICK) for time to go on.
 * Elsewhere (real time, SocketCAN) the handle keeps the tick itself on
 * CLOCK_REALTIME, so the same node loop runs on every bus and clock.
 */
int canbus_done(canbus_t *bus, uint64_t until_ns);

#define CANBUS_FILTER_MAX 32

/*
 * Receive filters, with SocketCAN's CAN_RAW_FILTER meaning: a frame is
 * received if, for one of the n filters, (frame.can_id & can_mask) ==
 * (can_id & can_mask), or, with CAN_INV_FILTER set in a filter's can_id,
 * if it does not match. Masks may include CAN_EFF_FLAG and CAN_RTR_FLAG.
 * n == 0: receive nothing. Default (never called): receive everything.
 * On the sim bus the bus itself filters, so a lockstep participant is not
 * woken by frames it would not receive. Returns 0; -EINVAL for n >
 * CANBUS_FILTER_MAX; transport errors.
 */
int canbus_set_filters(canbus_t *bus, const struct can_filter *f, size_t n);

/*
 * Wake filters of a CANBUS_LS_WAKE_ON_RX lockstep participant, with the
 * meaning of canbus_set_filters(): of the frames it receives, only those
 * passing them wake it; the others wait at the bus and come, in order and
 * with their own times, before the next wake-up (a waking frame or the
 * CANBUS_TICK of its canbus_done() time). n == 0: woken by no frame (as
 * CANBUS_LS_WAKE_AT_T). Default (never called): woken by every frame.
 * A client that needs some frames at once (answers) and the rest only at
 * its next step (data) is woken once per step instead of once per frame.
 * Elsewhere (SocketCAN, real-time sim bus, not a WAKE_ON_RX participant)
 * it has no effect and returns 0. Returns 0; -EINVAL for n >
 * CANBUS_FILTER_MAX; transport errors.
 */
int canbus_set_wake_filters(canbus_t *bus, const struct can_filter *f, size_t n);

/* Whether a frame id passes the filters (the rule above; pure). */
int canbus_filter_match(const struct can_filter *f, size_t n, canid_t id);

/* Current bus time: lockstep: the last virtual time seen; else REALTIME. */
uint64_t canbus_time_ns(const canbus_t *bus);

/* This client's number on the sim bus (0 on socketcan). */
uint32_t canbus_client_id(const canbus_t *bus);

/*
 * An in-process transport to the simulated bus (jaco2-sim --one-process: the
 * bus server and its node clients in one process). The messages are those
 * of simbus_proto.h, byte for byte, handed over by calls instead of a
 * socket. send: one message to the bus, 0 or a negative errno; recv: the
 * next message for this client into buf (its size), 0 when none waits (a
 * pipe never blocks: canbus_recv() on it returns 0 at once then), or a
 * negative errno (-EPIPE: the bus is gone); close: the client leaves.
 */
struct canbus_pipe {
    void *ctx;
    int (*send)(void *ctx, const void *msg, size_t len);
    int (*recv)(void *ctx, void *buf, size_t cap);
    void (*close)(void *ctx);
};

/*
 * canbus_open() on a pipe: the hello and welcome of the sim bus through it
 * (the bus must answer the hello within the send call). The handle is a
 * sim bus handle (canbus_kind() CANBUS_SIM) without a descriptor
 * (canbus_fd() -1). The pipe is copied. NULL with the reason in err.
 */
canbus_t *canbus_open_pipe(const struct canbus_pipe *pipe, const struct canbus_opts *opts,
                           char *err, size_t errlen);

/*
 * The CAN controller's fault confinement (ISO 11898-1) as the transport
 * reports it. sim: the bus tells each client its own (simbus_proto.h,
 * SBP_ERRSTATE; `known` once it has, an older bus never does). socketcan:
 * the kernel's error frames (CAN_RAW_ERR_FILTER: controller problems,
 * bus-off, restarted), read and kept here, never passed on as frames;
 * `known` from the open (a vcan never reports anything: error active).
 * Counters are those last reported (socketcan: where the driver sends
 * them, CAN_ERR_CNT). bus_off_count counts every bus-off seen, so that a
 * bus-off that ended between two looks is not missed; changes counts
 * every report that changed something.
 */
enum canbus_err_state {
    CANBUS_ERR_ACTIVE = 0,
    CANBUS_ERR_PASSIVE = 1,
    CANBUS_ERR_BUS_OFF = 2,
};

struct canbus_errstate {
    int known;
    enum canbus_err_state state;
    uint32_t tec, rec;
    uint32_t bus_off_count;
    uint32_t changes;
};

void canbus_err_state(const canbus_t *bus, struct canbus_errstate *out);
const char *canbus_err_state_name(enum canbus_err_state s);

/*
 * Takes a SocketCAN error frame (can_id with CAN_ERR_FLAG, <linux/can/error.h>)
 * into *st: CAN_ERR_BUSOFF: bus-off; CAN_ERR_RESTARTED: error active,
 * counters 0; CAN_ERR_CRTL: error passive (data[1] RX/TX_PASSIVE) or
 * back to active (CAN_ERR_CRTL_ACTIVE); CAN_ERR_CNT: the counters in
 * data[6], data[7]. Returns 1 for an error frame (taken), 0 for any
 * other frame (st unchanged). Pure: the socketcan path uses it, and tests
 * feed it frames a vcan cannot make.
 */
int canbus_err_frame(struct canbus_errstate *st, const struct can_frame *f);

/* The last error of this handle, in words ("" if none). */
const char *canbus_error(const canbus_t *bus);

/* How many received messages canbus_recv() refused as malformed (sim: a
 * header's length that is not the bytes received, a frame message of the
 * wrong size, a frame no bus carries: classic over 8 bytes, FD not a DLC
 * length up to 64 or on a bus without FD; socketcan: a frame whose length
 * is not one of its kind). Each is reported in canbus_error(), never passed
 * on; the connection goes on. */
uint64_t canbus_refused(const canbus_t *bus);

/*
 * Checks a frame for `size` and the bus's FD capability, without I/O.
 * Returns 0 or -EINVAL with the reason in err.
 */
int canbus_check_frame(const void *frame, size_t size, int fd_capable,
                       char *err, size_t errlen);

/*
 * Sends one control command (e.g. "load", "drop 10 42") to the sim bus at
 * `path` and puts its text answer in reply. Returns 0 if the bus accepted
 * the command, 1 if it answered with an error ("error: ..."), or a
 * negative errno (message in reply).
 */
int canbus_ctl(const char *path, const char *command, char *reply,
               size_t replylen);

#ifdef __cplusplus
}
#endif
#endif /* JACO2_CAN_CANBUS_H */
