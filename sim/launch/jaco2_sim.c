/*
 * jaco2-sim -- the simulated JACO2 arm: nine node processes (IDs 1-9), each
 * the firmware core behind its CANopen stack on the simulated board of its
 * actuator, on a SocketCAN interface or on the simulated bus, sharing the
 * arm's state through one shared-memory segment (simshm.h).
 *
 * The launcher creates the segment, starts the simulated bus (sim:PATH with
 * nothing serving PATH yet), starts the nodes, logs frames where the bus
 * cannot, and supervises: a node that dies is reported and the others go
 * on; SIGINT/SIGTERM (or --until) stop every process it started.
 * docs/simulation.md, section 6.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <limits.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/signalfd.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "canbus.h"
#include "canlog.h"
#include "fw_config.h"
#include "sim_board.h"
#include "simshm.h"
#include "world.h"

#define PROG "jaco2-sim"

static void usage(FILE *f)
{
    (void)fprintf(f,
        "Usage: " PROG " --bus <bus> [options]\n"
        "\n"
        "Starts the simulated JACO2 arm: nine node processes (IDs 1-6 joints, 7-9\n"
        "fingers), each the firmware core with its CANopen stack on the simulated\n"
        "board of its actuator, sharing the arm's physics.\n"
        "\n"
        "Options:\n"
        "  -b, --bus <bus>          socketcan:IFNAME, or sim:PATH (the simulated bus;\n"
        "                           started here unless one already serves PATH)\n"
        "  -r, --rate <hz>          control rate of every node (default %d, the\n"
        "                           firmware's; its control loop is tuned for it)\n"
        "  -c, --clock <clock>      real (default) or lockstep (virtual time, sim bus\n"
        "                           only; deterministic: same options, same frames)\n"
        "  -p, --pose <q1,...,q6>   initial joint angles in degrees (default 180 x 6)\n"
        "  -g, --fingers <mm>       initial finger opening travel 0-18.9 mm (default 0)\n"
        "  -f, --fault <fault>      inject a fault (repeatable):\n"
        "                             sensor:NODE:KIND[+KIND...][@SEC]  KIND: encoder,\n"
        "                               current, temp, accel, torque, nvm\n"
        "                             cut:NODE[@SEC]   the node's transceiver goes off\n"
        "                             drop:PCT         the bus loses PCT %% of frames\n"
        "                             corrupt:PCT      bit errors in PCT %% of frames: error\n"
        "                                              frames, retransmission, error counters\n"
        "                                              (both sim bus only, from the start)\n"
        "  -a, --ambient <[NODE:]C[@SEC]>  ambient air in degC: all actuators from the\n"
        "                           start (default 25), or around NODE from SEC on\n"
        "  -o, --object <F:MM>      an object between finger F (1-3) and the palm at MM\n"
        "  -L, --log <file>         candump-format log of every frame on the bus\n"
        "  -s, --seed <n>           seed of sensor noise and bus faults (default 1)\n"
        "  -H, --hosts <n>          lockstep: hold time at 0 until n more participants\n"
        "                           (the host, a scenario driver) have joined (default 0)\n"
        "  -u, --until <sec>        stop after sec seconds of bus time\n"
        "  -v, --verbose            report each node's state changes\n"
        "  -h, --help               this text\n"
        "\n"
        "Killing one node process leaves the others running; SIGINT/SIGTERM stop all.\n"
        "At the end the speed relative to real time is printed on stderr.\n"
        "\n"
        "Examples:\n"
        "\n"
        "  " PROG " --bus sim:/tmp/jaco2.bus\n"
        "  " PROG " --bus socketcan:vcan0 --pose 180,270,180,0,0,180 --log run.log\n"
        "  " PROG " -b sim:/tmp/b -c lockstep -H 1 -u 60 -s 7 -L a.log\n"
        "  " PROG " -b sim:/tmp/b -f sensor:3:encoder@2.5 -f cut:7@10 -f drop:5\n"
        "  " PROG " -b sim:/tmp/b -o 1:10 -a 7:95@120\n",
        FW_CFG_TICK_HZ);
}

static int bad(const char *what, const char *arg)
{
    (void)fprintf(stderr, PROG ": bad %s '%s'\n", what, arg);
    (void)fprintf(stderr, "Try '" PROG " --help' for more information.\n");
    return 1;
}

static int parse_double(const char *s, double lo, double hi, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (*s == '\0' || *end != '\0' || errno != 0 || !isfinite(v) || v < lo || v > hi)
        return -1;
    *out = v;
    return 0;
}

static int parse_long(const char *s, long lo, long hi, long *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (*s == '\0' || *end != '\0' || errno != 0 || v < lo || v > hi)
        return -1;
    *out = v;
    return 0;
}

/* "X@SEC" -> X in buf and the time in ns (0 without @). */
static int split_at(const char *s, char *buf, size_t n, uint64_t *at_ns)
{
    const char *at = strrchr(s, '@');
    size_t len = at ? (size_t)(at - s) : strlen(s);
    if (len >= n)
        return -1;
    memcpy(buf, s, len);
    buf[len] = '\0';
    *at_ns = 0;
    if (at) {
        double sec;
        if (parse_double(at + 1, 0.0, 1e6, &sec) != 0)
            return -1;
        *at_ns = (uint64_t)llround(sec * 1e9);
    }
    return 0;
}

