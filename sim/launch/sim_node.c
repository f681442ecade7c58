/*
 * jaco2-sim-node -- one node of the simulated arm, started by jaco2-sim:
 * the firmware core behind its CANopen stack (co_402) on the simulated
 * board (sim/board) of its own actuator's physics, on a bus of canbus.h.
 *
 *   jaco2-sim-node --shm-fd FD --id N --bus SPEC [--verbose]
 *   jaco2-sim-node --shm-fd FD --all [--verbose] -- JACO2-BUS-OPTIONS... PATH
 *
 * --all (jaco2-sim --one-process, lockstep): the nine nodes in this one
 * process, with the bus they are on (jaco2-bus's server with its options,
 * simbus_embed.h): the nodes are in-process clients, stepped in turn at each
 * lockstep time point, and only the other clients (host, ctl) use sockets.
 *
 * FD is the launcher's shared segment (simshm.h). Each control period the
 * node reads every joint's state of the last step from the segment,
 * evaluates the arm, runs the node loop's step (firmware/node/node_loop.h:
 * the frames sent wait in its TX queue until the step's end), steps its own
 * plant and publishes it. In lockstep the frames received during the period
 * wait in its RX queue, as in a controller's receive FIFO, until the next
 * step. In real time a received frame wakes the node at once: the steps due
 * by then run, then the frame is answered (node_loop_service: a SYNC's
 * TPDOs go out on reception); while its steps may wait (node_loop_idle_us:
 * not operational, unpowered) the node sleeps up to 20 ms or until its next
 * heartbeat and runs the steps due then at one wake-up, each at its own time. SIGINT/SIGTERM: output off,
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
#include "simbus_embed.h"
#include "simshm.h"
#include "world.h"

#define RXQ 512u /* frames of a few periods even when this node runs late */
#define TXQ 64u

/* The last arm evaluated, and its inputs: the same inputs with the same
 * model (every node's is world0's) give the same state, bit for bit, so it
 * is taken again instead of evaluated (an arm at rest; in one process, --all,
 * the joint nodes after the first at a step). */
typedef struct arm_memo {
    int valid;
    double in[3][SP_ARM_JOINTS]; /* positions, rates, accelerations */
    sp_arm_state_t arm;
} arm_memo_t;

typedef struct node {
    sb_board_t board; /* first: the HAL's ctx is the board, and the node */
    canbus_t *bus;
    unsigned id;
    unsigned filter_id;     /* the node ID the bus filters are for (LSS may change it) */
    int cut;
    node_loop_t loop;
    fw_can_frame_t rx_buf[RXQ], tx_buf[TXQ];
    unsigned long tx_failed, tx_cut;
    /* the simulation around it */
    simshm_t *shm;
    simshm_node_t *me;      /* its own slot in the segment */
    sp_world_t w;           /* private copy: own plant authoritative, others mirrored */
    sp_plant_t *pl;         /* its own plant, in w */
    uint32_t period_us;
    uint64_t period_ns, t;  /* bus time of the step */
    int lockstep, verbose;
    uint32_t applied;       /* faults applied, bit per entry */
    uint32_t fail_mask;
    int ambient_done;
    co_402_state_t last;    /* the state last reported (--verbose) */
    arm_memo_t *memo;       /* one process: shared by the nodes; else own_memo */
    arm_memo_t own_memo;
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

/* The controller's state as the simulated bus tells it (canbus.h). */
static fw_err_t node_can_status(void *ctx, fw_can_status_t *st)
{
    return can_fw_status(((node_t *)ctx)->bus, st);
}

/* A CAN FD bus as the simulated bus's welcome says (jaco2-bus --dbitrate),
 * or a SocketCAN interface opened as socketcan-fd:IFNAME (docs/decisions.md,
 * "CAN FD"). */
static bool node_can_fd(void *ctx)
{
    return canbus_fd_capable(((node_t *)ctx)->bus) != 0;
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
                  "       %s --shm-fd FD --all [--verbose] -- JACO2-BUS-OPTIONS... PATH\n"
                  "One node of the simulated arm; or (--all) all nine in one process with the\n"
                  "bus they are on (jaco2-sim --one-process). Started by jaco2-sim (see\n"
                  "jaco2-sim --help).\n",
                  prog, prog);
}

