/*
 * test_bus_proto.c -- the client side of the simulated bus's protocol
 * (firmware/can/canbus.c) against a fake bus that sends hand-made messages:
 * every length a message carries is checked against the bytes that came
 * and the frame's kind; a bad message is refused with its reason in
 * canbus_error() (or the answer of canbus_open()/canbus_ctl()) and counted
 * (canbus_refused()), nothing past it is read, and the connection goes on.
 * The fake bus is tests/can/fake_peer.c.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <linux/can/error.h>

#include "canbus.h"
#include "fake_peer.h"
#include "simbus_proto.h"
#include "unit.h"

/* What the fake bus sends after the hello (each message raw, its header's
 * len as given, so it may lie). */
struct raw {
    uint8_t type, flags;
    uint16_t len;   /* what the header says */
    size_t n;       /* the bytes that follow the header */
    uint8_t body[SBP_TEXT_MAX];
};

#define SCRIPT_MAX 6
struct script {
    int welcome; /* send a welcome first */
    int fd_bus;  /* the welcome says CAN FD */
    int nmsg;
    struct raw msg[SCRIPT_MAX];
};

static struct fake_peer peer;
static const char *spec = peer.spec, *path = peer.path;

/* The fake bus: answers one connection with the script, then waits for
 * the client to go. Returns its pid. */
static pid_t fake_bus(const struct script *sc)
{
    fake_peer_listen(&peer, "bus-proto");
    pid_t pid = fork();
    ck_assert_int_ge(pid, 0);
    if (pid == 0) {
        int c = fake_peer_accept(peer.listen_fd);
        if (c < 0 || (sc->welcome && fake_peer_welcome(c, sc->fd_bus) != 0))
            _exit(1);
        for (int i = 0; i < sc->nmsg; i++) {
            const struct raw *m = &sc->msg[i];
            if (fake_peer_send(c, m->type, m->flags, m->len, m->body, m->n) != 0)
                _exit(1);
        }
        uint8_t in[SBP_MSG_MAX];
        while (recv(c, in, sizeof(in), 0) > 0) {
        }
        _exit(0);
    }
    return pid;
}

/* The fake bus ends once the client has gone (after canbus_close()). */
static void fake_done(pid_t pid)
{
    int st = 0;
    ck_assert_int_eq(waitpid(pid, &st, 0), pid);
    ck_assert_msg(WIFEXITED(st) && WEXITSTATUS(st) == 0, "fake bus status %d", st);
    fake_peer_remove(&peer);
}

static void add_frame(struct script *sc, int fd, canid_t id, uint8_t len)
{
    struct raw *m = &sc->msg[sc->nmsg++];
    struct canfd_frame f;
    memset(&f, 0, sizeof(f));
    f.can_id = id;
    f.len = len;
    memset(f.data, 0xA5, sizeof(f.data));
    size_t size = fd ? CANFD_MTU : CAN_MTU;
    m->type = SBP_FRAME;
    m->flags = fd ? SBP_F_FD : 0;
    m->len = (uint16_t)size;
    m->n = size;
    memcpy(m->body, &f, size);
}

/* A text message saying `len` bytes follow, with n bytes of 'x' (no NUL). */
static void add_text(struct script *sc, uint8_t type, uint16_t len, size_t n)
{
    struct raw *m = &sc->msg[sc->nmsg++];
    m->type = type;
    m->len = len;
    m->n = n;
    memset(m->body, 'x', n);
}

/* A text message whose header says its true length. */
static void add_honest_text(struct script *sc, uint8_t type, const char *text)
{
    struct raw *m = &sc->msg[sc->nmsg++];
    m->type = type;
    m->n = strlen(text);
    m->len = (uint16_t)m->n;
    memcpy(m->body, text, m->n);
}

static struct script sc;
static char err[256];

/* Opens the fake bus, receives one frame: it must be the good one (id
 * 0x123) and the bad message before it refused with `why`. */
