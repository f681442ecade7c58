/*
 * fuzz_canlog.c -- the CAN library's candump text (firmware/can/canlog.h):
 * any text through canlog_parse_frame(); a frame it accepts must write back
 * (canlog_frame) to a text that parses to the same frame, within
 * CANLOG_FRAME_MAX. Then the input's bytes as a frame through canlog_line()
 * with buffers of no room, room for the NUL only, half, exact and one to
 * spare: the same length returned, never a byte past the buffer, always
 * NUL-terminated when there is room for one, shorter than CANLOG_LINE_MAX.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "canlog.h"
#include "fuzz_input.h"

static void same_or_abort(const struct canfd_frame *a, const struct canfd_frame *b, int fd)
{
    if (a->can_id != b->can_id || a->len != b->len ||
        (fd && (a->flags & (CANFD_BRS | CANFD_ESI)) != (b->flags & (CANFD_BRS | CANFD_ESI)))) {
        fz_fail("a frame read back differs in identifier, length or flags");
    }
    if (!(a->can_id & CAN_RTR_FLAG) && memcmp(a->data, b->data, a->len) != 0) {
        fz_fail("a frame read back differs in its data");
    }
}

static void parse_text(const uint8_t *data, size_t size)
{
    char text[CANLOG_LINE_MAX * 2];
    size_t n = size < sizeof text - 1u ? size : sizeof text - 1u;
    memcpy(text, data, n);
    text[n] = '\0';
    struct canfd_frame f;
    memset(&f, 0, sizeof f);
    int r = canlog_parse_frame(text, &f);
    if (r != CAN_MTU && r != CANFD_MTU) {
        return;
    }
    const int fd = r == CANFD_MTU;
    if (f.len > (fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN)) {
        fz_fail("accepted a frame longer than its kind");
    }
    char back[CANLOG_FRAME_MAX];
    size_t len = canlog_frame(back, sizeof back, &f, fd);
    if (len >= sizeof back || back[len] != '\0') {
        fz_fail("canlog_frame wrote more than CANLOG_FRAME_MAX or no NUL");
    }
    struct canfd_frame g;
    memset(&g, 0, sizeof g);
    if (canlog_parse_frame(back, &g) != r) {
        fz_fail("what it wrote does not read back");
    }
    same_or_abort(&f, &g, fd);
}

static void write_lines(fz_in_t *in)
{
    struct canfd_frame f;
    memset(&f, 0, sizeof f);
    f.can_id = fz_u32(in);
    const int fd = fz_u8(in) & 1;
    f.len = (uint8_t)(fz_u8(in) % ((fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN) + 1u));
    f.flags = fz_u8(in);
    fz_bytes(in, f.data, sizeof f.data);
    uint64_t t = (uint64_t)fz_u32(in) * 1000003u;
    static char line[CANLOG_LINE_MAX + 16];
    const size_t full = canlog_line(line, sizeof line, t, "vcan0", &f, fd);
    if (full >= CANLOG_LINE_MAX) {
        fz_fail("longer than the library says a line can be");
    }
    /* no room, room for the NUL only, cut short, exact, one to spare */
    const size_t caps[] = {0u, 1u, full / 2u, full, full + 1u};
    for (size_t k = 0; k < sizeof caps / sizeof caps[0]; k++) {
        const size_t cap = caps[k];
        memset(line, 0x5A, sizeof line);
        if (canlog_line(line, cap, t, "vcan0", &f, fd) != full) {
            fz_fail("the length it needs depends on the room it had");
        }
        for (size_t i = cap; i < sizeof line; i++) {
            if (line[i] != 0x5A) {
                fz_fail("wrote past the buffer");
            }
        }
        if (cap > 0u && memchr(line, '\0', cap) == NULL) {
            fz_fail("not terminated");
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    parse_text(data, size);
    fz_in_t in = {data, size};
    write_lines(&in);
    return 0;
}
