/*
 * test_bus_pipe.c -- canbus_open_pipe() (firmware/can/canbus.h): a client
 * of the simulated bus through an in-process pipe instead of a socket, as
 * jaco2-sim --one-process's nodes are. The other end is a fake bus here:
 * it records the messages the client sends and hands it the ones queued
 * for it, so each check sees the protocol's bytes themselves.
 */
#include <errno.h>
#include <string.h>

#include "canbus.h"
#include "simbus_proto.h"
#include "unit.h"

#define FAKE_MAX 8

/* The fake bus's end of the pipe. */
struct fake {
    int nsent;
    uint8_t sent[FAKE_MAX][SBP_MSG_MAX];
    size_t sent_len[FAKE_MAX];
    int nq, qhead;
    uint8_t q[FAKE_MAX][SBP_MSG_MAX];
    size_t q_len[FAKE_MAX];
    int welcome;   /* answer a hello with a welcome (else with an error) */
    int closed;
    int gone;      /* the bus is gone: -EPIPE */
};

static struct fake fk;

static void queue(uint8_t type, uint64_t t, const void *body, size_t len, uint8_t flags)
{
    struct sbp_hdr h;
    memset(&h, 0, sizeof(h));
    h.type = type;
    h.flags = flags;
    h.len = (uint16_t)len;
    h.time_ns = t;
    memcpy(fk.q[fk.nq], &h, sizeof(h));
    if (len)
        memcpy(fk.q[fk.nq] + sizeof(h), body, len);
    fk.q_len[fk.nq++] = sizeof(h) + len;
}

static int fake_send(void *ctx, const void *msg, size_t len)
{
    ck_assert_ptr_eq(ctx, &fk);
    ck_assert_int_lt(fk.nsent, FAKE_MAX);
    memcpy(fk.sent[fk.nsent], msg, len);
    fk.sent_len[fk.nsent++] = len;
    struct sbp_hdr h;
    memcpy(&h, msg, sizeof(h));
    if (h.type == SBP_HELLO && fk.welcome) {
        struct sbp_welcome w;
        memset(&w, 0, sizeof(w));
        w.version = SBP_VERSION;
        w.client_id = 5;
        w.lockstep = 1;
        w.time_ns = 3000000;
        queue(SBP_WELCOME, w.time_ns, &w, sizeof(w), 0);
    } else if (h.type == SBP_HELLO) {
        queue(SBP_ERROR, 0, "bus full", 8, 0);
    }
    return 0;
}

static int fake_recv(void *ctx, void *buf, size_t cap)
{
    (void)ctx;
    if (fk.gone)
        return -EPIPE;
    if (fk.qhead == fk.nq)
        return 0;
    size_t n = fk.q_len[fk.qhead] < cap ? fk.q_len[fk.qhead] : cap;
    memcpy(buf, fk.q[fk.qhead++], n);
    return (int)n;
}

static void fake_close(void *ctx)
{
    (void)ctx;
    fk.closed++;
}

static const struct canbus_pipe pipe_end = {&fk, fake_send, fake_recv, fake_close};

static canbus_t *open_node(char *err, size_t errlen)
{
    memset(&fk, 0, sizeof(fk));
    fk.welcome = 1;
    struct canbus_opts o = {.name = "node4", .lockstep = CANBUS_LS_WAKE_AT_T};
    return canbus_open_pipe(&pipe_end, &o, err, errlen);
}

static struct sbp_hdr sent_hdr(int i)
{
    struct sbp_hdr h;
    memcpy(&h, fk.sent[i], sizeof(h));
    return h;
}

START_TEST(hello_through_the_pipe_and_the_welcome_taken)
{
    char err[256] = "";
    canbus_t *b = open_node(err, sizeof(err));
    ck_assert_msg(b != NULL, "%s", err);
    ck_assert_int_eq(fk.nsent, 1);
    struct sbp_hdr h = sent_hdr(0);
    ck_assert_int_eq(h.type, SBP_HELLO);
    struct sbp_hello hello;
    memcpy(&hello, fk.sent[0] + sizeof(h), sizeof(hello));
    ck_assert_str_eq(hello.name, "node4");
    ck_assert_uint_eq(hello.lockstep, CANBUS_LS_WAKE_AT_T);
    ck_assert_int_eq(canbus_kind(b), CANBUS_SIM);
    ck_assert_int_eq(canbus_fd(b), -1);
    ck_assert_int_eq(canbus_is_lockstep(b), 1);
    ck_assert_uint_eq(canbus_client_id(b), 5);
    ck_assert_uint_eq(canbus_time_ns(b), 3000000);
    canbus_close(b);
    ck_assert_int_eq(fk.closed, 1);
}
END_TEST

START_TEST(frames_and_done_go_out_as_messages)
{
    char err[256] = "";
    canbus_t *b = open_node(err, sizeof(err));
    ck_assert_ptr_nonnull(b);
    struct can_frame f;
    memset(&f, 0, sizeof(f));
    f.can_id = 0x184;
    f.len = 2;
    f.data[0] = 0x37;
    ck_assert_int_eq(canbus_send(b, &f, CAN_MTU), 0);
    ck_assert_int_eq(canbus_done(b, 4000000), 0);
    ck_assert_int_eq(fk.nsent, 3);
    struct sbp_hdr h = sent_hdr(1);
    ck_assert_int_eq(h.type, SBP_FRAME);
    ck_assert_uint_eq(h.len, CAN_MTU);
    struct can_frame got;
    memcpy(&got, fk.sent[1] + sizeof(h), sizeof(got));
    ck_assert_uint_eq(got.can_id, 0x184);
    ck_assert_uint_eq(got.data[0], 0x37);
    h = sent_hdr(2);
    ck_assert_int_eq(h.type, SBP_DONE);
    ck_assert_uint_eq(h.time_ns, 4000000);
    /* a frame the bus cannot carry never reaches the pipe */
    f.len = 9;
    ck_assert_int_eq(canbus_send(b, &f, CAN_MTU), -EINVAL);
    ck_assert_int_eq(fk.nsent, 3);
    canbus_close(b);
}
END_TEST