static void expect_refused_then_good(int fd_bus, const char *why)
{
    pid_t pid = fake_bus(&sc);
    canbus_t *b = canbus_open(spec, NULL, err, sizeof(err));
    ck_assert_msg(b != NULL, "open: %s", err);
    ck_assert_int_eq(canbus_fd_capable(b), fd_bus);
    struct canfd_frame f;
    struct canbus_meta m;
    int r = canbus_recv(b, &f, 5000, &m);
    ck_assert_int_eq(r, fd_bus ? CANFD_MTU : CAN_MTU);
    ck_assert_uint_eq(f.can_id, 0x123);
    ck_assert_uint_eq(f.len, fd_bus ? 12 : 2);
    ck_assert_msg(strstr(canbus_error(b), "malformed message from the bus refused") &&
                      strstr(canbus_error(b), why),
                  "error '%s' lacks '%s'", canbus_error(b), why);
    ck_assert_uint_eq(canbus_refused(b), 1); /* counted, once */
    canbus_close(b);
    fake_done(pid);
}

static void script_reset(int fd_bus)
{
    memset(&sc, 0, sizeof(sc));
    sc.welcome = 1;
    sc.fd_bus = fd_bus;
}

/* One bad message, then the good frame: each refused with its reason. */
static const struct bad_case {
    int fd_bus;         /* the bus carries CAN FD */
    int fd;             /* the bad one is an FD frame message */
    uint8_t len;        /* its data length */
    int text;           /* instead a message of `n` bytes of text ... */
    uint8_t type;       /* ... of this type */
    uint16_t says;      /* ... whose header says this many */
    size_t n;
    size_t cut;         /* a frame message with only this many bytes (0: whole) */
    const char *why;
} bad_cases[] = {
    {0, 0, 200, 0, 0, 0, 0, 0, "classic frame with 200 data bytes (at most 8)"},
    {0, 0, 9, 0, 0, 0, 0, 0, "classic frame with 9 data bytes (at most 8)"},
    {1, 1, 13, 0, 0, 0, 0, 0, "13 data bytes: not a DLC length"},
    {1, 1, 200, 0, 0, 0, 0, 0, "200 data bytes (at most 64)"},
    {0, 1, 8, 0, 0, 0, 0, 0, "CAN FD frame on a bus without CAN FD"},
    {0, 0, 0, 1, SBP_FRAME, 40, 40, 0, "classic frame message of 40 bytes, expected 16"},
    {0, 0, 8, 0, 0, 0, 0, 10, "says 16 bytes follow its header, 10 came"},
    /* the whole buffer full of text without a NUL, and a length of 0xFFFF:
     * printing by the header's length would read past the buffer */
    {0, 0, 0, 1, SBP_ERROR, 0xFFFF, SBP_TEXT_MAX, 0, "says 65535 bytes follow its header, 8192 came"},
    {0, 0, 0, 1, SBP_ERRSTATE, 12, 12, 0, "controller state message of 12 bytes, expected 16"},
};

START_TEST(bad_message_refused_then_the_good_frame)
{
    const struct bad_case *k = &bad_cases[_i];
    script_reset(k->fd_bus);
    if (k->text) {
        add_text(&sc, k->type, k->says, k->n);
    } else {
        add_frame(&sc, k->fd, 0x7FF, k->len);
        if (k->cut)
            sc.msg[0].n = k->cut;
    }
    add_frame(&sc, k->fd_bus, 0x123, k->fd_bus ? 12 : 2);
    expect_refused_then_good(k->fd_bus, k->why);
}
END_TEST

START_TEST(error_text_is_reported_with_its_own_length)
{
    script_reset(0);
    add_honest_text(&sc, SBP_ERROR, "frame refused: nope");
    add_frame(&sc, 0, 0x123, 2);
    pid_t pid = fake_bus(&sc);
    canbus_t *b = canbus_open(spec, NULL, err, sizeof(err));
    ck_assert_msg(b != NULL, "open: %s", err);
    struct canfd_frame f;
    ck_assert_int_eq(canbus_recv(b, &f, 5000, NULL), CAN_MTU);
    ck_assert_ptr_nonnull(strstr(canbus_error(b), "the bus refused: frame refused: nope"));
    ck_assert_uint_eq(canbus_refused(b), 0); /* an honest message is no malformed one */
    canbus_close(b);
    fake_done(pid);
}
END_TEST

