/*
 * jaco2-node -- one JACO2 actuator node (the firmware core behind its
 * CANopen CiA 301/402 stack) on a Linux SocketCAN bus, on the reference plant.
 *
 *   jaco2-node --bus socketcan:vcan0 --id 3
 *
 * SIGINT/SIGTERM stop it cleanly; SIGUSR1 toggles an encoder failure of the
 * plant (to exercise faults from the outside). Exit status 0 after a clean
 * stop, 1 on bad arguments or when the bus cannot be opened.
 */
#define _GNU_SOURCE /* NOLINT(bugprone-reserved-identifier,cert-dcl37-c,cert-dcl51-cpp): POSIX and Linux APIs */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hal_socketcan.h"
#include "node_loop.h"

static volatile sig_atomic_t stop_req;
static volatile sig_atomic_t fault_toggle;

static void on_stop(int sig) { (void)sig; stop_req = 1; }
static void on_usr1(int sig) { (void)sig; fault_toggle = 1; }

static void usage(FILE *f, const char *prog)
{
    (void)fprintf(f,
            "Usage: %s --bus socketcan:IFNAME --id N [options]\n"
            "\n"
            "One JACO2 actuator node: the firmware core with its CANopen (CiA 301 + 402)\n"
            "stack, on a minimal board (no physics: the output accelerates with the\n"
            "commanded current).\n"
            "\n"
            "Options:\n"
            "  -b, --bus BUS      the bus: socketcan:IFNAME (vcan0, can0 ...)\n"
            "  -i, --id N         node ID: 1-6 joints 1-6, 7-9 fingers 1-3\n"
            "  -p, --pos DEG      start position of the output in degrees\n"
            "                     (default 180; fingers 0)\n"
            "  -t, --tick-us US   control period in microseconds (default %d, the build's;\n"
            "                     the core's control assumes it: another period only\n"
            "                     for runs without motion, e.g. many nodes on a slow host)\n"
            "  -v, --verbose      print state changes on stderr\n"
            "  -h, --help         this text\n"
            "\n"
            "Signals: SIGINT/SIGTERM stop cleanly; SIGUSR1 toggles an encoder failure.\n"
            "\n"
            "Examples:\n"
            "  %s --bus socketcan:vcan0 --id 2\n"
            "  %s -b socketcan:can0 -i 7 -p 5\n",
            prog, 1000000 / FW_CFG_TICK_HZ, prog, prog);
}

static uint32_t mono_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint32_t)((uint64_t)ts.tv_sec * 1000000u + (uint64_t)ts.tv_nsec / 1000u);
}