/* The command line: -1 to go on, else the exit status. */
static int parse_args(int argc, char **argv, long *fd, long *id, const char **spec, int *verbose,
                      int *all)
{
    static const struct option opts[] = {{"shm-fd", required_argument, NULL, 'f'},
                                          {"id", required_argument, NULL, 'i'},
                                          {"bus", required_argument, NULL, 'b'},
                                          {"all", no_argument, NULL, 'a'},
                                          {"verbose", no_argument, NULL, 'v'},
                                          {"help", no_argument, NULL, 'h'},
                                          {NULL, 0, NULL, 0}};
    int c;
    char *end;
    while ((c = getopt_long(argc, argv, "+f:i:b:avh", opts, NULL)) != -1) {
        switch (c) {
        case 'f':
            *fd = strtol(optarg, &end, 10);
            if (*optarg == '\0' || *end != '\0' || *fd < 0) {
                (void)fprintf(stderr, "%s: bad descriptor '%s'\n", argv[0], optarg);
                return 1;
            }
            break;
        case 'i':
            *id = strtol(optarg, &end, 10);
            if (*optarg == '\0' || *end != '\0' || *id < 1 || *id > 9) {
                (void)fprintf(stderr, "%s: bad node ID '%s' (1-9)\n", argv[0], optarg);
                return 1;
            }
            break;
        case 'b': *spec = optarg; break;
        case 'a': *all = 1; break;
        case 'v': *verbose = 1; break;
        case 'h': usage(stdout, argv[0]); return 0;
        default: usage(stderr, argv[0]); return 1;
        }
    }
    if (*all ? (*fd < 0 || *id >= 0 || *spec != NULL)
             : (*fd < 0 || *id < 0 || *spec == NULL || optind < argc)) {
        usage(stderr, argv[0]);
        return 1;
    }
    return -1;
}

/* The launcher's shared segment behind fd, checked: it, or NULL. */
static simshm_t *map_segment(const char *prog, long fd)
{
    struct stat st;
    if (fstat((int)fd, &st) != 0 || (size_t)st.st_size < sizeof(simshm_t)) {
        (void)fprintf(stderr, "%s: descriptor %ld is not the simulator's segment\n", prog, fd);
        return NULL;
    }
    simshm_t *shm = mmap(NULL, sizeof(simshm_t), PROT_READ | PROT_WRITE, MAP_SHARED, (int)fd, 0);
    if (shm == MAP_FAILED) {
        perror("jaco2-sim-node: mmap");
        return NULL;
    }
    (void)close((int)fd);
    if (shm->magic != SIMSHM_MAGIC || shm->version != SIMSHM_VERSION ||
        shm->size != sizeof(simshm_t)) {
        (void)fprintf(stderr, "%s: segment of another version\n", prog);
        return NULL;
    }
    return shm;
}

/* The node's filters: NMT, SYNC, every heartbeat, LSS, whatever ends in its
 * node ID (RPDOs, SDO requests) and the master's shared RPDO (CO_PDO_SHARED_COB,
 * jaco2_pdo.py). Again when LSS gave it another ID. */
static int set_filters(node_t *n, unsigned node_id)
{
    struct can_filter flt[6] = {{0x000u, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG},
                                {0x080u, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG},
                                {0x700u, 0x780u | CAN_EFF_FLAG},
                                {CO_LSS_COB_RX, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG},
                                {node_id, 0x07Fu | CAN_EFF_FLAG},
                                {CO_PDO_SHARED_COB, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG}};
    if (canbus_set_filters(n->bus, flt, 6) != 0) {
        (void)fprintf(stderr, "jaco2-sim-node %u: filters: %s\n", n->id, canbus_error(n->bus));
        return -1;
    }
    n->filter_id = node_id;
    return 0;
}