START_TEST(refusal_at_connect_longer_than_received_is_not_read)
{
    memset(&sc, 0, sizeof(sc));
    add_text(&sc, SBP_ERROR, 0xFFFF, SBP_TEXT_MAX);
    pid_t pid = fake_bus(&sc);
    canbus_t *b = canbus_open(spec, NULL, err, sizeof(err));
    ck_assert_ptr_null(b);
    ck_assert_msg(strstr(err, "malformed message from the bus: message of type 8 says 65535 bytes"),
                  "error: %s", err);
    fake_done(pid);
}
END_TEST

START_TEST(welcome_with_a_lying_length_is_refused)
{
    memset(&sc, 0, sizeof(sc));
    add_text(&sc, SBP_WELCOME, 0xFFFF, sizeof(struct sbp_welcome));
    pid_t pid = fake_bus(&sc);
    ck_assert_ptr_null(canbus_open(spec, NULL, err, sizeof(err)));
    ck_assert_msg(strstr(err, "malformed message from the bus"), "error: %s", err);
    fake_done(pid);
}
END_TEST

START_TEST(ctl_reply_longer_than_received_is_not_read)
{
    script_reset(0);
    add_text(&sc, SBP_REPLY, 0xFFFF, SBP_TEXT_MAX);
    pid_t pid = fake_bus(&sc);
    char reply[256];
    ck_assert_int_eq(canbus_ctl(path, "load", reply, sizeof(reply)), -EPROTO);
    ck_assert_msg(strstr(reply, "malformed message from the bus: message of type 7 says 65535"),
                  "reply: %s", reply);
    fake_done(pid);
}
END_TEST

START_TEST(ctl_short_reply_is_not_an_error)
{
    script_reset(0);
    add_honest_text(&sc, SBP_REPLY, "ok");
    pid_t pid = fake_bus(&sc);
    char reply[256];
    ck_assert_int_eq(canbus_ctl(path, "load", reply, sizeof(reply)), 0);
    ck_assert_str_eq(reply, "ok");
    fake_done(pid);
}
END_TEST

static void add_errstate(struct script *k, uint32_t state, uint32_t tec, uint32_t rec,
                         uint32_t bus_offs)
{
    struct raw *m = &k->msg[k->nmsg++];
    struct sbp_errstate e = {.state = state, .tec = tec, .rec = rec, .bus_off_count = bus_offs};
    m->type = SBP_ERRSTATE;
    m->len = sizeof(e);
    m->n = sizeof(e);
    memcpy(m->body, &e, sizeof(e));
}

/* The bus's word on this client's controller: kept, read by
 * canbus_err_state(); never a frame; a state the protocol lacks refused. */
START_TEST(controller_state_from_the_bus_is_kept)
{
    script_reset(0);
    add_errstate(&sc, SBP_ERR_PASSIVE, 136, 3, 0);
    add_errstate(&sc, 7, 0, 0, 0);
    add_errstate(&sc, SBP_ERR_BUS_OFF, 256, 0, 1);
    add_frame(&sc, 0, 0x123, 2);
    pid_t pid = fake_bus(&sc);
    canbus_t *b = canbus_open(spec, NULL, err, sizeof(err));
    ck_assert_msg(b != NULL, "open: %s", err);
    struct canbus_errstate e;
    canbus_err_state(b, &e);
    ck_assert_int_eq(e.known, 0); /* the bus has not said yet */
    struct canfd_frame f;
    ck_assert_int_eq(canbus_recv(b, &f, 5000, NULL), CAN_MTU);
    ck_assert_uint_eq(f.can_id, 0x123);
    canbus_err_state(b, &e);
    ck_assert_int_eq(e.known, 1);
    ck_assert_int_eq(e.state, CANBUS_ERR_BUS_OFF);
    ck_assert_uint_eq(e.tec, 256);
    ck_assert_uint_eq(e.bus_off_count, 1);
    ck_assert_uint_eq(e.changes, 2);
    ck_assert_uint_eq(canbus_refused(b), 1);
    ck_assert_ptr_nonnull(strstr(canbus_error(b), "controller state 7 from the bus refused"));
    ck_assert_str_eq(canbus_err_state_name(e.state), "bus-off");
    canbus_close(b);
    fake_done(pid);
}
END_TEST