static uint32_t sensor_mask(const char *kinds)
{
    static const struct {
        const char *name;
        uint32_t mask;
    } k[] = {{"encoder", SB_FAIL_ENCODER}, {"current", SB_FAIL_CURRENT}, {"temp", SB_FAIL_TEMP},
             {"accel", SB_FAIL_ACCEL},     {"torque", SB_FAIL_TORQUE},   {"nvm", SB_FAIL_NVM}};
    char buf[128];
    if (strlen(kinds) >= sizeof buf)
        return 0;
    strcpy(buf, kinds);
    uint32_t m = 0;
    char *save = NULL;
    for (char *tok = strtok_r(buf, "+", &save); tok; tok = strtok_r(NULL, "+", &save)) {
        uint32_t one = 0;
        for (size_t i = 0; i < sizeof k / sizeof k[0]; i++)
            if (strcmp(tok, k[i].name) == 0)
                one = k[i].mask;
        if (one == 0)
            return 0;
        m |= one;
    }
    return m;
}

/* ---- processes ----------------------------------------------------------- */

static pid_t node_pid[SP_WORLD_NODES];
static pid_t bus_pid;
static char exe_dir[PATH_MAX];

static void exe_path(char *out, size_t n, const char *name)
{
    (void)snprintf(out, n, "%s/%s", exe_dir, name);
}

/* fork + exec argv; the child dies with the launcher (PDEATHSIG). */
static pid_t spawn(char *const argv[], const sigset_t *oldmask)
{
    pid_t parent = getpid();
    pid_t p = fork();
    if (p < 0) {
        perror(PROG ": fork");
        return -1;
    }
    if (p == 0) {
        (void)prctl(PR_SET_PDEATHSIG, SIGTERM);
        if (getppid() != parent)
            _exit(1);
        (void)sigprocmask(SIG_SETMASK, oldmask, NULL);
        execv(argv[0], argv);
        (void)fprintf(stderr, PROG ": %s: %s\n", argv[0], strerror(errno));
        _exit(127);
    }
    return p;
}

static double mono_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void describe_exit(char *buf, size_t n, int status)
{
    if (WIFEXITED(status))
        (void)snprintf(buf, n, "exited with status %d", WEXITSTATUS(status));
    else if (WIFSIGNALED(status))
        (void)snprintf(buf, n, "killed by signal %d (%s)", WTERMSIG(status),
                       strsignal(WTERMSIG(status)));
    else
        (void)snprintf(buf, n, "stopped");
}

