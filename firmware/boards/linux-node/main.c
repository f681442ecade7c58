/*
 * jaco2-node -- one JACO2 actuator node (the firmware core behind its
 * CANopen CiA 301/402 stack) on a Linux SocketCAN bus, on the reference plant.
 *
 *   jaco2-node --bus socketcan:vcan0 --id 3
 *   jaco2-node --bus sim:/tmp/jaco2.bus --id 3   (the simulated bus, real time)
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
#include <poll.h>
#include <time.h>
#include <unistd.h>

#include "file_store.h"
#include "hal_socketcan.h"
#include "node_loop.h"

static volatile sig_atomic_t stop_req;
static volatile sig_atomic_t fault_toggle;

static void on_stop(int sig) { (void)sig; stop_req = 1; }
static void on_usr1(int sig) { (void)sig; fault_toggle = 1; }

static void usage(FILE *f, const char *prog)
{
    (void)fprintf(f,
            "Usage: %s --bus BUS --id N [options]\n"
            "\n"
            "One JACO2 actuator node: the firmware core with its CANopen (CiA 301 + 402)\n"
            "stack, on a minimal board (no physics: the output accelerates with the\n"
            "commanded current).\n"
            "\n"
            "Options:\n"
            "  -b, --bus BUS      the bus: socketcan:IFNAME (vcan0, can0 ...),\n"
            "                     socketcan-fd:IFNAME (the same, PDOs as CAN FD frames),\n"
            "                     or sim:PATH (the simulated bus; one node of a mixed arm,\n"
            "                     docs/porting.md)\n"
            "  -i, --id N         node ID: 1-6 joints 1-6, 7-9 fingers 1-3\n"
            "  -p, --pos DEG      start position of the output in degrees\n"
            "                     (default 180; fingers 0)\n"
            "  -t, --tick-us US   control period in microseconds (default %d, the build's;\n"
            "                     the core's control assumes it: another period only\n"
            "                     for runs without motion, e.g. many nodes on a slow host)\n"
            "  -s, --store FILE   parameter storage (0x1010 save, 0x1011 restore: the torque\n"
            "                     zero and the accelerometer calibration) in FILE, kept\n"
            "                     across restarts (default: none, 0x1010 answers 0x08000020)\n"
            "  -z, --torque-offset MNM  the torque sensor reads MNM at rest (default 0)\n"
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

/* What the command line asks for. */
struct node_args {
    const char *bus;
    long id;
    double pos_deg;
    long tick_us;
    int verbose;
    const char *store;
    long torque_offset;
};

/* The command line into a: -1 to go on, else the exit status. */
static int parse_args(int argc, char **argv, struct node_args *a)
{
    static const struct option opts[] = {
        {"bus", required_argument, NULL, 'b'}, {"id", required_argument, NULL, 'i'},
        {"pos", required_argument, NULL, 'p'}, {"tick-us", required_argument, NULL, 't'},
        {"verbose", no_argument, NULL, 'v'},   {"help", no_argument, NULL, 'h'},
        {"store", required_argument, NULL, 's'}, {"torque-offset", required_argument, NULL, 'z'},
        {NULL, 0, NULL, 0}};
    int c;
    char *end;
    while ((c = getopt_long(argc, argv, "b:i:p:t:s:z:vh", opts, NULL)) != -1) {
        switch (c) {
        case 'b': a->bus = optarg; break;
        case 'i':
            a->id = strtol(optarg, &end, 10);
            if (*optarg == '\0' || *end != '\0' || a->id < 1 || a->id > 9) {
                (void)fprintf(stderr, "%s: bad node ID '%s' (1-9)\n", argv[0], optarg);
                return 1;
            }
            break;
        case 'p':
            a->pos_deg = strtod(optarg, &end);
            if (*optarg == '\0' || *end != '\0' || !isfinite(a->pos_deg)) {
                (void)fprintf(stderr, "%s: bad position '%s'\n", argv[0], optarg);
                return 1;
            }
            break;
        case 't':
            a->tick_us = strtol(optarg, &end, 10);
            if (*optarg == '\0' || *end != '\0' || a->tick_us < 100 || a->tick_us > 100000) {
                (void)fprintf(stderr, "%s: bad tick '%s' (100-100000 us)\n", argv[0], optarg);
                return 1;
            }
            break;
        case 's': a->store = optarg; break;
        case 'z':
            a->torque_offset = strtol(optarg, &end, 10);
            if (*optarg == '\0' || *end != '\0' || a->torque_offset < -100000 ||
                a->torque_offset > 100000) {
                (void)fprintf(stderr, "%s: bad torque offset '%s' (-100000..100000 mNm)\n", argv[0],
                              optarg);
                return 1;
            }
            break;
        case 'v': a->verbose = 1; break;
        case 'h': usage(stdout, argv[0]); return 0;
        default: usage(stderr, argv[0]); return 1;
        }
    }
    if (optind < argc) {
        (void)fprintf(stderr, "%s: unexpected argument '%s'\n", argv[0], argv[optind]);
        usage(stderr, argv[0]);
        return 1;
    }
    if (a->bus == NULL || a->id < 0) {
        (void)fprintf(stderr, "%s: --bus and --id are required\n", argv[0]);
        usage(stderr, argv[0]);
        return 1;
    }
    struct canbus_spec spec;
    char why[256];
    if (canbus_spec_parse(a->bus, &spec, why, sizeof why) != 0) {
        (void)fprintf(stderr, "%s: %s\n", argv[0], why);
        return 1;
    }
    if (isnan(a->pos_deg)) {
        a->pos_deg = a->id >= 7 ? 0.0 : 180.0;
    }
    return -1;
}

