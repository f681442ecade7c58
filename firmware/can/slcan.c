/* slcan.c -- see slcan.h. */
#include "slcan.h"

#define SLCAN_STD_ID_MAX 0x7FFu
#define SLCAN_EXT_ID_MAX 0x1FFFFFFFu

static const char hex_digit[16] = {'0', '1', '2', '3', '4', '5', '6', '7',
                                   '8', '9', 'A', 'B', 'C', 'D', 'E', 'F'};

/* The value of one hex digit, or -1. */
static int hex_value(char c)
{
    if (c >= '0' && c <= '9') {
        return c - '0';
    }
    if (c >= 'A' && c <= 'F') {
        return c - 'A' + 10;
    }
    if (c >= 'a' && c <= 'f') {
        return c - 'a' + 10;
    }
    return -1;
}

/* n hex digits of s as a number; false when one is not a hex digit. */
static bool hex_field(const char *s, size_t n, uint32_t *out)
{
    uint32_t v = 0;
    for (size_t i = 0; i < n; i++) {
        int d = hex_value(s[i]);
        if (d < 0) {
            return false;
        }
        v = (v << 4) | (uint32_t)d;
    }
    *out = v;
    return true;
}

static void put_hex(char *out, uint32_t v, size_t digits)
{
    for (size_t i = 0; i < digits; i++) {
        out[digits - 1u - i] = hex_digit[v & 0xFu];
        v >>= 4;
    }
}

size_t slcan_encode(const fw_can_frame_t *f, char *out, size_t cap)
{
    const bool ext = (f->flags & FW_CAN_FLAG_EXT) != 0u;
    const bool rtr = (f->flags & FW_CAN_FLAG_RTR) != 0u;
    if ((f->flags & (FW_CAN_FLAG_FD | FW_CAN_FLAG_ERR)) != 0u || f->len > FW_CAN_CLASSIC_MAX_LEN ||
        f->id > (ext ? SLCAN_EXT_ID_MAX : SLCAN_STD_ID_MAX)) {
        return 0;
    }
    const size_t id_digits = ext ? 8u : 3u;
    const size_t n = 1u + id_digits + 1u + (rtr ? 0u : 2u * f->len) + 1u;
    if (cap < n) {
        return 0;
    }
    static const char kind[2][2] = {{'t', 'T'}, {'r', 'R'}}; /* [rtr][ext] */
    out[0] = kind[rtr ? 1 : 0][ext ? 1 : 0];
    put_hex(&out[1], f->id, id_digits);
    out[1u + id_digits] = (char)('0' + f->len);
    size_t k = 2u + id_digits;
    if (!rtr) {
        for (size_t i = 0; i < f->len; i++) {
            put_hex(&out[k], f->data[i], 2u);
            k += 2u;
        }
    }
    out[k] = '\r';
    return n;
}

slcan_parse_result_t slcan_parse(const char *line, size_t len, fw_can_frame_t *f)
{
    if (len == 0u) {
        return SLCAN_NOT_FRAME;
    }
    const char kind = line[0];
    if (kind != 't' && kind != 'T' && kind != 'r' && kind != 'R') {
        return SLCAN_NOT_FRAME;
    }
    const bool ext = kind == 'T' || kind == 'R';
    const bool rtr = kind == 'r' || kind == 'R';
    const size_t id_digits = ext ? 8u : 3u;
    uint32_t id = 0;
    uint32_t dlc = 0;
    if (len < 2u + id_digits || !hex_field(&line[1], id_digits, &id) ||
        id > (ext ? SLCAN_EXT_ID_MAX : SLCAN_STD_ID_MAX) ||
        line[1u + id_digits] < '0' || line[1u + id_digits] > '8') {
        return SLCAN_BAD;
    }
    dlc = (uint32_t)(line[1u + id_digits] - '0');
    const size_t data_digits = rtr ? 0u : 2u * dlc;
    if (len != 2u + id_digits + data_digits) {
        return SLCAN_BAD;
    }
    uint8_t data[FW_CAN_CLASSIC_MAX_LEN];
    for (size_t i = 0; i < (rtr ? 0u : dlc); i++) {
        uint32_t b = 0;
        if (!hex_field(&line[2u + id_digits + 2u * i], 2u, &b)) {
            return SLCAN_BAD;
        }
        data[i] = (uint8_t)b;
    }
    f->id = id;
    f->flags = (uint8_t)((ext ? FW_CAN_FLAG_EXT : 0u) | (rtr ? FW_CAN_FLAG_RTR : 0u));
    f->len = (uint8_t)dlc;
    for (size_t i = 0; i < (rtr ? 0u : dlc); i++) {
        f->data[i] = data[i];
    }
    return SLCAN_FRAME;
}

