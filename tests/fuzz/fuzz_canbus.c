/*
 * fuzz_canbus.c -- the CAN library's client of the simulated bus
 * (firmware/can/canbus.c) against a bus that says what the input says: the
 * input's welcome (or any message in its place), then any messages (type,
 * flags, the length the header claims and the bytes that really follow, up
 * to SBP_MSG_MAX), then the end of the connection. The client opens the bus
 * (canbus_open) and reads until the bus is gone (canbus_recv), with a
 * canbus_done() between frames on a lockstep bus. A second part parses the
 * input as bus specs (canbus_spec_parse).
 *
 * The fake bus is a thread of this process serving a listening socket, both
 * made once (LLVMFuzzerInitialize) and kept from input to input: one
 * connection per input (canbus_open's own), no fork. The thread waits in
 * accept() for the input's client and sends what the input says in one
 * system call (sendmmsg).
 *
 * Checks, beside the sanitizers (fz_fail otherwise): a frame handed over is
 * one the bus may carry (classic <= 8 bytes; FD only on an FD bus, a DLC
 * length); the error text (canbus_error, the err of canbus_open and
 * canbus_spec_parse) is terminated within its buffer.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <pthread.h>
#include <semaphore.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include "canbus.h"
#include "fuzz_input.h"
#include "simbus_proto.h"

static char spec[160];
static int listener = -1;
static sem_t done; /* the bus thread is through with the input */
static const uint8_t *script;
static size_t script_n;
static int welcome_fd; /* what the input's welcome said */

/* What the bus sends on one connection: the welcome (or anything in its
 * place) and up to 64 messages, each in a buffer of its own, sent at once. */
#define FZ_MSGS 65
static uint8_t out_buf[FZ_MSGS][SBP_MSG_MAX];
static struct iovec out_iov[FZ_MSGS];
static unsigned out_n;

static void out_add(size_t len)
{
    out_iov[out_n].iov_base = out_buf[out_n];
    out_iov[out_n].iov_len = len;
    out_n++;
}

/* One message from the input: type, flags, claimed length, then the bytes. */
static void send_message(fz_in_t *in)
{
    uint8_t *buf = out_buf[out_n];
    struct sbp_hdr h;
    memset(&h, 0, sizeof h);
    h.type = (uint8_t)(1u + fz_pick(in, 10u));
    h.flags = fz_u8(in);
    h.len = fz_u16(in);
    h.epoch = fz_u8(in);
    h.time_ns = fz_u32(in);
    h.from = fz_u8(in);
    size_t n = fz_pick(in, 4u) == 0u ? h.len : fz_u16(in); /* honest, or not */
    if (n > SBP_TEXT_MAX) {
        n = SBP_TEXT_MAX;
    }
    if (h.type == SBP_FRAME && fz_pick(in, 2u) == 0u) { /* a frame of the right size */
        h.len = (uint16_t)(h.flags & SBP_F_FD ? CANFD_MTU : CAN_MTU);
        n = h.len;
    }
    memcpy(buf, &h, sizeof h);
    fz_bytes(in, buf + sizeof h, n);
    out_add(sizeof h + n);
}

static void send_welcome(fz_in_t *in)
{
    struct {
        struct sbp_hdr h;
        struct sbp_welcome w;
    } m;
    memset(&m, 0, sizeof m);
    m.h.type = SBP_WELCOME;
    m.h.len = sizeof m.w;
    m.w.version = fz_pick(in, 8u) ? SBP_VERSION : fz_u32(in);
    m.w.client_id = fz_u8(in);
    m.w.lockstep = fz_u8(in) & 1u;
    m.w.fd = fz_u8(in) & 1u;
    m.w.bitrate = 1000000u;
    welcome_fd = (int)m.w.fd;
    memcpy(out_buf[out_n], &m, sizeof m);
    out_add(sizeof m);
}

/* Every message out_buf holds, as the bus would send them: one packet each
 * (up to what the socket takes; the rest when the client has read some). */
static void send_all(int c)
{
    struct mmsghdr mm[FZ_MSGS];
    memset(mm, 0, sizeof mm);
    for (unsigned k = 0; k < out_n; k++) {
        mm[k].msg_hdr.msg_iov = &out_iov[k];
        mm[k].msg_hdr.msg_iovlen = 1;
    }
    unsigned sent = 0;
    while (sent < out_n) {
        int r = sendmmsg(c, mm + sent, out_n - sent, MSG_NOSIGNAL);
        if (r <= 0) {
            if (r < 0 && errno == EINTR) {
                continue;
            }
            break; /* the client is gone */
        }
        sent += (unsigned)r;
    }
}