/* Opens the bus (spec, or the in-process bus's pipe) with this node's
 * filters and a large receive buffer. 0, or -1. */
static int open_bus(node_t *n, const char *spec, const struct canbus_pipe *pipe)
{
    const unsigned k = n->id;
    char name[CANBUS_NAME_MAX];
    (void)snprintf(name, sizeof name, "node%u", k);
    struct canbus_opts bo = {.name = name, .lockstep = CANBUS_LS_WAKE_AT_T};
    char err[256];
    n->bus = pipe ? canbus_open_pipe(pipe, &bo, err, sizeof err)
                  : canbus_open(spec, &bo, err, sizeof err);
    if (n->bus == NULL) {
        (void)fprintf(stderr, "jaco2-sim-node %u: %s\n", k, err);
        return -1;
    }
    if (set_filters(n, k) != 0) {
        canbus_close(n->bus);
        return -1;
    }
    /* room for the frames of a few periods even when this node runs late */
    int rcv = 1 << 20;
    if (pipe == NULL &&
        setsockopt(canbus_fd(n->bus), SOL_SOCKET, SO_RCVBUFFORCE, &rcv, sizeof rcv) != 0)
        (void)setsockopt(canbus_fd(n->bus), SOL_SOCKET, SO_RCVBUF, &rcv, sizeof rcv);
    return 0;
}

/* The world, the board, the HAL, the bus and the node loop of node k. 0, or
 * -1 with the problem printed. */
static int setup(node_t *n, const char *prog, simshm_t *shm, unsigned k, const char *spec,
                 const struct canbus_pipe *pipe, fw_hal_t *hal)
{
    n->id = k;
    n->shm = shm;
    n->me = &shm->node[k - 1u];
    n->period_us = shm->period_us;
    n->period_ns = (uint64_t)n->period_us * 1000u;
    n->w = shm->world0;
    n->pl = sp_world_plant(&n->w, k);
    (void)sp_plant_set_ambient(n->pl, n->me->ambient_C);
    if (!isnan(n->me->object_rad))
        (void)sp_plant_set_object(n->pl, true, n->me->object_rad);
    n->ambient_done = isnan(n->me->ambient2_C);
    if (sb_board_init(&n->board, &n->w, k, shm->seed * 31u + k) != SP_OK) {
        (void)fprintf(stderr, "%s: node %u: board init failed\n", prog, k);
        return -1;
    }
    sb_board_hal(&n->board, hal);
    hal->ctx = n; /* == &n->board */
    hal->can_send = node_can_send;
    hal->can_status = node_can_status;
    hal->can_fd = node_can_fd;
    if (open_bus(n, spec, pipe) != 0)
        return -1;
    n->lockstep = canbus_is_lockstep(n->bus);
    uint64_t t = canbus_time_ns(n->bus);
    n->t = (t + n->period_ns - 1u) / n->period_ns * n->period_ns; /* on the period grid */
    sb_board_set_time(&n->board, (uint32_t)(n->t / 1000u));
    node_loop_cfg_t lcfg = {.node_id = (uint8_t)k, .hal = hal, .rx_buf = n->rx_buf,
                            .rx_cap = RXQ, .tx_buf = n->tx_buf, .tx_cap = TXQ};
    if (node_loop_init(&n->loop, &lcfg, (uint32_t)(n->t / 1000u)) != CO_OK) {
        (void)fprintf(stderr, "jaco2-sim-node %u: the node could not start\n", k);
        canbus_close(n->bus);
        return -1;
    }
    return 0;
}

