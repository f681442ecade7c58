/*
 * jaco2-sim-node -- one node of the simulated arm, started by jaco2-sim:
 * the firmware core behind its CANopen stack (co_402) on the simulated
 * board (sim/board) of its own actuator's physics, on a bus of canbus.h.
 *
 *   jaco2-sim-node --shm-fd FD --id N --bus SPEC [--verbose]
 *
 * FD is the launcher's shared segment (simshm.h). Each control period the
 * node reads every joint's state of the last step from the segment,
 * evaluates the arm, runs the node loop's step (firmware/node/node_loop.h:
 * the frames received during the period wait in its RX queue, as in a
 * controller's receive FIFO; the frames sent wait in its TX queue until the
 * step's end), steps its own plant and publishes it. SIGINT/SIGTERM: output off,
 * exit 0. Exit 1 on bad arguments or when the bus cannot be opened; 2 when
 * the bus goes away.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include "arm.h"
#include "can_fw.h"
#include "canbus.h"
#include "node_loop.h"
#include "sim_board.h"
#include "simshm.h"
#include "world.h"

#define RXQ 512u /* frames of a few periods even when this node runs late */
#define TXQ 64u

typedef struct node {
    sb_board_t board; /* first: the HAL's ctx is the board, and the node */
    canbus_t *bus;
    unsigned id;
    int cut;
    node_loop_t loop;
    fw_can_frame_t rx_buf[RXQ], tx_buf[TXQ];
    unsigned long tx_failed, tx_cut;
} node_t;

static volatile sig_atomic_t stop_req;
static void on_stop(int sig) { (void)sig; stop_req = 1; }

static fw_err_t node_can_send(void *ctx, const fw_can_frame_t *fr)
{
    node_t *n = (node_t *)ctx;
    if (n->cut) {
        n->tx_cut++;
        return FW_OK; /* the transceiver is off the wire: the frame is lost */
    }
    struct canfd_frame f;
    size_t size = can_fw_to_frame(fr, &f);
    if (canbus_send(n->bus, &f, size) != 0) {
        n->tx_failed++;
        return FW_ERR_HAL;
    }
    return FW_OK;
}

static void rx_push(node_t *n, const struct canfd_frame *f, int size)
{
    if (n->cut)
        return;
    fw_can_frame_t frame;
    can_fw_from_frame(f, (size_t)size, &frame);
    (void)node_loop_rx(&n->loop, &frame); /* a full queue counts it (EMCY 0x8110) */
}

static void usage(FILE *f, const char *prog)
{
    (void)fprintf(f,
                  "Usage: %s --shm-fd FD --id N --bus SPEC [--verbose]\n"
                  "One node of the simulated arm; started by jaco2-sim (see jaco2-sim --help).\n",
                  prog);
}