/* --store: the HAL's storage (one per process, as a board has one flash). */
static nvstore_t store;
static fw_err_t store_read(void *ctx, uint32_t off, void *buf, size_t len)
{
    (void)ctx;
    return nvstore_read(&store, off, buf, len);
}
static fw_err_t store_write(void *ctx, uint32_t off, const void *buf, size_t len)
{
    (void)ctx;
    return nvstore_write(&store, off, buf, len);
}

/* The socket reader: what fits in the RX queue (the rest waits in the socket
 * for the next period). A failed read is counted. */
static void read_socket(node_loop_t *loop, const fw_hal_t *hal, unsigned long *rx_errors)
{
    fw_can_frame_t f;
    int got = 0;
    while (node_loop_rx_free(loop) > 0u && (got = hal->can_receive(hal->ctx, &f)) > 0) {
        (void)node_loop_rx(loop, &f);
    }
    if (got < 0) {
        (*rx_errors)++;
    }
}

/* Waits for the next period's start (next += tick), answering what comes in
 * meanwhile at once (node_loop_service: a SYNC's TPDOs go out on
 * reception): the bus's descriptor polled up to the absolute deadline. */
static void wait_period(struct timespec *next, long tick_us, uint32_t t_us, node_loop_t *loop,
                        const fw_hal_t *hal, int fd, unsigned long *rx_errors)
{
    next->tv_nsec += tick_us * 1000;
    while (next->tv_nsec >= 1000000000L) {
        next->tv_nsec -= 1000000000L;
        next->tv_sec++;
    }
    while (!stop_req) {
        struct timespec now;
        clock_gettime(CLOCK_MONOTONIC, &now);
        int64_t left_ns = ((int64_t)next->tv_sec - (int64_t)now.tv_sec) * 1000000000 +
                          (next->tv_nsec - now.tv_nsec);
        if (left_ns <= 0) {
            return;
        }
        if (fd < 0) {
            (void)clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, next, NULL);
            continue;
        }
        struct pollfd p = {.fd = fd, .events = POLLIN};
        struct timespec left = {.tv_sec = (time_t)(left_ns / 1000000000),
                                .tv_nsec = (long)(left_ns % 1000000000)};
        if (ppoll(&p, 1, &left, NULL) > 0) {
            read_socket(loop, hal, rx_errors);
            node_loop_service(loop, t_us);
        }
    }
}

/* The node on its socket until a signal stops it. Its clock is its tick
 * count (t_us, from t0_us), as an MCU's timer: the plant steps one period a
 * tick, so the core must see one period a tick too. (With the wall clock, a
 * late period's catch-up ticks, microseconds apart, read a whole period of
 * motion as a velocity a hundred times too high: bursts at the current cap
 * while holding, 0.2 deg of chatter under qemu.) */