/* The scheduled faults and the environment of this node, at bus time t. */
static void apply_schedule(node_t *n)
{
    const simshm_t *shm = n->shm;
    for (uint32_t i = 0; i < shm->n_faults && i < SIMSHM_MAX_FAULTS; i++) {
        const simshm_fault_t *f = &shm->fault[i];
        if (f->node != n->id || (n->applied & (1u << i)) || n->t < shm->t0_ns + f->at_ns)
            continue;
        n->applied |= 1u << i;
        if (f->kind == SIMSHM_FAULT_SENSOR) {
            n->fail_mask |= f->arg;
            sb_board_fail(&n->board, n->fail_mask);
        } else if (f->kind == SIMSHM_FAULT_CUT) {
            n->cut = 1;
            node_loop_rx_flush(&n->loop);
        }
        if (n->verbose)
            (void)fprintf(stderr, "jaco2-sim-node %u: fault %s applied at %.3f s\n", n->id,
                          f->kind == SIMSHM_FAULT_CUT ? "cut" : "sensor", (double)n->t * 1e-9);
    }
    if (!n->ambient_done && n->t >= shm->t0_ns + n->me->ambient_at_ns) {
        n->ambient_done = 1;
        (void)sp_plant_set_ambient(n->pl, n->me->ambient2_C);
    }
}

/* A joint's node: the arm from every joint's state after the last step,
 * and its own plant's load from it. */
static void mirror_arm(node_t *n, uint64_t step)
{
    const unsigned k = n->id;
    if (k > SP_ARM_JOINTS)
        return;
    double pos[SP_ARM_JOINTS], vel[SP_ARM_JOINTS], acc[SP_ARM_JOINTS];
    for (unsigned j = 0; j < SP_ARM_JOINTS; j++) {
        simshm_slot_t s = {0};
        /* lockstep: exactly the state after the last step; real time: the
         * newest (another node may be ahead of this one) */
        uint64_t upto = n->lockstep ? step - 1u : UINT64_MAX;
        sp_plant_t *pj = &n->w.plant[j];
        if (j + 1u == k || simshm_read(&n->shm->node[j], upto, &s) != 0) {
            /* own joint, or a joint whose node never published */
            s.pos_rad = pj->pos_rad;
            s.vel_rad_s = pj->vel_rad_s;
            s.acc_rad_s2 = pj->acc_rad_s2;
        } else {
            pj->pos_rad = s.pos_rad;
            pj->vel_rad_s = s.vel_rad_s;
            pj->acc_rad_s2 = s.acc_rad_s2;
        }
        pos[j] = s.pos_rad;
        vel[j] = s.vel_rad_s;
        acc[j] = s.acc_rad_s2;
    }
    arm_memo_t *m = n->memo;
    if (m != NULL && m->valid && memcmp(m->in[0], pos, sizeof pos) == 0 &&
        memcmp(m->in[1], vel, sizeof vel) == 0 && memcmp(m->in[2], acc, sizeof acc) == 0) {
        n->w.arm = m->arm;
    } else {
        sp_err_t e = sp_arm_eval(&n->w.model, pos, vel, acc, &n->w.arm);
        if (m != NULL) {
            m->valid = e == SP_OK;
            memcpy(m->in[0], pos, sizeof pos);
            memcpy(m->in[1], vel, sizeof vel);
            memcpy(m->in[2], acc, sizeof acc);
            m->arm = n->w.arm;
        }
    }
    (void)sp_plant_set_load(n->pl, n->w.arm.inertia_kgm2[k - 1u],
                            n->w.arm.gravity_Nm[k - 1u] + n->w.external_Nm[k - 1u]);
}

/* Lockstep: says the step is done and waits for the next tick, pushing the
 * frames received meanwhile into the RX queue. -1 to go on, else the exit status. */