void slcan_rx_init(slcan_rx_t *rx)
{
    rx->len = 0;
    rx->overflow = false;
    rx->done = false;
}

slcan_rx_result_t slcan_rx_byte(slcan_rx_t *rx, uint8_t byte)
{
    if (rx->done) { /* the byte after a complete line starts the next one */
        rx->len = 0;
        rx->done = false;
    }
    if (byte == '\r' || byte == '\n') {
        rx->done = true;
        rx->line[rx->len] = '\0';
        if (rx->overflow) {
            rx->overflow = false;
            return SLCAN_RX_TOO_LONG;
        }
        return SLCAN_RX_LINE;
    }
    if (rx->len + 1u >= sizeof rx->line) {
        rx->overflow = true; /* the rest of the line is dropped, its end answered */
        return SLCAN_RX_MORE;
    }
    rx->line[rx->len++] = (char)byte;
    return SLCAN_RX_MORE;
}

void slcan_adapter_init(slcan_adapter_t *a, uint16_t version, const char serial[4])
{
    a->open = false;
    a->listen_only = false;
    a->bitrate = 8;
    a->flags = 0;
    a->version = version;
    for (size_t i = 0; i < 4u; i++) {
        a->serial[i] = serial[i];
    }
    a->refused = 0;
}

/* The answer to a command that is not a frame; true when it is accepted. */
static bool adapter_command(slcan_adapter_t *a, const char *line, size_t len, char *reply,
                            size_t *n)
{
    uint32_t v = 0;
    switch (len == 0u ? '\0' : line[0]) {
    case '\0':
        return true; /* an empty line: just '\r' */
    case 'O':
    case 'L':
        if (len != 1u || a->open) {
            return false;
        }
        a->open = true;
        a->listen_only = line[0] == 'L';
        return true;
    case 'C':
        if (len != 1u) {
            return false;
        }
        a->open = false; /* closing a closed channel is harmless */
        a->listen_only = false;
        return true;
    case 'S':
        if (len != 2u || a->open || line[1] < '0' || line[1] > '8') {
            return false;
        }
        a->bitrate = (uint8_t)(line[1] - '0');
        return true;
    case 's':
        if (len != 5u || a->open || !hex_field(&line[1], 4u, &v)) {
            return false;
        }
        a->bitrate = 0xFFu;
        return true;
    case 'V':
        reply[0] = 'V';
        put_hex(&reply[1], ((a->version >> 8) / 10u) << 4 | (a->version >> 8) % 10u, 2u);
        put_hex(&reply[3], ((a->version & 0xFFu) / 10u) << 4 | (a->version & 0xFFu) % 10u, 2u);
        *n = 5;
        return len == 1u;
    case 'N':
        reply[0] = 'N';
        for (size_t i = 0; i < 4u; i++) {
            reply[1u + i] = a->serial[i];
        }
        *n = 5;
        return len == 1u;
    case 'F':
        reply[0] = 'F';
        put_hex(&reply[1], a->flags, 2u);
        a->flags = 0;
        *n = 3;
        return len == 1u;
    default:
        return false;
    }
}

bool slcan_adapter_line(slcan_adapter_t *a, const char *line, size_t len, fw_can_frame_t *f,
                        char reply[8], size_t *reply_len)
{
    size_t n = 0;
    bool frame = false;
    bool ok = false;
    switch (slcan_parse(line, len, f)) {
    case SLCAN_FRAME:
        ok = a->open && !a->listen_only;
        if (ok) {
            reply[n++] = (f->flags & FW_CAN_FLAG_EXT) != 0u ? 'Z' : 'z';
            frame = true;
        }
        break;
    case SLCAN_NOT_FRAME:
        ok = adapter_command(a, line, len, reply, &n);
        break;
    case SLCAN_BAD:
    default:
        break;
    }
    if (!ok) {
        a->refused++;
        reply[0] = '\a';
        *reply_len = 1;
        return false;
    }
    reply[n++] = '\r';
    *reply_len = n;
    return frame;
}
