/*
 * sdo_client.h -- CiA 301 SDO client: expedited and segmented, upload and
 * download, with toggle checks, timeouts and abort codes.
 *
 * One transfer at a time per client. The client does not own the bus: it sends
 * and waits for the server's answer through an SdoTransport (the Master), which
 * keeps dispatching every other frame (heartbeats, EMCY, PDOs) and running its
 * timers (SYNC, heartbeat) while the client waits. A transfer costs at most
 * one request/answer pair per 7 bytes; nothing is allocated.
 *
 * Failures come back as an SdoResult; when the client itself gives up
 * (timeout, toggle error, malformed answer, too little room) it sends the
 * matching abort code to the server first, as CiA 301 asks.
 */
#ifndef JACO2_CANOPEN_SDO_CLIENT_H
#define JACO2_CANOPEN_SDO_CLIENT_H

#include "bus.h"

#include <cstddef>
#include <cstdint>

namespace jaco2::canopen {

enum class SdoError : uint8_t {
    ok = 0,
    aborted,       /* the server sent an abort (abort_code says why) */
    timeout,       /* no answer in time; we sent abort 0x05040000 */
    toggle,        /* a segment came back with the wrong toggle; we sent 0x05030000 */
    malformed,     /* an answer with the wrong command/index/length; we sent 0x05040001 */
    overflow,      /* the value is larger than the buffer; we sent 0x05040005 */
    size_mismatch, /* upload: the bytes received differ from the size announced */
    bus,           /* the bus refused the request */
    bad_argument,  /* node 0 or > 127, empty download */
};

struct SdoResult {
    SdoError error = SdoError::ok;
    uint32_t abort_code = 0;   /* sent or received, 0 if none */
    bool ok() const { return error == SdoError::ok; }
};

const char *sdo_error_text(SdoError e);
/* "node 3 0x6041:00 upload: aborted by the node: 0x06020000 Object does not
 * exist in the object dictionary" into buf. */
void sdo_result_text(const SdoResult &r, uint8_t node, uint16_t index, uint8_t sub,
                     bool upload, char *buf, size_t cap);

class SdoTransport {
public:
    virtual ~SdoTransport() = default;
    virtual BusStatus sdo_send(const can_frame &f) = 0;
    /* Waits up to timeout_us for the next frame on 0x580 + node; dispatches
     * every other frame meanwhile. False on timeout. */
    virtual bool sdo_wait(uint8_t node, can_frame &out, int64_t timeout_us) = 0;
};

class SdoClient {
public:
    explicit SdoClient(SdoTransport &t, int64_t timeout_us = 200000) : t_(t), timeout_us_(timeout_us) {}

    void set_timeout_us(int64_t us) { timeout_us_ = us; }
    int64_t timeout_us() const { return timeout_us_; }

    /* Reads an object into buf (cap bytes); len gets the size received. */
    SdoResult upload(uint8_t node, uint16_t index, uint8_t sub, uint8_t *buf, size_t cap,
                     size_t &len);
    /* Writes len bytes: expedited up to 4 bytes, segmented above. */
    SdoResult download(uint8_t node, uint16_t index, uint8_t sub, const uint8_t *data,
                       size_t len);

    /* Typed helpers (little-endian, exact sizes). */
    SdoResult read_u32(uint8_t node, uint16_t index, uint8_t sub, uint32_t &v);
    SdoResult read_u16(uint8_t node, uint16_t index, uint8_t sub, uint16_t &v);
    SdoResult read_u8(uint8_t node, uint16_t index, uint8_t sub, uint8_t &v);
    SdoResult read_i32(uint8_t node, uint16_t index, uint8_t sub, int32_t &v);
    SdoResult read_i16(uint8_t node, uint16_t index, uint8_t sub, int16_t &v);
    SdoResult write_u32(uint8_t node, uint16_t index, uint8_t sub, uint32_t v);
    SdoResult write_u16(uint8_t node, uint16_t index, uint8_t sub, uint16_t v);
    SdoResult write_u8(uint8_t node, uint16_t index, uint8_t sub, uint8_t v);
    SdoResult write_i32(uint8_t node, uint16_t index, uint8_t sub, int32_t v);
    SdoResult write_i8(uint8_t node, uint16_t index, uint8_t sub, int8_t v);

    /* Counters. */
    uint32_t transfers() const { return transfers_; }
    uint32_t failures() const { return failures_; }

private:
    SdoResult fail(uint8_t node, uint16_t index, uint8_t sub, SdoError e, uint32_t code);
    SdoResult read_exact(uint8_t node, uint16_t index, uint8_t sub, uint8_t *buf, size_t n);
    bool wait(uint8_t node, can_frame &f);

    SdoTransport &t_;
    int64_t timeout_us_;
    uint32_t transfers_ = 0, failures_ = 0;
};

}  // namespace jaco2::canopen

#endif