static int wait_next(node_t *n)
{
    if (canbus_done(n->bus, n->t + n->period_ns) != 0) {
        (void)fprintf(stderr, "jaco2-sim-node %u: %s\n", n->id, canbus_error(n->bus));
        return 2;
    }
    struct canfd_frame f;
    struct canbus_meta meta;
    int r;
    for (;;) {
        r = canbus_recv(n->bus, &f, 200, &meta);
        if (r > CANBUS_TICK) {
            rx_push(n, &f, r);
            continue;
        }
        if (r == 0 && !stop_req)
            continue;
        break;
    }
    if (r < 0) {
        if (stop_req)
            return 0;
        if (n->verbose)
            (void)fprintf(stderr, "jaco2-sim-node %u: bus lost: %s\n", n->id, canbus_error(n->bus));
        return 2;
    }
    if (r == CANBUS_TICK)
        n->t = meta.time_ns;
    /* (What arrived at the same instant is read at the next step, whatever
     * the order of the processes. Off lockstep: rt_wait.) */
    return stop_req ? 0 : -1;
}

/* ---- real time (a process per node, off lockstep) ---- */

/* At most this long between two wake-ups of a node whose steps may wait
 * (node_loop_idle_us: not operational, unpowered): then it runs the steps
 * due meanwhile, each at its own time, at one wake-up. */
#define RT_IDLE_MAX_US 20000u

static int node_step(node_t *n);

/* Every step due by bus time now_ns (the time of each on the period grid):
 * -1 to go on, else the exit status. */
static int catch_up(node_t *n, uint64_t now_ns)
{
    while (n->t + n->period_ns <= now_ns && !stop_req) {
        n->t += n->period_ns;
        int rc = node_step(n);
        if (rc >= 0)
            return rc;
    }
    return -1;
}

/* Arms the one timer: the next period, or, while the node's steps may wait,
 * its next heartbeat or RT_IDLE_MAX_US (whole periods). */
static void rt_arm(node_t *n)
{
    uint32_t idle_us = node_loop_idle_us(&n->loop, (uint32_t)(n->t / 1000u), RT_IDLE_MAX_US);
    uint64_t skip = idle_us / n->period_us;
    (void)canbus_done(n->bus, n->t + (skip > 1u ? skip : 1u) * n->period_ns);
}

/* Frames came in (the first in f, size r) at bus time now: the steps due by
 * then first, then every frame waiting, answered at once (node_loop_service:
 * a SYNC's TPDOs go out on reception). -1 to go on, else the exit status. */
static int rt_frames(node_t *n, struct canfd_frame *f, int r, uint64_t now)
{
    int rc = catch_up(n, now);
    if (rc >= 0)
        return rc;
    struct canbus_meta meta;
    do
        rx_push(n, f, r);
    while ((r = canbus_recv(n->bus, f, 0, &meta)) > CANBUS_TICK);
    if (r < 0)
        return stop_req ? 0 : 2;
    node_loop_service(&n->loop, (uint32_t)((now > n->t ? now : n->t) / 1000u));
    return r == CANBUS_TICK ? catch_up(n, meta.time_ns) : -1;
}

/* Waits for the next step in real time with one timer (rt_arm) and no
 * polling; a received frame wakes the node at once (rt_frames). The steps
 * due at a wake-up run then, each at its own time on the period grid. -1 to
 * go on, else the exit status. */
static int rt_wait(node_t *n)
{
    rt_arm(n);
    struct canfd_frame f;
    struct canbus_meta meta;
    for (;;) {
        int r = canbus_recv(n->bus, &f, 200, &meta);
        if (r == 0 && !stop_req)
            continue;
        if (r < 0 || stop_req) {
            if (!stop_req && n->verbose)
                (void)fprintf(stderr, "jaco2-sim-node %u: bus lost: %s\n", n->id,
                              canbus_error(n->bus));
            return stop_req ? 0 : 2;
        }
        if (r == CANBUS_TICK) {
            /* due, and the steps a late wake-up missed; then what waits in
             * the socket (a node that stays behind still sees its frames) */
            uint64_t now = canbus_time_ns(n->bus);
            int rc = catch_up(n, now > meta.time_ns ? now : meta.time_ns);
            if (rc >= 0)
                return rc;
            r = canbus_recv(n->bus, &f, 0, &meta);
            return r > CANBUS_TICK ? rt_frames(n, &f, r, canbus_time_ns(n->bus))
                                   : (r < 0 ? (stop_req ? 0 : 2) : -1);
        }
        int rc = rt_frames(n, &f, r, canbus_time_ns(n->bus));
        if (rc >= 0)
            return rc;
        rt_arm(n); /* what the frames changed may end a wait */
    }
}

