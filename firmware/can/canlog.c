/*
 * canlog.c -- can-utils style frame text (canlog.h).
 */
#include "canlog.h"

#include <ctype.h>
#include <errno.h>
#include <inttypes.h>
#include <stdio.h>
#include <string.h>

#include "canbits.h"

static const char HEX[] = "0123456789ABCDEF";

size_t canlog_frame(char *buf, size_t n, const struct canfd_frame *f, int fd)
{
    char tmp[CANLOG_FRAME_MAX];
    size_t o = 0;
    uint32_t id = f->can_id;
    if (id & CAN_EFF_FLAG)
        o += (size_t)snprintf(tmp, sizeof(tmp), "%08" PRIX32 "#", id & CAN_EFF_MASK);
    else
        o += (size_t)snprintf(tmp, sizeof(tmp), "%03" PRIX32 "#", id & CAN_SFF_MASK);
    uint8_t len = f->len;
    if (fd) {
        if (len > CANFD_MAX_DLEN)
            len = CANFD_MAX_DLEN;
        tmp[o++] = '#';
        tmp[o++] = HEX[f->flags & 0xFu];
    } else {
        if (len > CAN_MAX_DLEN)
            len = CAN_MAX_DLEN;
        if (id & CAN_RTR_FLAG) {
            tmp[o++] = 'R';
            if (len > 0)
                tmp[o++] = HEX[len];
            len = 0;
        }
    }
    for (unsigned i = 0; i < len; i++) {
        tmp[o++] = HEX[f->data[i] >> 4];
        tmp[o++] = HEX[f->data[i] & 0xFu];
    }
    tmp[o] = '\0';
    if (n > 0) {
        size_t c = o < n - 1 ? o : n - 1;
        memcpy(buf, tmp, c);
        buf[c] = '\0';
    }
    return o;
}

size_t canlog_line(char *buf, size_t n, uint64_t t_ns, const char *ifname,
                   const struct canfd_frame *f, int fd)
{
    char fr[CANLOG_FRAME_MAX];
    canlog_frame(fr, sizeof(fr), f, fd);
    int r = snprintf(buf, n, "(%" PRIu64 ".%06" PRIu64 ") %s %s\n",
                     t_ns / 1000000000u, (t_ns % 1000000000u) / 1000u, ifname, fr);
    return r < 0 ? 0 : (size_t)r;
}

static int hexval(char c)
{
    if (c >= '0' && c <= '9')
        return c - '0';
    c = (char)toupper((unsigned char)c);
    if (c >= 'A' && c <= 'F')
        return c - 'A' + 10;
    return -1;
}

int canlog_parse_frame(const char *s, struct canfd_frame *f)
{
    memset(f, 0, sizeof(*f));
    const char *h = strchr(s, '#');
    if (!h)
        return -EINVAL;
    size_t idlen = (size_t)(h - s);
    if (idlen != 3 && idlen != 8)
        return -EINVAL;
    uint32_t id = 0;
    for (size_t i = 0; i < idlen; i++) {
        int v = hexval(s[i]);
        if (v < 0)
            return -EINVAL;
        id = id << 4 | (uint32_t)v;
    }
    if (idlen == 3) {
        if (id > CAN_SFF_MASK)
            return -EINVAL;
    } else {
        if (id > CAN_EFF_MASK)
            return -EINVAL;
        id |= CAN_EFF_FLAG;
    }
    const char *p = h + 1;
    int fd = 0;
    unsigned max = CAN_MAX_DLEN;
    if (*p == '#') {
        int v = hexval(p[1]);
        if (v < 0)
            return -EINVAL;
        f->flags = (uint8_t)v;
        fd = 1;
        max = CANFD_MAX_DLEN;
        p += 2;
    } else if (*p == 'R' || *p == 'r') {
        id |= CAN_RTR_FLAG;
        p++;
        if (*p) {
            int v = hexval(*p);
            if (v < 0 || v > CAN_MAX_DLEN || p[1])
                return -EINVAL;
            f->len = (uint8_t)v;
        }
        f->can_id = id;
        return CAN_MTU;
    }
    unsigned len = 0;
    while (*p && *p != '\n') {
        if (*p == '.') { /* can-utils allows dots between bytes */
            p++;
            continue;
        }
        int a = hexval(p[0]), b = p[1] ? hexval(p[1]) : -1;
        if (a < 0 || b < 0 || len >= max)
            return -EINVAL;
        f->data[len++] = (uint8_t)(a << 4 | b);
        p += 2;
    }
    f->can_id = id;
    f->len = (uint8_t)len;
    if (fd && canbits_fd_dlc(f->len) < 0)
        return -EINVAL;
    return fd ? CANFD_MTU : CAN_MTU;
}
