/* sdo_client.cpp -- CiA 301 SDO client (expedited + segmented). */
#include "sdo_client.h"

#include "protocol.h"

#include <cstdio>
#include <cstring>

namespace jaco2::canopen {

namespace {

can_frame request(uint8_t node, uint8_t cmd, uint16_t index, uint8_t sub)
{
    can_frame f{};
    f.can_id = kCobSdoRx + node;
    f.can_dlc = 8;
    f.data[0] = cmd;
    put_le(&f.data[1], index, 2);
    f.data[3] = sub;
    return f;
}

bool same_mux(const can_frame &f, uint16_t index, uint8_t sub)
{
    return get_le(&f.data[1], 2) == index && f.data[3] == sub;
}

uint8_t cs_of(const can_frame &f) { return static_cast<uint8_t>(f.data[0] >> 5); }

}  // namespace

can_frame sdo_expedited_request(uint8_t node, const SdoOp &op)
{
    if (op.upload) return request(node, kSdoCcsUploadInitiate << 5, op.index, op.sub);
    const unsigned n = op.size >= 1 && op.size <= 4 ? op.size : 4u;
    can_frame f = request(node, static_cast<uint8_t>((kSdoCcsDownloadInitiate << 5) |
                                                     ((4u - n) << 2) | 0x03u),
                          op.index, op.sub);
    put_le(&f.data[4], op.value, n);
    return f;
}

can_frame sdo_abort_frame(uint8_t node, uint16_t index, uint8_t sub, uint32_t code)
{
    can_frame a = request(node, static_cast<uint8_t>(kSdoCsAbort << 5), index, sub);
    put_le(&a.data[4], code, 4);
    return a;
}

SdoResult sdo_expedited_answer(const can_frame &f, SdoOp &op)
{
    SdoResult r;
    if (f.can_dlc != 8) {
        r.error = SdoError::malformed;
        r.abort_code = abort::command;
        return r;
    }
    if (cs_of(f) == kSdoCsAbort) {
        r.error = SdoError::aborted;
        r.abort_code = get_le(&f.data[4], 4);
        return r;
    }
    const uint8_t want = op.upload ? kSdoScsUploadInitiate : kSdoScsDownloadInitiate;
    if (cs_of(f) != want || !same_mux(f, op.index, op.sub)) {
        r.error = SdoError::malformed;
        r.abort_code = abort::command;
        return r;
    }
    if (!op.upload) return r;
    if ((f.data[0] & 0x02) == 0) {   /* segmented: not an expedited-sized object */
        r.error = SdoError::size_mismatch;
        r.abort_code = abort::type_len;
        return r;
    }
    const unsigned n = (f.data[0] & 0x01) ? 4u - ((f.data[0] >> 2) & 0x03u) : 4u;
    if (n != op.size) {
        r.error = SdoError::size_mismatch;
        return r;
    }
    op.value = get_le(&f.data[4], n);
    return r;
}

const char *sdo_error_text(SdoError e)
{
    switch (e) {
    case SdoError::ok: return "ok";
    case SdoError::aborted: return "aborted by the node";
    case SdoError::timeout: return "no answer (timeout)";
    case SdoError::toggle: return "toggle bit not alternated";
    case SdoError::malformed: return "malformed answer";
    case SdoError::overflow: return "value larger than the buffer";
    case SdoError::size_mismatch: return "size received differs from size announced";
    case SdoError::bus: return "bus refused the request";
    case SdoError::bad_argument: return "bad argument";
    }
    return "?";
}

void sdo_result_text(const SdoResult &r, uint8_t node, uint16_t index, uint8_t sub, bool upload,
                     char *buf, size_t cap)
{
    if (r.abort_code != 0)
        std::snprintf(buf, cap, "node %u 0x%04X:%02X %s: %s: 0x%08X %s", node, index, sub,
                      upload ? "upload" : "download", sdo_error_text(r.error),
                      static_cast<unsigned>(r.abort_code), sdo_abort_text(r.abort_code));
    else
        std::snprintf(buf, cap, "node %u 0x%04X:%02X %s: %s", node, index, sub,
                      upload ? "upload" : "download", sdo_error_text(r.error));
}

SdoResult SdoClient::fail(uint8_t node, uint16_t index, uint8_t sub, SdoError e, uint32_t code)
{
    failures_++;
    if (e != SdoError::aborted && e != SdoError::bus && e != SdoError::bad_argument && code != 0) {
        can_frame a = request(node, static_cast<uint8_t>(kSdoCsAbort << 5), index, sub);
        put_le(&a.data[4], code, 4);
        (void)t_.sdo_send(a);
    }
    SdoResult r;
    r.error = e;
    r.abort_code = code;
    return r;
}

bool SdoClient::wait(uint8_t node, can_frame &f)
{
    if (!t_.sdo_wait(node, f, timeout_us_)) return false;
    return true;
}

SdoResult SdoClient::upload(uint8_t node, uint16_t index, uint8_t sub, uint8_t *buf, size_t cap,
                            size_t &len)
{
    len = 0;
    if (node == 0 || node > kMaxNodeId) return fail(node, index, sub, SdoError::bad_argument, 0);
    transfers_++;
    if (t_.sdo_send(request(node, kSdoCcsUploadInitiate << 5, index, sub)) != BusStatus::ok)
        return fail(node, index, sub, SdoError::bus, 0);
    can_frame f{};
    if (!wait(node, f)) return fail(node, index, sub, SdoError::timeout, abort::timeout);
    if (f.can_dlc != 8) return fail(node, index, sub, SdoError::malformed, abort::command);
    if (cs_of(f) == kSdoCsAbort) {
        SdoResult r;
        r.error = SdoError::aborted;
        r.abort_code = get_le(&f.data[4], 4);
        failures_++;
        return r;
    }
    if (cs_of(f) != kSdoScsUploadInitiate || !same_mux(f, index, sub))
        return fail(node, index, sub, SdoError::malformed, abort::command);

    const bool expedited = (f.data[0] & 0x02) != 0;
    const bool sized = (f.data[0] & 0x01) != 0;
    if (expedited) {
        size_t n = sized ? 4u - ((f.data[0] >> 2) & 0x03u) : 4u;
        if (n > cap) return fail(node, index, sub, SdoError::overflow, abort::out_of_memory);
        std::memcpy(buf, &f.data[4], n);
        len = n;
        return SdoResult{};
    }
    const size_t announced = sized ? get_le(&f.data[4], 4) : 0;
    if (sized && announced > cap)
        return fail(node, index, sub, SdoError::overflow, abort::out_of_memory);

    uint8_t toggle = 0;
    for (;;) {
        can_frame req = request(node, static_cast<uint8_t>((kSdoCcsUploadSegment << 5) | (toggle << 4)),
                                0, 0);
        std::memset(&req.data[1], 0, 7);
        if (t_.sdo_send(req) != BusStatus::ok) return fail(node, index, sub, SdoError::bus, 0);
        if (!wait(node, f)) return fail(node, index, sub, SdoError::timeout, abort::timeout);
        if (f.can_dlc != 8) return fail(node, index, sub, SdoError::malformed, abort::command);
        if (cs_of(f) == kSdoCsAbort) {
            SdoResult r;
            r.error = SdoError::aborted;
            r.abort_code = get_le(&f.data[4], 4);
            failures_++;
            return r;
        }
        if (cs_of(f) != kSdoScsUploadSegment)
            return fail(node, index, sub, SdoError::malformed, abort::command);
        if (((f.data[0] >> 4) & 1u) != toggle)
            return fail(node, index, sub, SdoError::toggle, abort::toggle);
        size_t n = 7u - ((f.data[0] >> 1) & 0x07u);
        if (len + n > cap) return fail(node, index, sub, SdoError::overflow, abort::out_of_memory);
        std::memcpy(buf + len, &f.data[1], n);
        len += n;
        if (f.data[0] & 0x01) break;
        toggle ^= 1u;
    }
    if (sized && len != announced) {
        SdoResult r;
        r.error = SdoError::size_mismatch;
        failures_++;
        return r;
    }
    return SdoResult{};
}

SdoResult SdoClient::download(uint8_t node, uint16_t index, uint8_t sub, const uint8_t *data,
                              size_t len)
{
    if (node == 0 || node > kMaxNodeId || len == 0)
        return fail(node, index, sub, SdoError::bad_argument, 0);
    transfers_++;
    can_frame req{};
    if (len <= 4) {
        req = request(node, static_cast<uint8_t>((kSdoCcsDownloadInitiate << 5) |
                                                 ((4u - len) << 2) | 0x03u),
                      index, sub);
        std::memcpy(&req.data[4], data, len);
    } else {
        req = request(node, static_cast<uint8_t>((kSdoCcsDownloadInitiate << 5) | 0x01u), index,
                      sub);
        put_le(&req.data[4], static_cast<uint32_t>(len), 4);
    }
    if (t_.sdo_send(req) != BusStatus::ok) return fail(node, index, sub, SdoError::bus, 0);
    can_frame f{};
    if (!wait(node, f)) return fail(node, index, sub, SdoError::timeout, abort::timeout);
    if (f.can_dlc != 8) return fail(node, index, sub, SdoError::malformed, abort::command);
    if (cs_of(f) == kSdoCsAbort) {
        SdoResult r;
        r.error = SdoError::aborted;
        r.abort_code = get_le(&f.data[4], 4);
        failures_++;
        return r;
    }
    if (cs_of(f) != kSdoScsDownloadInitiate || !same_mux(f, index, sub))
        return fail(node, index, sub, SdoError::malformed, abort::command);
    if (len <= 4) return SdoResult{};

    uint8_t toggle = 0;
    size_t off = 0;
    while (off < len) {
        size_t n = len - off < 7 ? len - off : 7;
        bool last = off + n == len;
        can_frame seg{};
        seg.can_id = kCobSdoRx + node;
        seg.can_dlc = 8;
        seg.data[0] = static_cast<uint8_t>((static_cast<unsigned>(toggle) << 4) |
                                           (static_cast<unsigned>(7u - n) << 1) |
                                           (last ? 1u : 0u));   /* ccs 0 */
        std::memcpy(&seg.data[1], data + off, n);
        if (t_.sdo_send(seg) != BusStatus::ok) return fail(node, index, sub, SdoError::bus, 0);
        if (!wait(node, f)) return fail(node, index, sub, SdoError::timeout, abort::timeout);
        if (f.can_dlc != 8) return fail(node, index, sub, SdoError::malformed, abort::command);
        if (cs_of(f) == kSdoCsAbort) {
            SdoResult r;
            r.error = SdoError::aborted;
            r.abort_code = get_le(&f.data[4], 4);
            failures_++;
            return r;
        }
        if (cs_of(f) != kSdoScsDownloadSegment)
            return fail(node, index, sub, SdoError::malformed, abort::command);
        if (((f.data[0] >> 4) & 1u) != toggle)
            return fail(node, index, sub, SdoError::toggle, abort::toggle);
        off += n;
        toggle ^= 1u;
    }
    return SdoResult{};
}

SdoResult SdoClient::read_exact(uint8_t node, uint16_t index, uint8_t sub, uint8_t *buf, size_t n)
{
    uint8_t tmp[8] = {};
    size_t len = 0;
    SdoResult r = upload(node, index, sub, tmp, sizeof tmp, len);
    if (!r.ok()) return r;
    if (len != n) {
        r.error = SdoError::size_mismatch;
        failures_++;
        return r;
    }
    std::memcpy(buf, tmp, n);
    return r;
}

SdoResult SdoClient::read_u32(uint8_t node, uint16_t index, uint8_t sub, uint32_t &v)
{
    uint8_t b[4];
    SdoResult r = read_exact(node, index, sub, b, 4);
    if (r.ok()) v = get_le(b, 4);
    return r;
}
SdoResult SdoClient::read_u16(uint8_t node, uint16_t index, uint8_t sub, uint16_t &v)
{
    uint8_t b[2];
    SdoResult r = read_exact(node, index, sub, b, 2);
    if (r.ok()) v = static_cast<uint16_t>(get_le(b, 2));
    return r;
}
SdoResult SdoClient::read_u8(uint8_t node, uint16_t index, uint8_t sub, uint8_t &v)
{
    uint8_t b[1];
    SdoResult r = read_exact(node, index, sub, b, 1);
    if (r.ok()) v = b[0];
    return r;
}
SdoResult SdoClient::read_i32(uint8_t node, uint16_t index, uint8_t sub, int32_t &v)
{
    uint32_t u = 0;
    SdoResult r = read_u32(node, index, sub, u);
    if (r.ok()) v = static_cast<int32_t>(u);
    return r;
}
SdoResult SdoClient::read_i16(uint8_t node, uint16_t index, uint8_t sub, int16_t &v)
{
    uint16_t u = 0;
    SdoResult r = read_u16(node, index, sub, u);
    if (r.ok()) v = static_cast<int16_t>(u);
    return r;
}
SdoResult SdoClient::write_u32(uint8_t node, uint16_t index, uint8_t sub, uint32_t v)
{
    uint8_t b[4];
    put_le(b, v, 4);
    return download(node, index, sub, b, 4);
}
SdoResult SdoClient::write_u16(uint8_t node, uint16_t index, uint8_t sub, uint16_t v)
{
    uint8_t b[2];
    put_le(b, v, 2);
    return download(node, index, sub, b, 2);
}
SdoResult SdoClient::write_u8(uint8_t node, uint16_t index, uint8_t sub, uint8_t v)
{
    return download(node, index, sub, &v, 1);
}
SdoResult SdoClient::write_i32(uint8_t node, uint16_t index, uint8_t sub, int32_t v)
{
    return write_u32(node, index, sub, static_cast<uint32_t>(v));
}
SdoResult SdoClient::write_i8(uint8_t node, uint16_t index, uint8_t sub, int8_t v)
{
    return write_u8(node, index, sub, static_cast<uint8_t>(v));
}

}  // namespace jaco2::canopen