/* sem_wait to the end: libFuzzer's timer (SIGALRM, -timeout) interrupts it,
 * and an input that returned while the bus thread still read it was a
 * use-after-free of the input (found by make fuzz on a loaded machine) */
static void wait_for(sem_t *s)
{
    while (sem_wait(s) != 0 && errno == EINTR) {
    }
}

static void *bus_thread(void *arg)
{
    (void)arg;
    for (;;) {
        int c = accept(listener, NULL, NULL); /* the input's client (canbus_open) */
        if (c < 0) {
            continue; /* EINTR (libFuzzer's timer) */
        }
        uint8_t hello[SBP_MSG_MAX];
        fz_in_t in = {script, script_n};
        out_n = 0;
        if (recv(c, hello, sizeof hello, 0) > 0) {
            if (fz_pick(&in, 8u) != 0u) {
                send_welcome(&in);
            }
            unsigned k = 0;
            while (fz_more(&in) && k++ < 64u) {
                send_message(&in);
            }
            send_all(c);
        }
        (void)shutdown(c, SHUT_WR);
        while (recv(c, hello, sizeof hello, 0) > 0) {
        }
        (void)close(c);
        (void)sem_post(&done);
    }
    return NULL;
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    static char dir[] = "/tmp/fuzz-canbus.XXXXXX";
    if (mkdtemp(dir) == NULL) {
        fz_fail("mkdtemp");
    }
    struct sockaddr_un a;
    memset(&a, 0, sizeof a);
    a.sun_family = AF_UNIX;
    (void)snprintf(a.sun_path, sizeof a.sun_path, "%s/bus.sock", dir);
    (void)snprintf(spec, sizeof spec, "sim:%s", a.sun_path);
    listener = socket(AF_UNIX, SOCK_SEQPACKET, 0);
    if (listener < 0 || bind(listener, (struct sockaddr *)&a, sizeof a) != 0 ||
        listen(listener, 4) != 0) {
        fz_fail("the fake bus's socket");
    }
    (void)sem_init(&done, 0, 0);
    pthread_t t;
    if (pthread_create(&t, NULL, bus_thread, NULL) != 0) {
        fz_fail("the fake bus's thread");
    }
    (void)pthread_detach(t);
    return 0;
}

static void terminated(const char *s, size_t cap, const char *what)
{
    if (memchr(s, '\0', cap) == NULL) {
        fz_fail(what);
    }
}

static int fd_len_ok(uint8_t len)
{
    static const uint8_t ok[] = {12, 16, 20, 24, 32, 48, 64};
    if (len <= 8u) {
        return 1;
    }
    return memchr(ok, len, sizeof ok) != NULL;
}

static void client(void)
{
    char err[256];
    memset(err, 'x', sizeof err);
    canbus_t *bus = canbus_open(spec, NULL, err, sizeof err);
    if (bus == NULL) {
        terminated(err, sizeof err, "canbus_open's error text not terminated");
        return;
    }
    for (int k = 0; k < 256; k++) {
        struct canfd_frame f;
        struct canbus_meta meta;
        int r = canbus_recv(bus, &f, 2000, &meta);
        if (r < 0 || r == 0) {
            break; /* the bus went away (or refused what it sent) */
        }
        if (r == CAN_MTU && f.len > CAN_MAX_DLEN) {
            fz_fail("a classic frame longer than 8 bytes handed over");
        }
        if (r == CANFD_MTU && (!canbus_fd_capable(bus) || !welcome_fd || !fd_len_ok(f.len))) {
            fz_fail("an FD frame handed over that this bus cannot carry");
        }
        if (r != CAN_MTU && r != CANFD_MTU && r != CANBUS_TICK) {
            fz_fail("canbus_recv returned an unknown size");
        }
        if (canbus_is_lockstep(bus)) {
            (void)canbus_done(bus, canbus_time_ns(bus) + 1000000u);
        }
    }
    (void)strlen(canbus_error(bus)); /* unterminated: ASan reports the read past it */
    canbus_close(bus);
}

static void specs(const uint8_t *data, size_t size)
{
    char text[512];
    size_t n = size < sizeof text - 1u ? size : sizeof text - 1u;
    memcpy(text, data, n);
    text[n] = '\0';
    struct canbus_spec out;
    char err[128];
    memset(err, 'x', sizeof err);
    if (canbus_spec_parse(text, &out, err, sizeof err) != 0) {
        terminated(err, sizeof err, "canbus_spec_parse's error text not terminated");
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    script = data;
    script_n = size;
    client(); /* canbus_open connects: the thread takes the input (script) from there */
    wait_for(&done);
    specs(data, size);
    return 0;
}