static struct can_frame err_frame(canid_t cls, uint8_t d1, uint8_t tec, uint8_t rec)
{
    struct can_frame f;
    memset(&f, 0, sizeof(f));
    f.can_id = CAN_ERR_FLAG | cls;
    f.len = CAN_ERR_DLC;
    f.data[1] = d1;
    f.data[6] = tec;
    f.data[7] = rec;
    return f;
}

/* SocketCAN's error frames (a vcan never makes them): passive, bus-off,
 * restarted, back to active; an ordinary frame is no error frame. */
START_TEST(socketcan_error_frames_give_the_state)
{
    struct canbus_errstate e;
    memset(&e, 0, sizeof(e));
    struct can_frame f = err_frame(0, 0, 0, 0);
    f.can_id = 0x123;
    ck_assert_int_eq(canbus_err_frame(&e, &f), 0);
    ck_assert_int_eq(e.known, 0);
    f = err_frame(CAN_ERR_CRTL | CAN_ERR_CNT, CAN_ERR_CRTL_TX_PASSIVE, 128, 2);
    ck_assert_int_eq(canbus_err_frame(&e, &f), 1);
    ck_assert_int_eq(e.state, CANBUS_ERR_PASSIVE);
    ck_assert_uint_eq(e.tec, 128);
    ck_assert_uint_eq(e.rec, 2);
    f = err_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_WARNING, 0, 0); /* a warning: no change */
    ck_assert_int_eq(canbus_err_frame(&e, &f), 1);
    ck_assert_int_eq(e.state, CANBUS_ERR_PASSIVE);
    f = err_frame(CAN_ERR_BUSOFF, 0, 0, 0);
    ck_assert_int_eq(canbus_err_frame(&e, &f), 1);
    ck_assert_int_eq(e.state, CANBUS_ERR_BUS_OFF);
    ck_assert_uint_eq(e.bus_off_count, 1);
    f = err_frame(CAN_ERR_RESTARTED, 0, 0, 0);
    ck_assert_int_eq(canbus_err_frame(&e, &f), 1);
    ck_assert_int_eq(e.state, CANBUS_ERR_ACTIVE);
    ck_assert_uint_eq(e.tec, 0);
    f = err_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_PASSIVE, 0, 0);
    ck_assert_int_eq(canbus_err_frame(&e, &f), 1);
    f = err_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_ACTIVE, 0, 0);
    ck_assert_int_eq(canbus_err_frame(&e, &f), 1);
    ck_assert_int_eq(e.state, CANBUS_ERR_ACTIVE);
    ck_assert_int_eq(e.known, 1);
    ck_assert_uint_eq(e.changes, 5); /* the warning changed nothing */
}
END_TEST

static Suite *bus_proto_suite(void)
{
    Suite *s = suite_create("bus_proto");
    TCase *t = tcase_create("proto");
    tcase_set_timeout(t, 30);
    tcase_add_loop_test(t, bad_message_refused_then_the_good_frame, 0,
                        (int)(sizeof(bad_cases) / sizeof(bad_cases[0])));
    tcase_add_test(t, error_text_is_reported_with_its_own_length);
    tcase_add_test(t, refusal_at_connect_longer_than_received_is_not_read);
    tcase_add_test(t, welcome_with_a_lying_length_is_refused);
    tcase_add_test(t, ctl_reply_longer_than_received_is_not_read);
    tcase_add_test(t, ctl_short_reply_is_not_an_error);
    tcase_add_test(t, controller_state_from_the_bus_is_kept);
    tcase_add_test(t, socketcan_error_frames_give_the_state);
    suite_add_tcase(s, t);
    return s;
}

UNIT_MAIN(bus_proto_suite)