/* The node runs: its process (or, in one process, itself) is on record. */
static void node_started(node_t *n, const char *where)
{
    atomic_store(&n->me->pid, (int32_t)getpid());
    n->last = co_402_state(&n->loop.drive);
    if (n->verbose)
        (void)fprintf(stderr, "jaco2-sim-node %u: on %s, %s\n", n->id, where,
                      co_402_state_name(n->last));
}

/* One control period at bus time n->t: the schedule, the arm, the node
 * loop's step, the plant's step, published. -1 to go on, else the exit
 * status. */
static int node_step(node_t *n)
{
    co_402_t *d = &n->loop.drive;
    const uint64_t step = n->t / n->period_ns + 1u; /* the same number in every node */
    apply_schedule(n);
    mirror_arm(n, step);
    uint32_t now_us = (uint32_t)(n->t / 1000u);
    sb_board_set_time(&n->board, now_us);
    node_loop_step(&n->loop, now_us);
    if (d->node.od.node_id != n->filter_id && set_filters(n, d->node.od.node_id) != 0)
        return 1;
    sp_plant_step(n->pl, n->period_us);
    simshm_publish(n->me, step, n->pl->pos_rad, n->pl->vel_rad_s, n->pl->acc_rad_s2);
    atomic_store(&n->me->steps, step);
    atomic_store(&n->me->state402, (uint32_t)co_402_state(d));
    atomic_store(&n->me->faults, fw_actuator_faults(&d->act));
    if (n->verbose && co_402_state(d) != n->last) {
        n->last = co_402_state(d);
        (void)fprintf(stderr, "jaco2-sim-node %u: %s at %.3f s\n", n->id,
                      co_402_state_name(n->last), (double)n->t * 1e-9);
    }
    return -1;
}

/* Output off, off the record, off the bus. */
static void node_end(node_t *n)
{
    fw_actuator_disable(&n->loop.drive.act);
    atomic_store(&n->me->pid, 0);
    if (n->verbose)
        (void)fprintf(stderr,
                      "jaco2-sim-node %u: stopped at %.3f s (rx overflow %u, tx failed %lu, "
                      "cut %lu)\n",
                      n->id, (double)n->t * 1e-9, canq_lost(&n->loop.rxq), n->tx_failed,
                      n->tx_cut);
    canbus_close(n->bus);
    n->bus = NULL;
}

/* ---- one process: the nine nodes and the bus (jaco2-sim --one-process) ---- */

/* The nine nodes of one process, clients of the bus in it (simbus_embed.h). */
struct one_process {
    const char *prog;
    simshm_t *shm;
    int verbose;
    node_t node[SP_WORLD_NODES];
    fw_hal_t hal[SP_WORLD_NODES];
    int pending[SP_WORLD_NODES]; /* a step to run: the first, or a tick came */
    arm_memo_t memo;
};

static int op_start(void *ctx, struct server *bus)
{
    struct one_process *op = ctx;
    for (unsigned k = 1; k <= SP_WORLD_NODES; k++) {
        node_t *n = &op->node[k - 1u];
        struct canbus_pipe pipe;
        n->verbose = op->verbose;
        n->memo = &op->memo;
        if (jaco2_bus_local(bus, &pipe) != 0) {
            (void)fprintf(stderr, "%s: node %u: no room on the bus\n", op->prog, k);
            return -1;
        }
        if (setup(n, op->prog, op->shm, k, NULL, &pipe, &op->hal[k - 1u]) != 0)
            return -1;
        node_started(n, "the bus in this process");
        op->pending[k - 1u] = 1;
    }
    return 0;
}

