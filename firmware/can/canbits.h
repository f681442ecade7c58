/*
 * canbits.h -- exact length on the wire of one CAN or CAN FD frame.
 *
 * The frame's real bit sequence is built (SOF, arbitration and control
 * fields, data, CRC) and its dynamic stuff bits are counted, so the figure
 * depends on the frame's content exactly as on a real bus. docs/simbus.md
 * derives the model and gives hand-worked examples.
 *
 * Classic frames (ISO 11898-1, base and extended format):
 *   stuffed region  SOF, identifier, RTR/SRR/IDE/r1/r0, DLC, data (none for
 *                   RTR frames), CRC-15 -- stuff bit after five equal bits,
 *                   also after the last CRC bit
 *   tail            CRC delimiter, ACK slot, ACK delimiter, EOF (7),
 *                   intermission (3): 13 bits, never stuffed
 * CAN FD frames (ISO 11898-1:2015):
 *   stuffed region  SOF .. last data bit (RRS, IDE, FDF, res, BRS, ESI, DLC)
 *   fixed part      stuff count (4 bits) and CRC-17 (len <= 16) or CRC-21
 *                   (len > 16), a fixed stuff bit before the stuff count and
 *                   after every 4th bit: 27 or 32 bits, whatever the content
 *   tail            the same 13 bits
 *   With BRS, the bits after BRS up to the end of the CRC sequence run at
 *   the data bitrate (the sample-point split of BRS and CRC delimiter is
 *   ignored: both count at the nominal rate).
 *
 * All functions are pure (no I/O, no state) and cost O(frame bits): the
 * bits are packed 64 to a word, the CRC goes a byte at a time and the stuff
 * bits a run of five at a time (canbits.c).
 */
#ifndef JACO2_CAN_CANBITS_H
#define JACO2_CAN_CANBITS_H

#include <stddef.h>
#include <stdint.h>
#include <linux/can.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Bits after the CRC sequence: CRC delim, ACK, ACK delim, EOF 7, IFS 3. */
#define CANBITS_TAIL_BITS 13u
/* Bits between the last CRC bit and the end of EOF (delivery point). */
#define CANBITS_IFS_BITS  3u

struct canbits {
    uint32_t nominal_bits;     /* bits sent at the nominal bitrate */
    uint32_t data_bits;        /* bits sent at the data bitrate (FD + BRS) */
    uint32_t total_bits;       /* nominal_bits + data_bits */
    uint32_t stuff_bits;       /* dynamic stuff bits */
    uint32_t fixed_stuff_bits; /* FD fixed stuff bits (0 for classic) */
    uint32_t crc;              /* classic: the CRC-15 sent; FD: 0 */
};

/*
 * Length of the frame on the wire. `is_fd` says whether `f` is a CAN FD
 * frame (then f->flags may carry CANFD_BRS / CANFD_ESI); for a classic
 * frame f may point to a struct can_frame (only its first 16 bytes are read).
 * Returns 0, or -EINVAL for a frame no bus can carry: classic len > 8, an
 * FD len that is not a DLC length (0..8,12,16,20,24,32,48,64), an FD RTR
 * frame, an error frame, or a base identifier above 0x7FF.
 */
int canbits_frame(const struct canfd_frame *f, int is_fd, struct canbits *out);

/*
 * Time on the wire of `nbits` (nominal) + `dbits` (data phase) bits, in ns,
 * rounded to the nearest ns. Rates in bit/s, > 0.
 */
uint64_t canbits_ns(uint32_t nbits, uint32_t dbits, uint32_t nominal_bps,
                    uint32_t data_bps);

/*
 * The most bits a classic data frame of `len` bytes (0..8) can take on the
 * wire, whatever its identifier, data and CRC: the stuffed region (SOF ..
 * CRC: 34 + 8 len bits in base format, 54 + 8 len extended) with one stuff
 * bit per four bits after the first (each stuff bit begins the next run of
 * equal bits), plus the 13-bit tail: 55 + 10 len (base), 80 + 10 len
 * (extended). An upper bound: every base frame of 0 and 1 bytes, tried
 * exhaustively, is at most 53 and 62 bits long (the CRC never completes the
 * worst pattern; tests/sim/test_bus_bits.c). 0 for len > 8.
 */
uint32_t canbits_worst_bits(uint8_t len, int extended);

/*
 * The most bits a base-format CAN FD data frame of `len` bytes (an FD
 * length) with BRS can take, whatever its identifier and data: *nominal
 * (SOF .. BRS, 17 bits, with at most 3 stuff bits before BRS, and the 13-bit
 * tail: 33) and *data (ESI, DLC, data: 5 + 8 len bits, with at most one
 * stuff bit per 4 from BRS on, 2 len + 2, and the fixed stuff count and
 * CRC field, 27 or 32 bits: 7 + 10 len + 27|32). -EINVAL for a len that is
 * no FD length. The same one-stuff-bit-per-4 argument as
 * canbits_worst_bits(); a frame of the model is never longer
 * (tests/sim/test_bus_bits.c).
 */
int canbits_fd_worst_bits(uint8_t len, uint32_t *nominal, uint32_t *data);

/* CRC-15/CAN (poly 0x4599, init 0) over `n` bits, one bit per byte (0/1). */
uint16_t canbits_crc15(const uint8_t *bits, size_t n);

/* The DLC code of an FD payload length, or -1 if `len` is none. */
int canbits_fd_dlc(uint8_t len);

#ifdef __cplusplus
}
#endif
#endif /* JACO2_CAN_CANBITS_H */