START_TEST(what_waits_is_read_in_order_and_an_empty_pipe_never_blocks)
{
    char err[256] = "";
    canbus_t *b = open_node(err, sizeof(err));
    ck_assert_ptr_nonnull(b);
    struct canfd_frame out;
    struct canbus_meta meta;
    /* nothing waits: 0 at once, even with a timeout (no descriptor to wait on) */
    ck_assert_int_eq(canbus_recv(b, &out, 0, &meta), 0);
    ck_assert_int_eq(canbus_recv(b, &out, 1000, &meta), 0);
    struct can_frame f;
    memset(&f, 0, sizeof(f));
    f.can_id = 0x080;
    queue(SBP_FRAME, 3500000, &f, CAN_MTU, 0);
    queue(SBP_TICK, 4000000, NULL, 0, 0);
    ck_assert_int_eq(canbus_recv(b, &out, 0, &meta), (int)CAN_MTU);
    ck_assert_uint_eq(out.can_id, 0x080);
    ck_assert_uint_eq(meta.time_ns, 3500000);
    ck_assert_int_eq(canbus_recv(b, &out, 0, &meta), CANBUS_TICK);
    ck_assert_uint_eq(meta.time_ns, 4000000);
    ck_assert_uint_eq(canbus_time_ns(b), 4000000);
    ck_assert_int_eq(canbus_recv(b, &out, 0, &meta), 0);
    /* a malformed message is refused and counted, as from a socket */
    queue(SBP_FRAME, 4000000, &f, 3, 0);
    ck_assert_int_eq(canbus_recv(b, &out, 0, &meta), 0);
    ck_assert_uint_eq(canbus_refused(b), 1);
    fk.gone = 1;
    ck_assert_int_eq(canbus_recv(b, &out, 0, &meta), -EPIPE);
    ck_assert_ptr_nonnull(strstr(canbus_error(b), "the bus went away"));
    canbus_close(b);
}
END_TEST

START_TEST(a_refused_hello_names_the_reason)
{
    memset(&fk, 0, sizeof(fk));
    char err[256] = "";
    struct canbus_opts o = {.name = "node4"};
    ck_assert_ptr_null(canbus_open_pipe(&pipe_end, &o, err, sizeof(err)));
    ck_assert_msg(strstr(err, "refused: bus full") != NULL, "%s", err);
    ck_assert_int_eq(fk.closed, 0); /* never joined */
    ck_assert_ptr_null(canbus_open_pipe(NULL, &o, err, sizeof(err)));
    ck_assert_msg(strstr(err, "no pipe") != NULL, "%s", err);
}
END_TEST

START_TEST(wake_filters_go_to_the_bus_of_a_wake_on_rx_participant_only)
{
    const struct can_filter wf[2] = {{0x580, 0x780}, {0x700, 0x780}};
    char err[256] = "";
    canbus_t *b = open_node(err, sizeof(err)); /* WAKE_AT_T: woken by no frame anyway */
    ck_assert_ptr_nonnull(b);
    ck_assert_int_eq(canbus_set_wake_filters(b, wf, 2), 0);
    ck_assert_int_eq(fk.nsent, 1); /* the hello only */
    canbus_close(b);

    memset(&fk, 0, sizeof(fk));
    fk.welcome = 1;
    struct canbus_opts o = {.name = "host", .lockstep = CANBUS_LS_WAKE_ON_RX};
    b = canbus_open_pipe(&pipe_end, &o, err, sizeof(err));
    ck_assert_msg(b != NULL, "%s", err);
    ck_assert_int_eq(canbus_set_wake_filters(b, wf, 2), 0);
    ck_assert_int_eq(fk.nsent, 2);
    struct sbp_hdr h = sent_hdr(1);
    ck_assert_int_eq(h.type, SBP_WAKE_FILTER);
    ck_assert_uint_eq(h.len, sizeof(wf));
    ck_assert_int_eq(memcmp(fk.sent[1] + sizeof(h), wf, sizeof(wf)), 0);
    ck_assert_int_eq(canbus_set_wake_filters(b, wf, CANBUS_FILTER_MAX + 1), -EINVAL);
    ck_assert_msg(strstr(canbus_error(b), "wake filters, at most") != NULL, "%s", canbus_error(b));
    ck_assert_int_eq(fk.nsent, 2);
    canbus_close(b);
}
END_TEST

static Suite *bus_pipe_suite(void)
{
    Suite *s = suite_create("bus_pipe");
    TCase *t = tcase_create("pipe");
    tcase_add_test(t, hello_through_the_pipe_and_the_welcome_taken);
    tcase_add_test(t, frames_and_done_go_out_as_messages);
    tcase_add_test(t, what_waits_is_read_in_order_and_an_empty_pipe_never_blocks);
    tcase_add_test(t, a_refused_hello_names_the_reason);
    tcase_add_test(t, wake_filters_go_to_the_bus_of_a_wake_on_rx_participant_only);
    suite_add_tcase(s, t);
    return s;
}

UNIT_MAIN(bus_pipe_suite)