int main(int argc, char **argv)
{
    long fd = -1, id = -1;
    const char *spec = NULL;
    int verbose = 0;
    static const struct option opts[] = {{"shm-fd", required_argument, NULL, 'f'},
                                          {"id", required_argument, NULL, 'i'},
                                          {"bus", required_argument, NULL, 'b'},
                                          {"verbose", no_argument, NULL, 'v'},
                                          {"help", no_argument, NULL, 'h'},
                                          {NULL, 0, NULL, 0}};
    int c;
    char *end;
    while ((c = getopt_long(argc, argv, "f:i:b:vh", opts, NULL)) != -1) {
        switch (c) {
        case 'f':
            fd = strtol(optarg, &end, 10);
            if (*optarg == '\0' || *end != '\0' || fd < 0) {
                (void)fprintf(stderr, "%s: bad descriptor '%s'\n", argv[0], optarg);
                return 1;
            }
            break;
        case 'i':
            id = strtol(optarg, &end, 10);
            if (*optarg == '\0' || *end != '\0' || id < 1 || id > 9) {
                (void)fprintf(stderr, "%s: bad node ID '%s' (1-9)\n", argv[0], optarg);
                return 1;
            }
            break;
        case 'b': spec = optarg; break;
        case 'v': verbose = 1; break;
        case 'h': usage(stdout, argv[0]); return 0;
        default: usage(stderr, argv[0]); return 1;
        }
    }
    if (fd < 0 || id < 0 || spec == NULL || optind < argc) {
        usage(stderr, argv[0]);
        return 1;
    }
    struct stat st;
    if (fstat((int)fd, &st) != 0 || (size_t)st.st_size < sizeof(simshm_t)) {
        (void)fprintf(stderr, "%s: descriptor %ld is not the simulator's segment\n", argv[0], fd);
        return 1;
    }
    simshm_t *shm = mmap(NULL, sizeof(simshm_t), PROT_READ | PROT_WRITE, MAP_SHARED, (int)fd, 0);
    if (shm == MAP_FAILED) {
        perror("jaco2-sim-node: mmap");
        return 1;
    }
    (void)close((int)fd);
    if (shm->magic != SIMSHM_MAGIC || shm->version != SIMSHM_VERSION ||
        shm->size != sizeof(simshm_t)) {
        (void)fprintf(stderr, "%s: segment of another version\n", argv[0]);
        return 1;
    }
    const unsigned k = (unsigned)id;
    simshm_node_t *me = &shm->node[k - 1u];
    const uint32_t period_us = shm->period_us;
    const uint64_t period_ns = (uint64_t)period_us * 1000u;

    static sp_world_t w; /* private copy: own plant authoritative, others mirrored */
    w = shm->world0;
    sp_plant_t *pl = sp_world_plant(&w, k);
    (void)sp_plant_set_ambient(pl, me->ambient_C);
    if (!isnan(me->object_rad))
        (void)sp_plant_set_object(pl, true, me->object_rad);

    static node_t n;
    n.id = k;
    if (sb_board_init(&n.board, &w, k, shm->seed * 31u + k) != SP_OK) {
        (void)fprintf(stderr, "%s: node %u: board init failed\n", argv[0], k);
        return 1;
    }
    fw_hal_t hal;
    sb_board_hal(&n.board, &hal);
    hal.ctx = &n; /* == &n.board */
    hal.can_send = node_can_send;

    char name[CANBUS_NAME_MAX];
    (void)snprintf(name, sizeof name, "node%u", k);
    struct canbus_opts bo = {.name = name, .lockstep = CANBUS_LS_WAKE_AT_T};
    char err[256];
    n.bus = canbus_open(spec, &bo, err, sizeof err);
    if (n.bus == NULL) {
        (void)fprintf(stderr, "jaco2-sim-node %u: %s\n", k, err);
        return 1;
    }
    /* NMT, SYNC, every heartbeat, and whatever ends in this node's ID
     * (RPDOs, SDO requests) */
    struct can_filter flt[4] = {{0x000u, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG},
                                {0x080u, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG},
                                {0x700u, 0x780u | CAN_EFF_FLAG},
                                {k, 0x07Fu | CAN_EFF_FLAG}};
    if (canbus_set_filters(n.bus, flt, 4) != 0) {
        (void)fprintf(stderr, "jaco2-sim-node %u: filters: %s\n", k, canbus_error(n.bus));
        canbus_close(n.bus);
        return 1;
    }

    /* room for the frames of a few periods even when this node runs late */
    int rcv = 1 << 20;
    if (setsockopt(canbus_fd(n.bus), SOL_SOCKET, SO_RCVBUFFORCE, &rcv, sizeof rcv) != 0)
        (void)setsockopt(canbus_fd(n.bus), SOL_SOCKET, SO_RCVBUF, &rcv, sizeof rcv);

    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_stop;
    (void)sigaction(SIGINT, &sa, NULL);
    (void)sigaction(SIGTERM, &sa, NULL);

    uint64_t t = canbus_time_ns(n.bus);
    t = (t + period_ns - 1u) / period_ns * period_ns; /* on the period grid */
    sb_board_set_time(&n.board, (uint32_t)(t / 1000u));
    node_loop_cfg_t lcfg = {.node_id = (uint8_t)k, .hal = &hal, .rx_buf = n.rx_buf,
                            .rx_cap = RXQ, .tx_buf = n.tx_buf, .tx_cap = TXQ};
    co_402_t *d = &n.loop.drive;
    if (node_loop_init(&n.loop, &lcfg, (uint32_t)(t / 1000u)) != CO_OK) {
        (void)fprintf(stderr, "jaco2-sim-node %u: the node could not start\n", k);
        canbus_close(n.bus);
        return 1;
    }
    atomic_store(&me->pid, (int32_t)getpid());
    if (verbose)
        (void)fprintf(stderr, "jaco2-sim-node %u: on %s, %s\n", k, spec,
                      co_402_state_name(co_402_state(d)));

    const int lockstep = canbus_is_lockstep(n.bus);
    uint32_t applied = 0; /* faults applied, bit per entry */
    uint32_t fail_mask = 0;
    int ambient_done = isnan(me->ambient2_C);
    co_402_state_t last = co_402_state(d);
    int rc = 0;
    while (!stop_req) {
        const uint64_t step = t / period_ns + 1u; /* the same number in every node */
        /* scheduled faults and environment, at bus time t */
        for (uint32_t i = 0; i < shm->n_faults && i < SIMSHM_MAX_FAULTS; i++) {
            const simshm_fault_t *f = &shm->fault[i];
            if (f->node != k || (applied & (1u << i)) || t < shm->t0_ns + f->at_ns)
                continue;
            applied |= 1u << i;
            if (f->kind == SIMSHM_FAULT_SENSOR) {
                fail_mask |= f->arg;
                sb_board_fail(&n.board, fail_mask);
            } else if (f->kind == SIMSHM_FAULT_CUT) {
                n.cut = 1;
                node_loop_rx_flush(&n.loop);
            }
            if (verbose)
                (void)fprintf(stderr, "jaco2-sim-node %u: fault %s applied at %.3f s\n", k,
                              f->kind == SIMSHM_FAULT_CUT ? "cut" : "sensor", (double)t * 1e-9);
        }
        if (!ambient_done && t >= shm->t0_ns + me->ambient_at_ns) {
            ambient_done = 1;
            (void)sp_plant_set_ambient(pl, me->ambient2_C);
        }
        /* the arm from every joint's state after the last step */
        if (k <= SP_ARM_JOINTS) {
            double pos[SP_ARM_JOINTS], vel[SP_ARM_JOINTS], acc[SP_ARM_JOINTS];
            for (unsigned j = 0; j < SP_ARM_JOINTS; j++) {
                simshm_slot_t s = {0};
                /* lockstep: exactly the state after the last step; real time:
                 * the newest (another node may be ahead of this one) */
                uint64_t upto = lockstep ? step - 1u : UINT64_MAX;
                if (j + 1u == k || simshm_read(&shm->node[j], upto, &s) != 0) {
                    /* own joint, or a joint whose node never published */
                    const sp_plant_t *pj = &w.plant[j];
                    s.pos_rad = pj->pos_rad;
                    s.vel_rad_s = pj->vel_rad_s;
                    s.acc_rad_s2 = pj->acc_rad_s2;
                } else {
                    w.plant[j].pos_rad = s.pos_rad;
                    w.plant[j].vel_rad_s = s.vel_rad_s;
                    w.plant[j].acc_rad_s2 = s.acc_rad_s2;
                }
                pos[j] = s.pos_rad;
                vel[j] = s.vel_rad_s;
                acc[j] = s.acc_rad_s2;
            }
            (void)sp_arm_eval(&w.model, pos, vel, acc, &w.arm);
            (void)sp_plant_set_load(pl, w.arm.inertia_kgm2[k - 1u],
                                    w.arm.gravity_Nm[k - 1u] + w.external_Nm[k - 1u]);
        }
        uint32_t now_us = (uint32_t)(t / 1000u);
        sb_board_set_time(&n.board, now_us);
        node_loop_step(&n.loop, now_us);
        sp_plant_step(pl, period_us);
        simshm_publish(me, step, pl->pos_rad, pl->vel_rad_s, pl->acc_rad_s2);
        atomic_store(&me->steps, step);
        atomic_store(&me->state402, (uint32_t)co_402_state(d));
        atomic_store(&me->faults, fw_actuator_faults(&d->act));
        if (verbose && co_402_state(d) != last) {
            last = co_402_state(d);
            (void)fprintf(stderr, "jaco2-sim-node %u: %s at %.3f s\n", k, co_402_state_name(last),
                          (double)t * 1e-9);
        }

        if (canbus_done(n.bus, t + period_ns) != 0) {
            (void)fprintf(stderr, "jaco2-sim-node %u: %s\n", k, canbus_error(n.bus));
            rc = 2;
            break;
        }
        struct canfd_frame f;
        struct canbus_meta meta;
        int r;
        for (;;) {
            r = canbus_recv(n.bus, &f, 200, &meta);
            if (r > CANBUS_TICK) {
                rx_push(&n, &f, r);
                continue;
            }
            if (r == 0 && !stop_req)
                continue;
            break;
        }
        if (r < 0) {
            if (!stop_req) {
                if (verbose)
                    (void)fprintf(stderr, "jaco2-sim-node %u: bus lost: %s\n", k,
                                  canbus_error(n.bus));
                rc = 2;
            }
            break;
        }
        if (r == CANBUS_TICK)
            t = meta.time_ns;
        /* Off lockstep, a node running late gets its tick at once, before the
         * frames waiting in its socket: take them now, or a node that stays
         * behind would never see a frame. (Not in lockstep: what arrived at
         * the same instant is read at the next step, whatever the order of
         * the processes.) */
        if (!lockstep) {
            while ((r = canbus_recv(n.bus, &f, 0, &meta)) > CANBUS_TICK)
                rx_push(&n, &f, r);
            if (r < 0 && !stop_req) {
                rc = 2;
                break;
            }
        }
    }
    fw_actuator_disable(&d->act);
    atomic_store(&me->pid, 0);
    if (verbose)
        (void)fprintf(stderr,
                      "jaco2-sim-node %u: stopped at %.3f s (rx overflow %u, tx failed %lu, "
                      "cut %lu)\n",
                      k, (double)t * 1e-9, canq_lost(&n.loop.rxq), n.tx_failed, n.tx_cut);
    canbus_close(n.bus);
    return rc;
}