/* Reap what has ended; returns 1 when the bus server ended. */
static int reap(int verbose, int stopping, int *bus_status)
{
    int bus_ended = 0;
    for (;;) {
        int status;
        pid_t p = waitpid(-1, &status, WNOHANG);
        if (p <= 0)
            break;
        char how[96];
        describe_exit(how, sizeof how, status);
        if (p == bus_pid) {
            bus_pid = 0;
            bus_ended = 1;
            *bus_status = status;
            if (verbose || (!stopping && !(WIFEXITED(status) && WEXITSTATUS(status) == 0)))
                (void)fprintf(stderr, PROG ": the bus (pid %d) %s\n", (int)p, how);
            continue;
        }
        for (unsigned k = 0; k < SP_WORLD_NODES; k++) {
            if (node_pid[k] == p) {
                node_pid[k] = 0;
                /* status 2: the bus went away (its end is reported with it) */
                int bus_gone = WIFEXITED(status) && WEXITSTATUS(status) == 2;
                if (!stopping && !bus_gone)
                    (void)fprintf(stderr, PROG ": node %u (pid %d) %s; the others go on\n",
                                  k + 1u, (int)p, how);
                else if (verbose)
                    (void)fprintf(stderr, PROG ": node %u (pid %d) %s\n", k + 1u, (int)p, how);
            }
        }
    }
    return bus_ended;
}

static unsigned nodes_alive(void)
{
    unsigned n = 0;
    for (unsigned k = 0; k < SP_WORLD_NODES; k++)
        n += node_pid[k] > 0;
    return n;
}

/* SIGTERM to every node, then (after 10 s) SIGKILL; then the bus. */
static void stop_all(int verbose)
{
    int dummy;
    for (unsigned k = 0; k < SP_WORLD_NODES; k++)
        if (node_pid[k] > 0)
            (void)kill(node_pid[k], SIGTERM);
    double t0 = mono_s();
    while (nodes_alive() > 0 && mono_s() - t0 < 10.0) {
        (void)reap(verbose, 1, &dummy);
        if (nodes_alive() > 0)
            (void)usleep(5000);
    }
    for (unsigned k = 0; k < SP_WORLD_NODES; k++) {
        if (node_pid[k] > 0) {
            (void)fprintf(stderr, PROG ": node %u (pid %d) did not stop: killed\n", k + 1u,
                          (int)node_pid[k]);
            (void)kill(node_pid[k], SIGKILL);
            (void)waitpid(node_pid[k], NULL, 0);
            node_pid[k] = 0;
        }
    }
    if (bus_pid > 0) {
        (void)kill(bus_pid, SIGTERM);
        t0 = mono_s();
        while (bus_pid > 0 && mono_s() - t0 < 3.0) {
            (void)reap(verbose, 1, &dummy);
            if (bus_pid > 0)
                (void)usleep(5000);
        }
        if (bus_pid > 0) {
            (void)kill(bus_pid, SIGKILL);
            (void)waitpid(bus_pid, NULL, 0);
            bus_pid = 0;
        }
    }
}

/* ---- main ---------------------------------------------------------------- */

