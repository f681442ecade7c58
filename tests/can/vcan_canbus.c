/*
 * vcan_canbus: the CAN library (firmware/can/canbus.h) on a real vcan bus,
 * where only a real SocketCAN shows it: each received frame's time
 * (canbus_meta.time_ns) is the kernel's, when the frame reached the socket,
 * not when a late reader got to it -- so a log written by a loaded process
 * (jaco2-sim -L, in a qemu guest) keeps the times the frames were on the bus.
 *
 *   tests/vcan/run.sh build/tests/vcan_canbus
 *
 * Prints one line per check and "vcan_canbus: N passed, N failed"; exit 1
 * when a check failed.
 */
#define _GNU_SOURCE
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "canbus.h"

static int n_pass, n_fail;

static void check(int ok, const char *what)
{
    ok ? n_pass++ : n_fail++;
    printf("%s %s\n", ok ? "ok  " : "FAIL", what);
}

static uint64_t realtime_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

static void sleep_ms(long ms)
{
    struct timespec ts = {.tv_sec = ms / 1000, .tv_nsec = (ms % 1000) * 1000000L};
    while (nanosleep(&ts, &ts) != 0) {
    }
}

#define FRAMES 3
#define LATE_MS 300 /* how long the reader waits before it reads */

int main(void)
{
    setvbuf(stdout, NULL, _IOLBF, 0);
    char err[256];
    struct canbus_opts o = {.name = "vcan_canbus"};
    canbus_t *tx = canbus_open("socketcan:vcan0", &o, err, sizeof err);
    canbus_t *rx = tx ? canbus_open("socketcan:vcan0", &o, err, sizeof err) : NULL;
    if (!tx || !rx) {
        printf("FAIL socketcan:vcan0: %s\nvcan_canbus: 0 passed, 1 failed\n", err);
        return 1;
    }
    uint64_t before[FRAMES], after[FRAMES];
    for (int k = 0; k < FRAMES; k++) {
        struct can_frame f = {.can_id = 0x123, .len = 1, .data = {(uint8_t)k}};
        before[k] = realtime_ns();
        int r = canbus_send(tx, &f, sizeof f);
        after[k] = realtime_ns();
        if (r < 0) {
            printf("FAIL send: %s\n", canbus_error(tx));
            n_fail++;
        }
        sleep_ms(50);
    }
    sleep_ms(LATE_MS); /* a reader that comes late */
    uint64_t read_at = realtime_ns();
    int in_time = 0, in_order = 1;
    uint64_t last = 0, worst_late = 0;
    for (int k = 0; k < FRAMES; k++) {
        struct canfd_frame f;
        struct canbus_meta m;
        int r = canbus_recv(rx, &f, 3000, &m);
        if (r <= CANBUS_TICK || f.data[0] != k) {
            printf("FAIL frame %d not received in order (%d: %s)\n", k, r,
                   r < 0 ? canbus_error(rx) : "");
            n_fail++;
            break;
        }
        /* the kernel stamps the frame on its way to the socket: within the
         * send, give or take the clock's step */
        if (m.time_ns + 1000000u >= before[k] && m.time_ns <= after[k] + 1000000u)
            in_time++;
        if (m.time_ns > after[k] && m.time_ns - after[k] > worst_late)
            worst_late = m.time_ns - after[k];
        in_order = in_order && m.time_ns >= last;
        last = m.time_ns;
    }
    char what[256];
    snprintf(what, sizeof what,
             "each frame's time is when it was sent, not when it was read %d ms later "
             "(%d of %d within their send, worst %.3f ms after it)",
             LATE_MS, in_time, FRAMES, (double)worst_late / 1e6);
    check(in_time == FRAMES, what);
    check(in_order && last < read_at, "the times go up and are all before the read");
    canbus_close(rx);
    canbus_close(tx);
    printf("vcan_canbus: %d passed, %d failed\n", n_pass, n_fail);
    return n_fail ? 1 : 0;
}