static void run(const struct node_args *a, node_loop_t *loop, const fw_hal_t *hal, sp_ref_stage_t *plant,
                int fd, uint32_t t0_us)
{
    co_402_t *node = &loop->drive;
    struct timespec next;
    clock_gettime(CLOCK_MONOTONIC, &next);
    uint32_t t_us = t0_us;
    co_402_state_t last = co_402_state(node);
    unsigned long rx_errors = 0;
    while (!stop_req) {
        if (fault_toggle) {
            fault_toggle = 0;
            plant->encoder_fail = !plant->encoder_fail;
            if (a->verbose) {
                (void)fprintf(stderr, "jaco2-node %ld: encoder %s\n", a->id,
                        plant->encoder_fail ? "failing" : "back");
            }
        }
        sp_ref_stage_step(plant, (double)a->tick_us * 1e-6);
        read_socket(loop, hal, &rx_errors);
        t_us += (uint32_t)a->tick_us;
        node_loop_step(loop, t_us);
        if (a->verbose && co_402_state(node) != last) {
            last = co_402_state(node);
            (void)fprintf(stderr, "jaco2-node %ld: %s\n", a->id, co_402_state_name(last));
        }
        wait_period(&next, a->tick_us, t_us, loop, hal, fd, &rx_errors);
    }
    fw_actuator_disable(&node->act);
    if (a->verbose) {
        (void)fprintf(stderr,
                "jaco2-node %ld: stopped (tx failed %u, rx ignored %u, rx errors %lu, "
                "rx lost %u, tx lost %u)\n", a->id, loop->cnt.tx_failed,
                node->node.cnt.rx_ignored, rx_errors, canq_lost(&loop->rxq),
                canq_lost(&loop->txq));
    }
}

int main(int argc, char **argv)
{
    struct node_args a = {.bus = NULL, .id = -1, .pos_deg = NAN,
                          .tick_us = 1000000 / FW_CFG_TICK_HZ, .verbose = 0, .store = NULL,
                          .torque_offset = 0};
    int rc = parse_args(argc, argv, &a);
    if (rc >= 0) {
        return rc;
    }
    hal_socketcan_t can;
    if (hal_socketcan_open(&can, a.bus) != 0) {
        return 1;   /* perror printed */
    }
    sp_ref_stage_t *plant = &can.stage; /* off, no command, no fault */
    plant->torque_offset_mNm = (int32_t)a.torque_offset;
    fw_actuator_type_t type = FW_TYPE_BIG;
    (void)fw_config_node_type((uint8_t)a.id, &type); /* id checked above */
    sp_ref_plant_init(&plant->plant, type, a.pos_deg * 1000.0);
    fw_hal_t hal;
    hal_socketcan_fill(&hal, &can);
    int store_fd = -1;
    if (a.store != NULL) {
        if (file_store_open(&store, &store_fd, a.store) != 0) {
            (void)fprintf(stderr, "%s: cannot open the parameter file '%s': %s\n", argv[0], a.store,
                          strerror(errno));
            hal_socketcan_close(&can);
            return 1;
        }
        hal.nvm_read = store_read;
        hal.nvm_write = store_write;
    }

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
    node_loop_cfg_t lcfg = {.node_id = (uint8_t)a.id, .hal = &hal, .rx_buf = rx_buf,
                            .rx_cap = 256, .tx_buf = tx_buf, .tx_cap = 64};
    const uint32_t t0_us = mono_us();
    if (node_loop_init(&loop, &lcfg, t0_us) != CO_OK) {
        (void)fprintf(stderr, "%s: node %ld could not start\n", argv[0], a.id);
        hal_socketcan_close(&can);
        return 1;
    }
    if (a.verbose) {
        (void)fprintf(stderr, "jaco2-node %ld on %s: %s\n", a.id, a.bus,
                co_402_state_name(co_402_state(&loop.drive)));
    }
    run(&a, &loop, &hal, plant, canbus_fd(can.bus), t0_us);
    hal_socketcan_close(&can);
    if (store_fd >= 0) {
        (void)close(store_fd);
    }
    return 0;
}
