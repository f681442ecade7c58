/*
 * simbus_core.h -- the simulated bus itself, without I/O: per-client
 * transmit queues, ID arbitration, frame timing from canbits, delivery at
 * the end of each frame's EOF, fault injection, load accounting.
 *
 * Time is passed in (ns on the bus's own clock); the caller (jaco2-bus)
 * owns the sockets and the clock. Same calls in the same order give the
 * same deliveries: the fault generator is a seeded splitmix64.
 *
 * Model (docs/simbus.md):
 *  - each client has a FIFO transmit queue (like a SocketCAN netdev
 *    queue); the heads of all queues waiting when the bus goes idle (or
 *    when a frame arrives at an idle bus) arbitrate, the lowest arbitration
 *    field wins, the others keep waiting;
 *  - a frame occupies the bus for its exact stuffed length including the
 *    3-bit intermission; receivers get it at the end of its EOF (3 bit
 *    times before the bus is free), plus any injected delay;
 *  - load: bits, frames and busy time per 1 s window of bus time;
 *  - errors (ISO 11898-1 fault confinement): a frame hit by a bit error is
 *    destroyed by an error frame, reaches nobody and is sent again by its
 *    transmitter; each client keeps a transmit and a receive error counter
 *    and is error active, error passive or bus-off (it neither sends nor
 *    receives, and its queue is lost) until 128 x 11 bit times have passed.
 */
#ifndef SIM_SIMBUS_CORE_H
#define SIM_SIMBUS_CORE_H

#include <stdint.h>
#include <linux/can.h>

#include "canbits.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SBC_MAX_CLIENTS 64
#define SBC_NAME_MAX 32
#define SBC_NEVER UINT64_MAX

struct sbc_cfg {
    uint32_t bitrate;   /* nominal bit/s (default 1000000) */
    uint32_t dbitrate;  /* FD data bit/s (0: same as bitrate) */
    int fd;             /* bus carries CAN FD frames */
    uint32_t queue_max; /* per-client transmit queue length (0: 4096) */
};

struct sbc_frame {
    struct canfd_frame f;
    uint8_t fd;
    uint8_t client;
    uint8_t babble;   /* sbc_babble()'s flood, not a frame the client queued */
    uint64_t t_submit;
    uint64_t seq;
    struct canbits bits; /* its bits on the wire, counted once when queued */
};

struct sbc_delivery {
    uint64_t t;          /* bus time the receivers get it */
    uint64_t t_start;    /* start of its SOF (of the attempt that got through) */
    uint64_t seq;
    struct sbc_frame fr;
    struct canbits bits;
    uint8_t garbled;     /* a bit flipped that the CRC missed (garble_ppm) */
};

/* Fault-confinement state of a client (ISO 11898-1). */
enum sbc_err_state { SBC_ERROR_ACTIVE = 0, SBC_ERROR_PASSIVE = 1, SBC_BUS_OFF = 2 };

/* Counter limits and increments of ISO 11898-1's fault confinement. */
#define SBC_TEC_ERROR 8u          /* a transmitter's counter per error */
#define SBC_PASSIVE_AT 128u       /* error passive from this count on */
#define SBC_BUS_OFF_ABOVE 255u    /* bus-off when the TEC passes it */
#define SBC_REC_PASSIVE_BACK 119u /* a passive receiver's REC after a good frame */
/* Bus-off recovery: 128 occurrences of 11 recessive bits. */
#define SBC_RECOVERY_BITS (128u * 11u)
/* An error frame: 6-bit flag, up to 6 more from the nodes that see the error
 * late, 8-bit delimiter (the worst case is modelled). */
#define SBC_ERROR_FRAME_BITS 20u
/* End of frame: a bit error cannot hit its 7 recessive bits. */
#define SBC_EOF_BITS 7u
/* Stuck dominant: a counter moves every 8 dominant bits. */
#define SBC_STUCK_PERIOD_BITS 8u
#define SBC_STUCK_STEP 8u

struct sbc_window {
    uint64_t index;   /* window number: (t - t0) / 1 s */
    uint64_t frames;
    uint64_t bits;
    uint64_t payload_bits;
    uint64_t busy_ns;
};

struct sbc_totals {
    uint64_t frames;       /* frames that went on the wire */
    uint64_t bits;
    uint64_t payload_bits;
    uint64_t busy_ns;
    uint64_t delivered;
    uint64_t dropped;      /* lost by injected drop */
    uint64_t garbled;      /* delivered with a bit flipped (garble_ppm) */
    uint64_t error_frames; /* attempts destroyed by a bit error, sent again */
    uint64_t bus_off;      /* times a client went bus-off */
    uint64_t bus_off_discarded; /* queued or sent while bus-off: lost */
    uint64_t cut_discarded;/* sent by a cut-off client, never on the wire */
    uint64_t invalid;      /* refused by sbc_submit */
    uint64_t queue_full;
};

struct sbc_client {
    int used;
    int cut;
    int closing;       /* removed, still sending what it had queued */
    char name[SBC_NAME_MAX];
    struct sbc_frame *q; /* ring */
    uint32_t q_head, q_len, q_cap;
    uint64_t tx, lost_arbitration;
    /* fault confinement */
    uint32_t tx_error_ppm;   /* share of this client's attempts hit by a bit error */
    uint16_t tec, rec;       /* transmit and receive error counters */
    uint8_t bus_off;
    uint64_t bus_off_until;  /* bus time its recovery ends */
    uint64_t tx_errors, rx_errors, bus_off_count;
    /* babbling: the controller floods the bus with one frame (sbc_babble()) */
    uint64_t babble_period_ns;  /* 0: not babbling */
    uint64_t babble_next;       /* when its next babble frame is due */
    struct sbc_frame babble_frame;
    uint8_t babble_on;
    uint64_t babbled;           /* babble frames sent */
};