/* A node that cannot go on leaves the bus; the others go on (as a node
 * process's end would be). */
static void op_lost(struct one_process *op, node_t *n, int rc)
{
    if (rc == 2)
        (void)fprintf(stderr, "jaco2-sim-node %u: %s\n", n->id, canbus_error(n->bus));
    (void)fprintf(stderr, "%s: node %u ended (status %d); the others go on\n", op->prog, n->id,
                  rc);
    node_end(n);
}

/* Every node: the frames and the tick waiting for it, and its step when a
 * tick came (the order of wait_next(): frames first, the tick last). */
static void op_run(void *ctx)
{
    struct one_process *op = ctx;
    for (unsigned i = 0; i < SP_WORLD_NODES; i++) {
        node_t *n = &op->node[i];
        struct canfd_frame f;
        struct canbus_meta meta;
        while (n->bus != NULL) {
            if (op->pending[i]) {
                op->pending[i] = 0;
                int rc = node_step(n);
                if (rc < 0 && canbus_done(n->bus, n->t + n->period_ns) != 0)
                    rc = 2;
                if (rc >= 0) {
                    op_lost(op, n, rc);
                    break;
                }
            }
            int r = canbus_recv(n->bus, &f, 0, &meta);
            if (r == 0)
                break;
            if (r > CANBUS_TICK) {
                rx_push(n, &f, r);
            } else if (r == CANBUS_TICK) {
                n->t = meta.time_ns;
                op->pending[i] = 1;
            } else {
                op_lost(op, n, 2);
            }
        }
    }
}

static void op_stop(void *ctx)
{
    struct one_process *op = ctx;
    for (unsigned i = 0; i < SP_WORLD_NODES; i++)
        if (op->node[i].bus != NULL)
            node_end(&op->node[i]);
}

/* The bus with its options (argv[optind...], jaco2-bus's) and the nine
 * nodes in it: jaco2-bus's exit status. */
static int one_process(const char *prog, simshm_t *shm, int verbose, int argc, char **argv)
{
    static struct one_process op;
    op.prog = prog;
    op.shm = shm;
    op.verbose = verbose;
    static char *bargv[64];
    int bargc = 0;
    bargv[bargc++] = (char *)"jaco2-bus";
    for (int i = optind; i < argc && bargc < 63; i++)
        bargv[bargc++] = argv[i];
    bargv[bargc] = NULL;
    optind = 0; /* the bus parses its own options */
    const struct jaco2_bus_hooks hooks = {&op, op_start, op_run, op_stop};
    return jaco2_bus_main(bargc, bargv, &hooks);
}

int main(int argc, char **argv)
{
    long fd = -1, id = -1;
    const char *spec = NULL;
    static node_t n;
    int all = 0;
    int rc = parse_args(argc, argv, &fd, &id, &spec, &n.verbose, &all);
    if (rc >= 0)
        return rc;
    simshm_t *shm = map_segment(argv[0], fd);
    if (shm == NULL)
        return 1;
    if (all)
        return one_process(argv[0], shm, n.verbose, argc, argv);
    /* before the bus and the node start: a stop meanwhile ends cleanly too */
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_stop;
    (void)sigaction(SIGINT, &sa, NULL);
    (void)sigaction(SIGTERM, &sa, NULL);
    fw_hal_t hal;
    n.memo = &n.own_memo;
    if (setup(&n, argv[0], shm, (unsigned)id, spec, NULL, &hal) != 0)
        return 1;
    node_started(&n, spec);
    rc = -1;
    rc = -1;
    if (n.lockstep) {
        while (!stop_req && rc < 0) {
            rc = node_step(&n);
            if (rc < 0)
                rc = wait_next(&n);
        }
    } else {
        rc = node_step(&n);
        while (!stop_req && rc < 0)
            rc = rt_wait(&n);
    }
    if (rc < 0)
        rc = 0;
    node_end(&n);
    return rc;
}