int main(int argc, char **argv)
{
    const char *bus = NULL;
    long id = -1;
    double pos_deg = NAN;
    long tick_us = 1000000 / FW_CFG_TICK_HZ;
    int verbose = 0;
    static const struct option opts[] = {
        {"bus", required_argument, NULL, 'b'}, {"id", required_argument, NULL, 'i'},
        {"pos", required_argument, NULL, 'p'}, {"tick-us", required_argument, NULL, 't'},
        {"verbose", no_argument, NULL, 'v'},   {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0}};
    int c;
    char *end;
    while ((c = getopt_long(argc, argv, "b:i:p:t:vh", opts, NULL)) != -1) {
        switch (c) {
        case 'b': bus = optarg; break;
        case 'i':
            id = strtol(optarg, &end, 10);
            if (*optarg == '\0' || *end != '\0' || id < 1 || id > 9) {
                (void)fprintf(stderr, "%s: bad node ID '%s' (1-9)\n", argv[0], optarg);
                return 1;
            }
            break;
        case 'p':
            pos_deg = strtod(optarg, &end);
            if (*optarg == '\0' || *end != '\0' || !isfinite(pos_deg)) {
                (void)fprintf(stderr, "%s: bad position '%s'\n", argv[0], optarg);
                return 1;
            }
            break;
        case 't':
            tick_us = strtol(optarg, &end, 10);
            if (*optarg == '\0' || *end != '\0' || tick_us < 100 || tick_us > 100000) {
                (void)fprintf(stderr, "%s: bad tick '%s' (100-100000 us)\n", argv[0], optarg);
                return 1;
            }
            break;
        case 'v': verbose = 1; break;
        case 'h': usage(stdout, argv[0]); return 0;
        default: usage(stderr, argv[0]); return 1;
        }
    }
    if (optind < argc) {
        (void)fprintf(stderr, "%s: unexpected argument '%s'\n", argv[0], argv[optind]);
        usage(stderr, argv[0]);
        return 1;
    }
    if (bus == NULL || id < 0) {
        (void)fprintf(stderr, "%s: --bus and --id are required\n", argv[0]);
        usage(stderr, argv[0]);
        return 1;
    }
    if (strncmp(bus, "socketcan:", 10) != 0 || bus[10] == '\0') {
        (void)fprintf(stderr, "%s: unsupported bus '%s' (socketcan:IFNAME)\n", argv[0], bus);
        return 1;
    }
    if (isnan(pos_deg)) {
        pos_deg = id >= 7 ? 0.0 : 180.0;
    }

    hal_socketcan_t can;
    if (hal_socketcan_open(&can, bus + 10) != 0) {
        return 1;   /* perror printed */
    }
    plant_t plant = {.on = false};
    fw_actuator_type_t type = FW_TYPE_BIG;
    (void)fw_config_node_type((uint8_t)id, &type); /* id checked above */
    sp_ref_plant_init(&plant.ref, type, pos_deg * 1000.0);
    fw_hal_t hal;
    hal_socketcan_fill(&hal, &can, &plant);

    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_stop;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sa.sa_handler = on_usr1;
    sigaction(SIGUSR1, &sa, NULL);

    /* One node loop (firmware/node): the socket's frames go into its RX
     * queue, its TX queue drains into the socket. */
    static fw_can_frame_t rx_buf[256], tx_buf[64];
    static node_loop_t loop;   /* one instance, owned here */
    node_loop_cfg_t lcfg = {.node_id = (uint8_t)id, .hal = &hal, .rx_buf = rx_buf,
                            .rx_cap = 256, .tx_buf = tx_buf, .tx_cap = 64};
    co_402_t *node = &loop.drive;
    if (node_loop_init(&loop, &lcfg, mono_us()) != CO_OK) {
        (void)fprintf(stderr, "%s: node %ld could not start\n", argv[0], id);
        hal_socketcan_close(&can);
        return 1;
    }
    if (verbose) {
        (void)fprintf(stderr, "jaco2-node %ld on %s: %s\n", id, bus + 10,
                co_402_state_name(co_402_state(node)));
    }
    struct timespec next;
    clock_gettime(CLOCK_MONOTONIC, &next);
    co_402_state_t last = co_402_state(node);
    unsigned long rx_errors = 0;
    while (!stop_req) {
        if (fault_toggle) {
            fault_toggle = 0;
            plant.encoder_fail = !plant.encoder_fail;
            if (verbose) {
                (void)fprintf(stderr, "jaco2-node %ld: encoder %s\n", id,
                        plant.encoder_fail ? "failing" : "back");
            }
        }
        sp_ref_plant_step(&plant.ref, plant.on ? plant.cmd_mA : 0, (double)tick_us * 1e-6);
        /* The socket reader: what fits in the RX queue (the rest waits in
         * the socket for the next period). */
        fw_can_frame_t f;
        int got = 0;
        while (node_loop_rx_free(&loop) > 0u && (got = hal.can_receive(hal.ctx, &f)) > 0) {
            (void)node_loop_rx(&loop, &f);
        }
        if (got < 0) {
            rx_errors++;
        }
        node_loop_step(&loop, mono_us());
        if (verbose && co_402_state(node) != last) {
            last = co_402_state(node);
            (void)fprintf(stderr, "jaco2-node %ld: %s\n", id, co_402_state_name(last));
        }
        next.tv_nsec += tick_us * 1000;
        while (next.tv_nsec >= 1000000000L) {
            next.tv_nsec -= 1000000000L;
            next.tv_sec++;
        }
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL) == EINTR && !stop_req) {
        }
    }
    fw_actuator_disable(&node->act);
    hal_socketcan_close(&can);
    if (verbose) {
        (void)fprintf(stderr,
                "jaco2-node %ld: stopped (tx failed %u, rx ignored %u, rx errors %lu, "
                "rx lost %u, tx lost %u)\n", id, loop.cnt.tx_failed, node->node.cnt.rx_ignored,
                rx_errors, canq_lost(&loop.rxq), canq_lost(&loop.txq));
    }
    return 0;
}