int main(int argc, char **argv)
{
    const char *bus_spec = NULL, *log_path = NULL;
    long rate = FW_CFG_TICK_HZ, hosts = 0;
    int lockstep = 0, verbose = 0;
    double pose_deg[SP_ARM_JOINTS] = {180, 180, 180, 180, 180, 180};
    double fingers_mm = 0.0, ambient = 25.0, until_s = 0.0;
    /* the bus's own faults, from the start: its option and ctl command share the name */
    struct {
        const char *name;
        double pct;
    } busf[] = {{"drop", 0.0}, {"corrupt", 0.0}};
    const size_t n_busf = sizeof busf / sizeof busf[0];
    uint64_t seed = 1;
    simshm_fault_t faults[SIMSHM_MAX_FAULTS];
    unsigned n_faults = 0;
    double amb2[SP_WORLD_NODES], object_mm[SP_WORLD_FINGERS];
    uint64_t amb2_at[SP_WORLD_NODES];
    for (unsigned k = 0; k < SP_WORLD_NODES; k++) {
        amb2[k] = NAN;
        amb2_at[k] = 0;
    }
    for (unsigned k = 0; k < SP_WORLD_FINGERS; k++)
        object_mm[k] = NAN;

    static const struct option opts[] = {
        {"bus", required_argument, NULL, 'b'},     {"rate", required_argument, NULL, 'r'},
        {"clock", required_argument, NULL, 'c'},   {"pose", required_argument, NULL, 'p'},
        {"fingers", required_argument, NULL, 'g'}, {"fault", required_argument, NULL, 'f'},
        {"ambient", required_argument, NULL, 'a'}, {"object", required_argument, NULL, 'o'},
        {"log", required_argument, NULL, 'L'},     {"seed", required_argument, NULL, 's'},
        {"hosts", required_argument, NULL, 'H'},   {"until", required_argument, NULL, 'u'},
        {"verbose", no_argument, NULL, 'v'},       {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0}};
    int c;
    while ((c = getopt_long(argc, argv, "b:r:c:p:g:f:a:o:L:s:H:u:vh", opts, NULL)) != -1) {
        switch (c) {
        case 'b': {
            struct canbus_spec sp;
            char err[200];
            if (canbus_spec_parse(optarg, &sp, err, sizeof err) != 0) {
                (void)fprintf(stderr, PROG ": %s\n", err);
                return 1;
            }
            bus_spec = optarg;
            break;
        }
        case 'r':
            if (parse_long(optarg, 100, 20000, &rate) != 0 || 1000000L % rate != 0)
                return bad("rate (100-20000 Hz, a whole number of microseconds per period)",
                           optarg);
            break;
        case 'c':
            if (strcmp(optarg, "real") == 0)
                lockstep = 0;
            else if (strcmp(optarg, "lockstep") == 0)
                lockstep = 1;
            else
                return bad("clock (real or lockstep)", optarg);
            break;
        case 'p': {
            char buf[256];
            if (strlen(optarg) >= sizeof buf)
                return bad("pose", optarg);
            strcpy(buf, optarg);
            unsigned n = 0;
            char *save = NULL;
            for (char *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
                if (n == SP_ARM_JOINTS || parse_double(tok, -10000.0, 10000.0, &pose_deg[n]) != 0)
                    return bad("pose (six angles in degrees: Q1,...,Q6)", optarg);
                n++;
            }
            if (n != SP_ARM_JOINTS)
                return bad("pose (six angles in degrees: Q1,...,Q6)", optarg);
            break;
        }
        case 'g':
            if (parse_double(optarg, 0.0, JACO2_FINGER_TRAVEL_MM, &fingers_mm) != 0)
                return bad("finger travel (0-18.9 mm)", optarg);
            break;
        case 'f': {
            char body[128];
            uint64_t at;
            if (split_at(optarg, body, sizeof body, &at) != 0)
                return bad("fault", optarg);
            simshm_fault_t f = {0, 0, 0, at};
            long node;
            size_t bf = 0;
            while (bf < n_busf && !(strncmp(body, busf[bf].name, strlen(busf[bf].name)) == 0 &&
                                    body[strlen(busf[bf].name)] == ':'))
                bf++;
            if (bf < n_busf) {
                if (strchr(optarg, '@') ||
                    parse_double(body + strlen(busf[bf].name) + 1, 0.0, 100.0, &busf[bf].pct) != 0)
                    return bad("fault (drop:PCT or corrupt:PCT, 0-100, from the start)", optarg);
                break;
            } else if (strncmp(body, "cut:", 4) == 0) {
                if (parse_long(body + 4, 1, 9, &node) != 0)
                    return bad("fault (cut:NODE[@SEC], NODE 1-9)", optarg);
                f.kind = SIMSHM_FAULT_CUT;
            } else if (strncmp(body, "sensor:", 7) == 0) {
                char *colon = strchr(body + 7, ':');
                if (colon == NULL)
                    return bad("fault (sensor:NODE:KIND[@SEC])", optarg);
                *colon = '\0';
                if (parse_long(body + 7, 1, 9, &node) != 0)
                    return bad("fault (sensor:NODE:KIND[@SEC], NODE 1-9)", optarg);
                f.arg = sensor_mask(colon + 1);
                if (f.arg == 0)
                    return bad("fault (sensor kinds: encoder, current, temp, accel, torque, nvm)",
                               optarg);
                f.kind = SIMSHM_FAULT_SENSOR;
            } else {
                return bad("fault (sensor:NODE:KIND[@SEC], cut:NODE[@SEC], drop:PCT or corrupt:PCT)",
                           optarg);
            }
            if (n_faults == SIMSHM_MAX_FAULTS) {
                (void)fprintf(stderr, PROG ": at most %u faults\n", SIMSHM_MAX_FAULTS);
                return 1;
            }
            f.node = (uint32_t)node;
            faults[n_faults++] = f;
            break;
        }
        case 'a': {
            char body[64];
            uint64_t at;
            if (split_at(optarg, body, sizeof body, &at) != 0)
                return bad("ambient", optarg);
            char *colon = strchr(body, ':');
            double cdeg;
            if (colon == NULL) {
                if (strchr(optarg, '@') || parse_double(body, -40.0, 200.0, &ambient) != 0)
                    return bad("ambient (-40..200 degC, or NODE:C[@SEC])", optarg);
                break;
            }
            *colon = '\0';
            long node;
            if (parse_long(body, 1, 9, &node) != 0 || parse_double(colon + 1, -40.0, 200.0, &cdeg) != 0)
                return bad("ambient (NODE:C[@SEC], NODE 1-9, -40..200 degC)", optarg);
            amb2[node - 1] = cdeg;
            amb2_at[node - 1] = at;
            break;
        }
        case 'o': {
            long fnum;
            double mm;
            char buf[64];
            const char *colon = strchr(optarg, ':');
            if (colon == NULL || (size_t)(colon - optarg) >= sizeof buf)
                return bad("object (F:MM, finger 1-3, 0-18.9 mm)", optarg);
            memcpy(buf, optarg, (size_t)(colon - optarg));
            buf[colon - optarg] = '\0';
            if (parse_long(buf, 1, 3, &fnum) != 0 || parse_double(colon + 1, 0.0, JACO2_FINGER_TRAVEL_MM, &mm) != 0)
                return bad("object (F:MM, finger 1-3, 0-18.9 mm)", optarg);
            object_mm[fnum - 1] = mm;
            break;
        }
        case 'L': log_path = optarg; break;
        case 's': {
            char *end;
            errno = 0;
            unsigned long long v = strtoull(optarg, &end, 0);
            if (*optarg == '\0' || *end != '\0' || errno != 0 || optarg[0] == '-')
                return bad("seed", optarg);
            seed = v;
            break;
        }
        case 'H':
            if (parse_long(optarg, 0, 32, &hosts) != 0)
                return bad("hosts (0-32)", optarg);
            break;
        case 'u':
            if (parse_double(optarg, 0.001, 1e6, &until_s) != 0)
                return bad("until (seconds > 0)", optarg);
            break;
        case 'v': verbose = 1; break;
        case 'h': usage(stderr); return 0;
        default:
            usage(stderr);
            return 1;
        }
    }
    if (optind < argc) {
        (void)fprintf(stderr, PROG ": unexpected argument '%s'\n", argv[optind]);
        usage(stderr);
        return 1;
    }
    if (bus_spec == NULL) {
        (void)fprintf(stderr, PROG ": --bus is required\n");
        usage(stderr);
        return 1;
    }
    struct canbus_spec spec;
    char err[256];
    (void)canbus_spec_parse(bus_spec, &spec, err, sizeof err);
    const int is_sim = spec.kind == CANBUS_SIM;
    if (lockstep && !is_sim) {
        (void)fprintf(stderr, PROG ": --clock lockstep needs the simulated bus (--bus sim:PATH)\n");
        return 1;
    }
    for (size_t bf = 0; bf < n_busf; bf++)
        if (busf[bf].pct > 0.0 && !is_sim) {
            (void)fprintf(stderr, PROG ": --fault %s needs the simulated bus (--bus sim:PATH): a "
                                  "SocketCAN interface cannot do that on command\n", busf[bf].name);
            return 1;
        }
    if (hosts > 0 && !lockstep) {
        (void)fprintf(stderr, PROG ": --hosts only means something with --clock lockstep\n");
        return 1;
    }

    {
        char self[PATH_MAX];
        ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1u);
        if (n <= 0) {
            perror(PROG ": /proc/self/exe");
            return 1;
        }
        self[n] = '\0';
        char *slash = strrchr(self, '/');
        *slash = '\0';
        (void)snprintf(exe_dir, sizeof exe_dir, "%s", self);
    }

    /* ---- the shared segment ---- */
    int mfd = memfd_create("jaco2-sim", 0);
    if (mfd < 0 || ftruncate(mfd, (off_t)sizeof(simshm_t)) != 0) {
        perror(PROG ": memfd");
        return 1;
    }
    simshm_t *shm = mmap(NULL, sizeof(simshm_t), PROT_READ | PROT_WRITE, MAP_SHARED, mfd, 0);
    if (shm == MAP_FAILED) {
        perror(PROG ": mmap");
        return 1;
    }
    memset(shm, 0, sizeof *shm);
    double pose_rad[SP_ARM_JOINTS], finger_rad[SP_WORLD_FINGERS];
    for (unsigned i = 0; i < SP_ARM_JOINTS; i++)
        pose_rad[i] = pose_deg[i] * M_PI / 180.0;
    for (unsigned i = 0; i < SP_WORLD_FINGERS; i++)
        finger_rad[i] = sp_finger_rad_from_mm(fingers_mm);
    sp_err_t e = sp_world_init(&shm->world0, pose_rad, finger_rad, ambient, seed);
    if (e != SP_OK) {
        (void)fprintf(stderr, PROG ": the initial pose is not possible (%s: a joint beyond its "
                              "mechanical stop?)\n", sp_err_str(e));
        return 1;
    }
    for (unsigned f = 0; f < SP_WORLD_FINGERS; f++) {
        if (!isnan(object_mm[f]) && object_mm[f] < fingers_mm) {
            (void)fprintf(stderr, PROG ": the object of finger %u (%.2f mm) is inside the finger's "
                                  "start (%.2f mm)\n", f + 1u, object_mm[f], fingers_mm);
            return 1;
        }
    }
    shm->magic = SIMSHM_MAGIC;
    shm->version = SIMSHM_VERSION;
    shm->size = (uint32_t)sizeof(simshm_t);
    shm->period_us = (uint32_t)(1000000L / rate);
    shm->lockstep = (uint32_t)lockstep;
    shm->seed = seed;
    if (!lockstep) {
        struct timespec ts;
        clock_gettime(CLOCK_REALTIME, &ts);
        shm->t0_ns = (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
    }
    shm->n_faults = n_faults;
    memcpy(shm->fault, faults, sizeof faults[0] * n_faults);
    for (unsigned k = 0; k < SP_WORLD_NODES; k++) {
        simshm_node_t *nd = &shm->node[k];
        const sp_plant_t *pl = &shm->world0.plant[k];
        nd->ambient_C = ambient;
        nd->ambient2_C = amb2[k];
        nd->ambient_at_ns = amb2_at[k];
        nd->object_rad = k >= SP_ARM_JOINTS && !isnan(object_mm[k - SP_ARM_JOINTS])
                             ? sp_finger_rad_from_mm(object_mm[k - SP_ARM_JOINTS])
                             : (double)NAN;
        simshm_publish(nd, 0, pl->pos_rad, pl->vel_rad_s, pl->acc_rad_s2);
    }

    /* ---- signals: handled through a signalfd ---- */
    sigset_t mask, oldmask;
    sigemptyset(&mask);
    sigaddset(&mask, SIGINT);
    sigaddset(&mask, SIGTERM);
    sigaddset(&mask, SIGCHLD);
    sigaddset(&mask, SIGHUP);
    (void)sigprocmask(SIG_BLOCK, &mask, &oldmask);
    int sfd = signalfd(-1, &mask, SFD_CLOEXEC | SFD_NONBLOCK);
    if (sfd < 0) {
        perror(PROG ": signalfd");
        return 1;
    }
    (void)signal(SIGPIPE, SIG_IGN);

    /* ---- the bus ---- */
    int own_bus = 0;
    if (is_sim) {
        char reply[256];
        int r = canbus_ctl(spec.target, "time", reply, sizeof reply);
        if (r == 0) {
            if (verbose)
                (void)fprintf(stderr, PROG ": using the bus already serving %s\n", spec.target);
        } else {
            char busbin[PATH_MAX + 16], nbuf[32], ubuf[32], sbuf[32], dbuf[2][48];
            exe_path(busbin, sizeof busbin, "jaco2-bus");
            char *bargv[24];
            unsigned a = 0;
            bargv[a++] = busbin;
            if (lockstep) {
                bargv[a++] = (char *)"--lockstep";
                (void)snprintf(nbuf, sizeof nbuf, "%ld", (long)SP_WORLD_NODES + hosts);
                bargv[a++] = (char *)"--clients";
                bargv[a++] = nbuf;
                if (until_s > 0.0) {
                    (void)snprintf(ubuf, sizeof ubuf, "%.9g", until_s);
                    bargv[a++] = (char *)"--until";
                    bargv[a++] = ubuf;
                }
            }
            (void)snprintf(sbuf, sizeof sbuf, "%llu", (unsigned long long)seed);
            bargv[a++] = (char *)"--seed";
            bargv[a++] = sbuf;
            for (size_t bf = 0; bf < n_busf; bf++)
                if (busf[bf].pct > 0.0) {
                    (void)snprintf(dbuf[bf], sizeof dbuf[bf], "--%s=%.9g", busf[bf].name,
                                   busf[bf].pct);
                    bargv[a++] = dbuf[bf];
                }
            if (log_path) {
                bargv[a++] = (char *)"--log";
                bargv[a++] = (char *)log_path;
            }
            bargv[a++] = spec.target;
            bargv[a] = NULL;
            bus_pid = spawn(bargv, &oldmask);
            if (bus_pid < 0)
                return 1;
            own_bus = 1;
            double t0 = mono_s();
            while (canbus_ctl(spec.target, "time", reply, sizeof reply) != 0) {
                int st;
                if (waitpid(bus_pid, &st, WNOHANG) == bus_pid) {
                    (void)fprintf(stderr, PROG ": the bus did not start on %s\n", spec.target);
                    return 1;
                }
                if (mono_s() - t0 > 10.0) {
                    (void)fprintf(stderr, PROG ": the bus did not answer on %s\n", spec.target);
                    (void)kill(bus_pid, SIGKILL);
                    return 1;
                }
                (void)usleep(10000);
            }
        }
        if (!own_bus) {
            canbus_t *probe = canbus_open(bus_spec, NULL, err, sizeof err);
            if (probe == NULL) {
                (void)fprintf(stderr, PROG ": %s\n", err);
                return 1;
            }
            int ls = canbus_is_lockstep(probe);
            canbus_close(probe);
            if (ls != lockstep) {
                (void)fprintf(stderr, PROG ": the bus on %s runs a %s clock, not the %s clock asked "
                                      "for\n", spec.target, ls ? "lockstep" : "real-time",
                              lockstep ? "lockstep" : "real-time");
                return 1;
            }
            for (size_t bf = 0; bf < n_busf; bf++)
                if (busf[bf].pct > 0.0) {
                    char cmd[64];
                    (void)snprintf(cmd, sizeof cmd, "%s %.9g %llu", busf[bf].name, busf[bf].pct,
                                   (unsigned long long)seed);
                    if (canbus_ctl(spec.target, cmd, reply, sizeof reply) != 0) {
                        (void)fprintf(stderr, PROG ": %s: %s\n", cmd, reply);
                        return 1;
                    }
                }
        }
    }

    /* a logger where the bus cannot log itself (SocketCAN, a bus not started here) */
    canbus_t *logbus = NULL;
    FILE *logf = NULL;
    char ifname[CANBUS_PATH_MAX] = "sim0";
    if (log_path && !own_bus) {
        struct canbus_opts lo = {.name = "jaco2-sim-log"};
        logbus = canbus_open(bus_spec, &lo, err, sizeof err);
        if (logbus == NULL) {
            (void)fprintf(stderr, PROG ": %s\n", err);
            stop_all(verbose);
            return 1;
        }
        logf = fopen(log_path, "w");
        if (logf == NULL) {
            (void)fprintf(stderr, PROG ": %s: %s\n", log_path, strerror(errno));
            canbus_close(logbus);
            stop_all(verbose);
            return 1;
        }
        if (!is_sim)
            memcpy(ifname, spec.target, sizeof ifname);
    }

    /* ---- the nodes ---- */
    char nodebin[PATH_MAX + 16], fdbuf[16];
    exe_path(nodebin, sizeof nodebin, "jaco2-sim-node");
    (void)snprintf(fdbuf, sizeof fdbuf, "%d", mfd);
    double wall0 = mono_s();
    for (unsigned k = 0; k < SP_WORLD_NODES; k++) {
        char idbuf[8];
        (void)snprintf(idbuf, sizeof idbuf, "%u", k + 1u);
        char *nargv[] = {nodebin, (char *)"--shm-fd", fdbuf, (char *)"--id", idbuf,
                         (char *)"--bus", (char *)bus_spec, verbose ? (char *)"-v" : NULL, NULL};
        node_pid[k] = spawn(nargv, &oldmask);
        if (node_pid[k] < 0) {
            stop_all(verbose);
            return 1;
        }
    }
    (void)fprintf(stderr, PROG ": nine nodes on %s (%s clock, %ld Hz), pids", bus_spec,
                  lockstep ? "lockstep" : "real-time", rate);
    for (unsigned k = 0; k < SP_WORLD_NODES; k++)
        (void)fprintf(stderr, " %d", (int)node_pid[k]);
    (void)fprintf(stderr, "\n");

    /* ---- supervise ---- */
    int rc = 0, bus_status = 0, stop = 0;
    while (!stop) {
        struct pollfd pfd[2] = {{sfd, POLLIN, 0}, {logbus ? canbus_fd(logbus) : -1, POLLIN, 0}};
        int timeout = 200;
        (void)poll(pfd, 2, timeout);
        struct signalfd_siginfo si;
        while (read(sfd, &si, sizeof si) == (ssize_t)sizeof si) {
            if (si.ssi_signo == SIGINT || si.ssi_signo == SIGTERM || si.ssi_signo == SIGHUP) {
                if (verbose)
                    (void)fprintf(stderr, PROG ": %s: stopping\n", strsignal((int)si.ssi_signo));
                stop = 1;
            }
        }
        if (reap(verbose, 0, &bus_status)) {
            /* the bus ended: --until reached (lockstep), or it was stopped */
            int ok = WIFEXITED(bus_status) && WEXITSTATUS(bus_status) == 0;
            if (!ok)
                rc = 1;
            stop = 1;
        }
        if (nodes_alive() == 0 && !stop) {
            (void)fprintf(stderr, PROG ": every node has ended\n");
            rc = 1;
            stop = 1;
        }
        if (logbus) {
            struct canfd_frame f;
            struct canbus_meta meta;
            int r;
            while ((r = canbus_recv(logbus, &f, 0, &meta)) > CANBUS_TICK) {
                char line[CANLOG_LINE_MAX];
                size_t len = canlog_line(line, sizeof line, meta.time_ns, ifname, &f,
                                         r == (int)CANFD_MTU);
                (void)fwrite(line, 1, len, logf);
            }
            if (r < 0) {
                (void)fprintf(stderr, PROG ": log: %s\n", canbus_error(logbus));
                canbus_close(logbus);
                logbus = NULL;
            }
        }
        if (until_s > 0.0 && !lockstep && mono_s() - wall0 >= until_s)
            stop = 1;
        if (until_s > 0.0 && lockstep && !own_bus) {
            uint64_t steps = 0;
            for (unsigned k = 0; k < SP_WORLD_NODES; k++) {
                uint64_t s = atomic_load(&shm->node[k].steps);
                steps = s > steps ? s : steps;
            }
            if ((double)steps * (double)shm->period_us * 1e-6 >= until_s)
                stop = 1;
        }
    }
    double wall = mono_s() - wall0;
    /* simulated time: the steps of the node that got furthest (lockstep: the
     * bus's virtual time; real time: the nodes' steps since they started) */
    uint64_t steps = 0;
    for (unsigned k = 0; k < SP_WORLD_NODES; k++) {
        uint64_t s = atomic_load(&shm->node[k].steps);
        steps = s > steps ? s : steps;
    }
    stop_all(verbose);
    if (logf)
        (void)fclose(logf);
    if (logbus)
        canbus_close(logbus);
    if (lockstep) {
        double sim_s = (double)steps * (double)shm->period_us * 1e-6;
        (void)fprintf(stderr, PROG ": %.3f s of simulated time in %.3f s of real time (%.2fx real "
                              "time)\n", sim_s, wall, wall > 0 ? sim_s / wall : 0.0);
    } else {
        (void)fprintf(stderr, PROG ": ran %.3f s (real-time clock)\n", wall);
    }
    return rc;
}
