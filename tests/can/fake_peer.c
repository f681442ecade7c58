/* fake_peer.c -- a fake simulated bus for the CAN library's suites (fake_peer.h). */
#define _GNU_SOURCE
#include "fake_peer.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include "simbus_proto.h"
#include "unit.h"

void fake_peer_listen(struct fake_peer *p, const char *tag)
{
    memset(p, 0, sizeof(*p));
    snprintf(p->dir, sizeof(p->dir), "/tmp/%s.XXXXXX", tag);
    ck_assert_ptr_nonnull(mkdtemp(p->dir));
    snprintf(p->path, sizeof(p->path), "%s/bus.sock", p->dir);
    snprintf(p->spec, sizeof(p->spec), "sim:%s", p->path);
    p->listen_fd = socket(AF_UNIX, SOCK_SEQPACKET, 0);
    ck_assert_int_ge(p->listen_fd, 0);
    struct sockaddr_un a;
    memset(&a, 0, sizeof(a));
    a.sun_family = AF_UNIX;
    strncpy(a.sun_path, p->path, sizeof(a.sun_path) - 1);
    ck_assert_int_eq(bind(p->listen_fd, (struct sockaddr *)&a, sizeof(a)), 0);
    ck_assert_int_eq(listen(p->listen_fd, 1), 0);
}

int fake_peer_accept(int listen_fd)
{
    uint8_t in[SBP_MSG_MAX];
    int c = accept(listen_fd, NULL, NULL);
    if (c < 0)
        return -1;
    if (recv(c, in, sizeof(in), 0) <= 0) {
        close(c);
        return -1;
    }
    return c;
}

int fake_peer_send(int fd, uint8_t type, uint8_t flags, uint16_t len, const void *body, size_t n)
{
    static uint8_t buf[SBP_MSG_MAX];
    struct sbp_hdr h;
    if (n > SBP_TEXT_MAX)
        return -1;
    memset(&h, 0, sizeof(h));
    h.type = type;
    h.flags = flags;
    h.len = len;
    memcpy(buf, &h, sizeof(h));
    if (n)
        memcpy(buf + sizeof(h), body, n);
    return send(fd, buf, sizeof(h) + n, MSG_NOSIGNAL) == (ssize_t)(sizeof(h) + n) ? 0 : -1;
}

int fake_peer_welcome(int fd, int fd_bus)
{
    struct sbp_welcome w;
    memset(&w, 0, sizeof(w));
    w.version = SBP_VERSION;
    w.client_id = 3;
    w.fd = fd_bus ? 1u : 0u;
    w.bitrate = 1000000;
    return fake_peer_send(fd, SBP_WELCOME, 0, sizeof(w), &w, sizeof(w));
}

void fake_peer_remove(struct fake_peer *p)
{
    if (p->listen_fd >= 0)
        close(p->listen_fd);
    p->listen_fd = -1;
    unlink(p->path);
    rmdir(p->dir);
}