struct sbc_faults {
    uint32_t drop_ppm;     /* share of frames dropped, parts per million */
    uint32_t corrupt_ppm;  /* share of frames hit by a bit error (detected, sent again) */
    uint32_t garble_ppm;   /* share of frames delivered with one bit flipped */
    uint64_t delay_ns;     /* added to every delivery */
    uint64_t rng;          /* splitmix64 state */
    /* a stuck-dominant transceiver (sbc_stuck()): the bus reads dominant */
    uint8_t stuck;
    int stuck_client;
    uint64_t stuck_since;
    uint64_t stuck_periods; /* 8-bit periods of dominant counted so far */
    uint8_t stuck_settled;  /* no counter moves any more */
};

typedef void (*sbc_deliver_fn)(void *ctx, const struct sbc_delivery *d);

struct sbc {
    struct sbc_cfg cfg;
    struct sbc_client clients[SBC_MAX_CLIENTS];
    struct sbc_faults faults;
    uint64_t t0;
    uint64_t busy_until;
    uint64_t seq;
    struct sbc_delivery *dl; /* in flight, sorted by (t, seq) */
    uint32_t dl_len, dl_cap;
    struct sbc_window cur, last;
    struct sbc_totals tot;
    int hi; /* 1 + the highest client slot ever taken: the bound of the per-frame loops */
};

#define SBC_BITRATE_MAX 1000000u   /* highest nominal bitrate, bit/s */
#define SBC_DBITRATE_MAX 15000000u /* highest FD data bitrate, bit/s */

/* 0, or -EINVAL (bitrate > SBC_BITRATE_MAX nominal, data rate < nominal,
 * data rate > SBC_DBITRATE_MAX); a bitrate of 0 is the default, 1 Mbit/s,
 * a data bitrate of 0 the nominal one. */
int sbc_init(struct sbc *b, const struct sbc_cfg *cfg, uint64_t t0);
void sbc_free(struct sbc *b);

/* A new client slot (id >= 0) or -ENOSPC. */
int sbc_client_add(struct sbc *b, const char *name);
/* Frees the slot once the frames it queued have gone on the wire (a cut
 * client's are gone already). */
void sbc_client_remove(struct sbc *b, int id);
/* Cut one client off the bus (1) or reconnect it (0); its queue is flushed. */
void sbc_client_cut(struct sbc *b, int id, int cut);

/*
 * Queues a frame of client `id` submitted at `now`. Returns 0; -EINVAL for
 * a frame this bus cannot carry (FD on a classic bus, bad length, error
 * frame...); -ENOBUFS when the client's queue is full. A cut-off client's
 * frames are accepted and discarded (counted).
 */
int sbc_submit(struct sbc *b, int id, const struct canfd_frame *f, int fd,
               uint64_t now);

/* Time of the next thing to happen, or SBC_NEVER. */
uint64_t sbc_next_event(const struct sbc *b);

/* The earliest end of a bus-off recovery still to come, or SBC_NEVER (the
 * server looks at the clients' states then, to tell them). */
uint64_t sbc_next_recovery(const struct sbc *b);

/*
 * Runs the bus up to `now`: deliveries with t <= now (deliver() for each,
 * in order) and arbitration rounds at t < now, and at t == now too if
 * `arbitrate_now` (lockstep holds that back until every participant has
 * queued what it will queue at `now`).
 */
void sbc_run(struct sbc *b, uint64_t now, int arbitrate_now,
             sbc_deliver_fn deliver, void *ctx);

/* Load of the last complete 1 s window as of `now`. */
struct sbc_window sbc_load(const struct sbc *b, uint64_t now);

/* Fault settings. ppm in 0..1000000. */
void sbc_set_seed(struct sbc *b, uint64_t seed);

/* A client's fault-confinement state at `now` (a bus-off whose recovery
 * time has passed ends here: counters 0, error active). */
enum sbc_err_state sbc_client_err_state(struct sbc *b, int id, uint64_t now);
const char *sbc_err_state_name(enum sbc_err_state s);

/*
 * A stuck-dominant transceiver at client `id` from `now` (on != 0) until it
 * is released (on == 0). While it lasts the bus reads dominant: no frame
 * gets through (frames under way are destroyed), and, as ISO 11898-1 says
 * of dominant bits after an error flag, every 8 bit times each client with
 * a frame to send counts a transmit error (TEC + 8: bus-off past 255, its
 * queue lost) and each other one a receive error (REC + 8, up to 255:
 * error passive). A bus-off client's recovery (128 x 11 recessive bits)
 * starts only when the bus is released. The stuck client is counted like
 * the others (its controller sees the same dominant bus).
 */
void sbc_stuck(struct sbc *b, int id, int on, uint64_t now);

/* Client `id` babbles: from `now`, a frame with identifier `can_id` (8 data
 * bytes 0xBB) due every period_ns (0: back to back, one always due); a due
 * babble frame goes before the client's own queue (its controller floods
 * the bus), which gets the gaps. period_ns == SBC_NEVER stops it. */
void sbc_babble(struct sbc *b, int id, uint64_t period_ns, uint32_t can_id, uint64_t now);

/* Arbitration field of a frame as a number: lower wins (exposed for tests). */
uint64_t sbc_arbitration_key(const struct canfd_frame *f, int fd);

#ifdef __cplusplus
}
#endif
#endif /* SIM_SIMBUS_CORE_H */
