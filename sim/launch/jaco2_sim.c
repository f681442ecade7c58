/*
 * jaco2-sim -- the simulated JACO2 arm: nine node processes (IDs 1-9), each
 * the firmware core behind its CANopen stack on the simulated board of its
 * actuator, on a SocketCAN interface or on the simulated bus, sharing the
 * arm's state through one shared-memory segment (simshm.h).
 *
 * The launcher creates the segment, starts the simulated bus (sim:PATH with
 * nothing serving PATH yet), starts the nodes, logs frames where the bus
 * cannot, and supervises: a node that dies is reported and the others go
 * on; SIGINT/SIGTERM (or --until) stop every process it started. With
 * --one-process (lockstep) it starts one process instead of the bus and the
 * nodes: jaco2-sim-node --all, the bus with the nine nodes in it.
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
/* The finger travel as text, from the one source (jaco2_arm.h). */
#define STR_(x) #x
#define STR(x) STR_(x)
#define TRAVEL_MM STR(JACO2_FINGER_TRAVEL_MM)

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
        "  -b, --bus <bus>          " CANBUS_SPEC_FORMS "\n"
        "                           (sim: the simulated bus, started here unless one\n"
        "                           already serves PATH)\n"
        "  -r, --rate <hz>          control rate of every node (default %d, the\n"
        "                           firmware's; its control loop is tuned for it)\n"
        "  -c, --clock <clock>      real (default) or lockstep (virtual time, sim bus\n"
        "                           only; deterministic: same options, same frames)\n"
        "  -p, --pose <q1,...,q6>   initial joint angles in degrees (default 180 x 6)\n"
        "  -g, --fingers <mm>       initial finger opening travel 0-" TRAVEL_MM " mm (default 0)\n"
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
        "      --one-process        lockstep: the nine nodes and the bus in one process\n"
        "                           (the same frames, several times faster; a node is\n"
        "                           then no process of its own to kill)\n"
        "  -D, --dbitrate <bps>     a CAN FD bus (sim bus started here): this data\n"
        "                           bitrate beside the 1 Mbit/s arbitration, e.g.\n"
        "                           5000000; the nodes' and the host's PDOs are then\n"
        "                           CAN FD frames (default: classic CAN)\n"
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
        "  " PROG " -b sim:/tmp/b -o 1:10 -a 7:95@120\n"
        "  " PROG " -b sim:/tmp/b -D 5000000 -c lockstep -H 1   (CAN FD, 1/5 Mbit/s)\n",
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
static unsigned nodes_bus_gone; /* nodes that ended because the bus went away */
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
                nodes_bus_gone += (unsigned)bus_gone;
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

/* The bus's own faults, from the start: the option and the bus's ctl command
 * share the name. */
static const char *const bus_fault_name[] = {"drop", "corrupt"};
#define N_BUS_FAULTS (sizeof bus_fault_name / sizeof bus_fault_name[0])

/* What the command line asks for. */
struct sim_config {
    const char *bus_spec, *log_path;
    long rate, hosts;
    long dbitrate;           /* CAN FD data bitrate of the bus started here; 0: classic */
    int lockstep, verbose, one_process;
    double pose_deg[SP_ARM_JOINTS];
    double fingers_mm, ambient, until_s;
    double bus_fault_pct[N_BUS_FAULTS];
    uint64_t seed;
    simshm_fault_t faults[SIMSHM_MAX_FAULTS];
    unsigned n_faults;
    double amb2[SP_WORLD_NODES], object_mm[SP_WORLD_FINGERS];
    uint64_t amb2_at[SP_WORLD_NODES];
    struct canbus_spec spec; /* of bus_spec */
    int is_sim;
};

static void config_defaults(struct sim_config *c)
{
    memset(c, 0, sizeof *c);
    c->rate = FW_CFG_TICK_HZ;
    for (unsigned i = 0; i < SP_ARM_JOINTS; i++)
        c->pose_deg[i] = 180.0;
    c->ambient = 25.0;
    c->seed = 1;
    for (unsigned k = 0; k < SP_WORLD_NODES; k++)
        c->amb2[k] = NAN;
    for (unsigned k = 0; k < SP_WORLD_FINGERS; k++)
        c->object_mm[k] = NAN;
}

/* Each option parser: -1 when taken, else the exit status (the problem printed). */

static int parse_pose(struct sim_config *c, const char *arg)
{
    char buf[256];
    if (strlen(arg) >= sizeof buf)
        return bad("pose", arg);
    strcpy(buf, arg);
    unsigned n = 0;
    char *save = NULL;
    for (char *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        if (n == SP_ARM_JOINTS || parse_double(tok, -10000.0, 10000.0, &c->pose_deg[n]) != 0)
            return bad("pose (six angles in degrees: Q1,...,Q6)", arg);
        n++;
    }
    if (n != SP_ARM_JOINTS)
        return bad("pose (six angles in degrees: Q1,...,Q6)", arg);
    return -1;
}

static int parse_fault(struct sim_config *c, const char *arg)
{
    char body[128];
    uint64_t at;
    if (split_at(arg, body, sizeof body, &at) != 0)
        return bad("fault", arg);
    simshm_fault_t f = {0, 0, 0, at};
    long node;
    for (size_t bf = 0; bf < N_BUS_FAULTS; bf++) {
        const size_t len = strlen(bus_fault_name[bf]);
        if (strncmp(body, bus_fault_name[bf], len) != 0 || body[len] != ':')
            continue;
        if (strchr(arg, '@') || parse_double(body + len + 1, 0.0, 100.0, &c->bus_fault_pct[bf]) != 0)
            return bad("fault (drop:PCT or corrupt:PCT, 0-100, from the start)", arg);
        return -1;
    }
    if (strncmp(body, "cut:", 4) == 0) {
        if (parse_long(body + 4, 1, 9, &node) != 0)
            return bad("fault (cut:NODE[@SEC], NODE 1-9)", arg);
        f.kind = SIMSHM_FAULT_CUT;
    } else if (strncmp(body, "sensor:", 7) == 0) {
        char *colon = strchr(body + 7, ':');
        if (colon == NULL)
            return bad("fault (sensor:NODE:KIND[@SEC])", arg);
        *colon = '\0';
        if (parse_long(body + 7, 1, 9, &node) != 0)
            return bad("fault (sensor:NODE:KIND[@SEC], NODE 1-9)", arg);
        f.arg = sensor_mask(colon + 1);
        if (f.arg == 0)
            return bad("fault (sensor kinds: encoder, current, temp, accel, torque, nvm)", arg);
        f.kind = SIMSHM_FAULT_SENSOR;
    } else {
        return bad("fault (sensor:NODE:KIND[@SEC], cut:NODE[@SEC], drop:PCT or corrupt:PCT)", arg);
    }
    if (c->n_faults == SIMSHM_MAX_FAULTS) {
        (void)fprintf(stderr, PROG ": at most %u faults\n", SIMSHM_MAX_FAULTS);
        return 1;
    }
    f.node = (uint32_t)node;
    c->faults[c->n_faults++] = f;
    return -1;
}

static int parse_ambient(struct sim_config *c, const char *arg)
{
    char body[64];
    uint64_t at;
    if (split_at(arg, body, sizeof body, &at) != 0)
        return bad("ambient", arg);
    char *colon = strchr(body, ':');
    double cdeg;
    if (colon == NULL) {
        if (strchr(arg, '@') || parse_double(body, -40.0, 200.0, &c->ambient) != 0)
            return bad("ambient (-40..200 degC, or NODE:C[@SEC])", arg);
        return -1;
    }
    *colon = '\0';
    long node;
    if (parse_long(body, 1, 9, &node) != 0 || parse_double(colon + 1, -40.0, 200.0, &cdeg) != 0)
        return bad("ambient (NODE:C[@SEC], NODE 1-9, -40..200 degC)", arg);
    c->amb2[node - 1] = cdeg;
    c->amb2_at[node - 1] = at;
    return -1;
}

static int parse_object(struct sim_config *c, const char *arg)
{
    long fnum;
    double mm;
    char buf[64];
    const char *colon = strchr(arg, ':');
    if (colon == NULL || (size_t)(colon - arg) >= sizeof buf)
        return bad("object (F:MM, finger 1-3, 0-" TRAVEL_MM " mm)", arg);
    memcpy(buf, arg, (size_t)(colon - arg));
    buf[colon - arg] = '\0';
    if (parse_long(buf, 1, 3, &fnum) != 0 ||
        parse_double(colon + 1, 0.0, JACO2_FINGER_TRAVEL_MM, &mm) != 0)
        return bad("object (F:MM, finger 1-3, 0-" TRAVEL_MM " mm)", arg);
    c->object_mm[fnum - 1] = mm;
    return -1;
}

static int parse_option(struct sim_config *c, int opt, const char *arg)
{
    switch (opt) {
    case 'b': {
        struct canbus_spec sp;
        char err[200];
        if (canbus_spec_parse(arg, &sp, err, sizeof err) != 0) {
            (void)fprintf(stderr, PROG ": %s\n", err);
            return 1;
        }
        c->bus_spec = arg;
        return -1;
    }
    case 'r':
        if (parse_long(arg, 100, 20000, &c->rate) != 0 || 1000000L % c->rate != 0)
            return bad("rate (100-20000 Hz, a whole number of microseconds per period)", arg);
        return -1;
    case 'c':
        if (strcmp(arg, "real") == 0)
            c->lockstep = 0;
        else if (strcmp(arg, "lockstep") == 0)
            c->lockstep = 1;
        else
            return bad("clock (real or lockstep)", arg);
        return -1;
    case 'p': return parse_pose(c, arg);
    case 'g':
        if (parse_double(arg, 0.0, JACO2_FINGER_TRAVEL_MM, &c->fingers_mm) != 0)
            return bad("finger travel (0-" TRAVEL_MM " mm)", arg);
        return -1;
    case 'f': return parse_fault(c, arg);
    case 'a': return parse_ambient(c, arg);
    case 'o': return parse_object(c, arg);
    case 'L': c->log_path = arg; return -1;
    case 's': {
        char *end;
        errno = 0;
        unsigned long long v = strtoull(arg, &end, 0);
        if (*arg == '\0' || *end != '\0' || errno != 0 || arg[0] == '-')
            return bad("seed", arg);
        c->seed = v;
        return -1;
    }
    case 'H':
        if (parse_long(arg, 0, 32, &c->hosts) != 0)
            return bad("hosts (0-32)", arg);
        return -1;
    case 'u':
        if (parse_double(arg, 0.001, 1e6, &c->until_s) != 0)
            return bad("until (seconds > 0)", arg);
        return -1;
    case 'v': c->verbose = 1; return -1;
    case 'O': c->one_process = 1; return -1;
    case 'D':
        if (parse_long(arg, 1000000, 15000000, &c->dbitrate) != 0)
            return bad("dbitrate (1000000-15000000 bit/s)", arg);
        return -1;
    case 'h': usage(stderr); return 0;
    default: usage(stderr); return 1;
    }
}

/* What only the options together can say is wrong. -1, or the exit status. */
static int check_config(struct sim_config *c)
{
    if (c->bus_spec == NULL) {
        (void)fprintf(stderr, PROG ": --bus is required\n");
        usage(stderr);
        return 1;
    }
    char err[256];
    (void)canbus_spec_parse(c->bus_spec, &c->spec, err, sizeof err);
    c->is_sim = c->spec.kind == CANBUS_SIM;
    if (c->lockstep && !c->is_sim) {
        (void)fprintf(stderr, PROG ": --clock lockstep needs the simulated bus (--bus sim:PATH)\n");
        return 1;
    }
    for (size_t bf = 0; bf < N_BUS_FAULTS; bf++)
        if (c->bus_fault_pct[bf] > 0.0 && !c->is_sim) {
            (void)fprintf(stderr, PROG ": --fault %s needs the simulated bus (--bus sim:PATH): a "
                                  "SocketCAN interface cannot do that on command\n",
                          bus_fault_name[bf]);
            return 1;
        }
    if (c->hosts > 0 && !c->lockstep) {
        (void)fprintf(stderr, PROG ": --hosts only means something with --clock lockstep\n");
        return 1;
    }
    if (c->one_process && !c->lockstep) {
        (void)fprintf(stderr, PROG ": --one-process needs --clock lockstep (in real time each "
                              "node keeps its own timer in its own process)\n");
        return 1;
    }
    if (c->dbitrate > 0 && !c->is_sim) {
        (void)fprintf(stderr, PROG ": --dbitrate sets up the simulated bus (--bus sim:PATH); a "
                              "SocketCAN interface is CAN FD by its MTU (ip link set %s mtu 72)\n",
                      c->spec.target);
        return 1;
    }
    return -1;
}

static int parse_args(int argc, char **argv, struct sim_config *c)
{
    static const struct option opts[] = {
        {"bus", required_argument, NULL, 'b'},     {"rate", required_argument, NULL, 'r'},
        {"clock", required_argument, NULL, 'c'},   {"pose", required_argument, NULL, 'p'},
        {"fingers", required_argument, NULL, 'g'}, {"fault", required_argument, NULL, 'f'},
        {"ambient", required_argument, NULL, 'a'}, {"object", required_argument, NULL, 'o'},
        {"log", required_argument, NULL, 'L'},     {"seed", required_argument, NULL, 's'},
        {"hosts", required_argument, NULL, 'H'},   {"until", required_argument, NULL, 'u'},
        {"verbose", no_argument, NULL, 'v'},       {"help", no_argument, NULL, 'h'},
        {"one-process", no_argument, NULL, 'O'},   {"dbitrate", required_argument, NULL, 'D'},
        {NULL, 0, NULL, 0}};
    int opt;
    while ((opt = getopt_long(argc, argv, "b:r:c:p:g:f:a:o:L:s:H:u:D:vh", opts, NULL)) != -1) {
        int rc = parse_option(c, opt, optarg);
        if (rc >= 0)
            return rc;
    }
    if (optind < argc) {
        (void)fprintf(stderr, PROG ": unexpected argument '%s'\n", argv[optind]);
        usage(stderr);
        return 1;
    }
    return check_config(c);
}

/* exe_dir: the folder of this program (the nodes and the bus are beside it). */
static int find_exe_dir(void)
{
    char self[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1u);
    if (n <= 0) {
        perror(PROG ": /proc/self/exe");
        return -1;
    }
    self[n] = '\0';
    char *slash = strrchr(self, '/');
    *slash = '\0';
    (void)snprintf(exe_dir, sizeof exe_dir, "%s", self);
    return 0;
}

/* The nodes' shared segment with the initial world in it: the segment, or
 * NULL with the problem printed. *mfd: its file descriptor. */
static simshm_t *make_segment(const struct sim_config *c, int *mfd)
{
    *mfd = memfd_create("jaco2-sim", 0);
    if (*mfd < 0 || ftruncate(*mfd, (off_t)sizeof(simshm_t)) != 0) {
        perror(PROG ": memfd");
        return NULL;
    }
    simshm_t *shm = mmap(NULL, sizeof(simshm_t), PROT_READ | PROT_WRITE, MAP_SHARED, *mfd, 0);
    if (shm == MAP_FAILED) {
        perror(PROG ": mmap");
        return NULL;
    }
    memset(shm, 0, sizeof *shm);
    double pose_rad[SP_ARM_JOINTS], finger_rad[SP_WORLD_FINGERS];
    for (unsigned i = 0; i < SP_ARM_JOINTS; i++)
        pose_rad[i] = c->pose_deg[i] * M_PI / 180.0;
    for (unsigned i = 0; i < SP_WORLD_FINGERS; i++)
        finger_rad[i] = sp_finger_rad_from_mm(c->fingers_mm);
    sp_err_t e = sp_world_init(&shm->world0, pose_rad, finger_rad, c->ambient, c->seed);
    if (e != SP_OK) {
        (void)fprintf(stderr, PROG ": the initial pose is not possible (%s: a joint beyond its "
                              "mechanical stop?)\n", sp_err_str(e));
        return NULL;
    }
    for (unsigned f = 0; f < SP_WORLD_FINGERS; f++) {
        if (!isnan(c->object_mm[f]) && c->object_mm[f] < c->fingers_mm) {
            (void)fprintf(stderr, PROG ": the object of finger %u (%.2f mm) is inside the finger's "
                                  "start (%.2f mm)\n", f + 1u, c->object_mm[f], c->fingers_mm);
            return NULL;
        }
    }
    shm->magic = SIMSHM_MAGIC;
    shm->version = SIMSHM_VERSION;
    shm->size = (uint32_t)sizeof(simshm_t);
    shm->period_us = (uint32_t)(1000000L / c->rate);
    shm->lockstep = (uint32_t)c->lockstep;
    shm->seed = c->seed;
    if (!c->lockstep) {
        struct timespec ts;
        clock_gettime(CLOCK_REALTIME, &ts);
        shm->t0_ns = (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
    }
    shm->n_faults = c->n_faults;
    memcpy(shm->fault, c->faults, sizeof c->faults[0] * c->n_faults);
    for (unsigned k = 0; k < SP_WORLD_NODES; k++) {
        simshm_node_t *nd = &shm->node[k];
        const sp_plant_t *pl = &shm->world0.plant[k];
        nd->ambient_C = c->ambient;
        nd->ambient2_C = c->amb2[k];
        nd->ambient_at_ns = c->amb2_at[k];
        nd->object_rad = k >= SP_ARM_JOINTS && !isnan(c->object_mm[k - SP_ARM_JOINTS])
                             ? sp_finger_rad_from_mm(c->object_mm[k - SP_ARM_JOINTS])
                             : (double)NAN;
        simshm_publish(nd, 0, pl->pos_rad, pl->vel_rad_s, pl->acc_rad_s2);
    }
    return shm;
}

/* Starts jaco2-bus on the sim path (--one-process: jaco2-sim-node --all,
 * the bus with the nine nodes in it) and waits for it to answer: 0, or -1. */
static int spawn_bus(const struct sim_config *c, int mfd, const sigset_t *oldmask)
{
    char reply[256];
    char busbin[PATH_MAX + 16], nbuf[32], ubuf[32], sbuf[32], dbuf[N_BUS_FAULTS][48], fdbuf[16],
        dbr[32];
    exe_path(busbin, sizeof busbin, c->one_process ? "jaco2-sim-node" : "jaco2-bus");
    char *bargv[32];
    unsigned a = 0;
    bargv[a++] = busbin;
    if (c->one_process) {
        (void)snprintf(fdbuf, sizeof fdbuf, "%d", mfd);
        bargv[a++] = (char *)"--shm-fd";
        bargv[a++] = fdbuf;
        bargv[a++] = (char *)"--all";
        if (c->verbose)
            bargv[a++] = (char *)"--verbose";
        bargv[a++] = (char *)"--"; /* the bus's options follow */
    }
    if (c->lockstep) {
        bargv[a++] = (char *)"--lockstep";
        (void)snprintf(nbuf, sizeof nbuf, "%ld", (long)SP_WORLD_NODES + c->hosts);
        bargv[a++] = (char *)"--clients";
        bargv[a++] = nbuf;
        if (c->until_s > 0.0) {
            (void)snprintf(ubuf, sizeof ubuf, "%.9g", c->until_s);
            bargv[a++] = (char *)"--until";
            bargv[a++] = ubuf;
        }
    }
    if (c->dbitrate > 0) {
        (void)snprintf(dbr, sizeof dbr, "%ld", c->dbitrate);
        bargv[a++] = (char *)"--dbitrate";
        bargv[a++] = dbr;
    }
    (void)snprintf(sbuf, sizeof sbuf, "%llu", (unsigned long long)c->seed);
    bargv[a++] = (char *)"--seed";
    bargv[a++] = sbuf;
    for (size_t bf = 0; bf < N_BUS_FAULTS; bf++)
        if (c->bus_fault_pct[bf] > 0.0) {
            (void)snprintf(dbuf[bf], sizeof dbuf[bf], "--%s=%.9g", bus_fault_name[bf],
                           c->bus_fault_pct[bf]);
            bargv[a++] = dbuf[bf];
        }
    if (c->log_path) {
        bargv[a++] = (char *)"--log";
        bargv[a++] = (char *)c->log_path;
    }
    bargv[a++] = (char *)c->spec.target;
    bargv[a] = NULL;
    bus_pid = spawn(bargv, oldmask);
    if (bus_pid < 0)
        return -1;
    if (c->one_process)
        return 0; /* nothing waits to join it: it may be done before it would answer */
    double t0 = mono_s();
    while (canbus_ctl(c->spec.target, "time", reply, sizeof reply) != 0) {
        int st;
        if (waitpid(bus_pid, &st, WNOHANG) == bus_pid) {
            (void)fprintf(stderr, PROG ": the bus did not start on %s\n", c->spec.target);
            return -1;
        }
        if (mono_s() - t0 > 10.0) {
            (void)fprintf(stderr, PROG ": the bus did not answer on %s\n", c->spec.target);
            (void)kill(bus_pid, SIGKILL);
            return -1;
        }
        (void)usleep(10000);
    }
    return 0;
}

/* A bus already serving the sim path: its clock must be the one asked for;
 * it gets the bus faults asked for. 0, or -1. */
static int use_running_bus(const struct sim_config *c)
{
    char err[256], reply[256];
    canbus_t *probe = canbus_open(c->bus_spec, NULL, err, sizeof err);
    if (probe == NULL) {
        (void)fprintf(stderr, PROG ": %s\n", err);
        return -1;
    }
    int ls = canbus_is_lockstep(probe);
    canbus_close(probe);
    if (ls != c->lockstep) {
        (void)fprintf(stderr, PROG ": the bus on %s runs a %s clock, not the %s clock asked "
                              "for\n", c->spec.target, ls ? "lockstep" : "real-time",
                      c->lockstep ? "lockstep" : "real-time");
        return -1;
    }
    for (size_t bf = 0; bf < N_BUS_FAULTS; bf++)
        if (c->bus_fault_pct[bf] > 0.0) {
            char cmd[64];
            (void)snprintf(cmd, sizeof cmd, "%s %.9g %llu", bus_fault_name[bf], c->bus_fault_pct[bf],
                           (unsigned long long)c->seed);
            if (canbus_ctl(c->spec.target, cmd, reply, sizeof reply) != 0) {
                (void)fprintf(stderr, PROG ": %s: %s\n", cmd, reply);
                return -1;
            }
        }
    return 0;
}

/* The simulated bus: the one serving the path, or one started here
 * (*own_bus). SocketCAN needs nothing. 0, or -1. */
static int start_bus(const struct sim_config *c, int mfd, const sigset_t *oldmask, int *own_bus)
{
    *own_bus = 0;
    if (!c->is_sim)
        return 0;
    char reply[256];
    if (canbus_ctl(c->spec.target, "time", reply, sizeof reply) == 0) {
        if (c->one_process) {
            (void)fprintf(stderr, PROG ": --one-process starts the bus itself, but one already "
                                  "serves %s: stop it, or leave --one-process out\n",
                          c->spec.target);
            return -1;
        }
        if (c->verbose)
            (void)fprintf(stderr, PROG ": using the bus already serving %s\n", c->spec.target);
        if (c->dbitrate > 0)
            (void)fprintf(stderr, PROG ": the bus already serving %s keeps its own bit rates "
                                  "(--dbitrate is for a bus started here)\n", c->spec.target);
        return use_running_bus(c);
    }
    if (spawn_bus(c, mfd, oldmask) != 0)
        return -1;
    *own_bus = 1;
    return 0;
}

/* A logger where the bus cannot log itself (SocketCAN, a bus not started here). */
struct logger {
    canbus_t *bus;
    FILE *f;
    char ifname[CANBUS_PATH_MAX];
};

static int open_logger(const struct sim_config *c, int own_bus, struct logger *lg)
{
    char err[256];
    memset(lg, 0, sizeof *lg);
    strcpy(lg->ifname, "sim0");
    if (!c->log_path || own_bus)
        return 0;
    struct canbus_opts lo = {.name = "jaco2-sim-log"};
    lg->bus = canbus_open(c->bus_spec, &lo, err, sizeof err);
    if (lg->bus == NULL) {
        (void)fprintf(stderr, PROG ": %s\n", err);
        return -1;
    }
    lg->f = fopen(c->log_path, "w");
    if (lg->f == NULL) {
        (void)fprintf(stderr, PROG ": %s: %s\n", c->log_path, strerror(errno));
        canbus_close(lg->bus);
        lg->bus = NULL;
        return -1;
    }
    if (!c->is_sim)
        memcpy(lg->ifname, c->spec.target, sizeof lg->ifname);
    return 0;
}

/* Writes every frame waiting for the logger; a broken logger is closed. */
static void drain_log(struct logger *lg)
{
    if (!lg->bus)
        return;
    struct canfd_frame f;
    struct canbus_meta meta;
    int r;
    while ((r = canbus_recv(lg->bus, &f, 0, &meta)) > CANBUS_TICK) {
        char line[CANLOG_LINE_MAX];
        size_t len = canlog_line(line, sizeof line, meta.time_ns, lg->ifname, &f,
                                 r == (int)CANFD_MTU);
        (void)fwrite(line, 1, len, lg->f);
    }
    if (r < 0) {
        (void)fprintf(stderr, PROG ": log: %s\n", canbus_error(lg->bus));
        canbus_close(lg->bus);
        lg->bus = NULL;
    }
}

static int start_nodes(const struct sim_config *c, int mfd, const sigset_t *oldmask)
{
    char nodebin[PATH_MAX + 16], fdbuf[16];
    exe_path(nodebin, sizeof nodebin, "jaco2-sim-node");
    (void)snprintf(fdbuf, sizeof fdbuf, "%d", mfd);
    for (unsigned k = 0; k < SP_WORLD_NODES; k++) {
        char idbuf[8];
        (void)snprintf(idbuf, sizeof idbuf, "%u", k + 1u);
        char *nargv[] = {nodebin, (char *)"--shm-fd", fdbuf, (char *)"--id", idbuf,
                         (char *)"--bus", (char *)c->bus_spec, c->verbose ? (char *)"-v" : NULL,
                         NULL};
        node_pid[k] = spawn(nargv, oldmask);
        if (node_pid[k] < 0)
            return -1;
    }
    (void)fprintf(stderr, PROG ": nine nodes on %s (%s clock, %ld Hz), pids", c->bus_spec,
                  c->lockstep ? "lockstep" : "real-time", c->rate);
    for (unsigned k = 0; k < SP_WORLD_NODES; k++)
        (void)fprintf(stderr, " %d", (int)node_pid[k]);
    (void)fprintf(stderr, "\n");
    return 0;
}

/* The steps of the node that got furthest. */
static uint64_t max_steps(simshm_t *shm)
{
    uint64_t steps = 0;
    for (unsigned k = 0; k < SP_WORLD_NODES; k++) {
        uint64_t s = atomic_load(&shm->node[k].steps);
        steps = s > steps ? s : steps;
    }
    return steps;
}

/* Until a signal, the bus's end, every node's end or --until: reaps and
 * reports ended processes, logs frames. The exit status. */
static int supervise(const struct sim_config *c, simshm_t *shm, int sfd, int own_bus,
                     struct logger *lg, double wall0)
{
    int rc = 0, bus_status = 0, stop = 0;
    double bus_gone_at = 0.0;
    while (!stop) {
        struct pollfd pfd[2] = {{sfd, POLLIN, 0}, {lg->bus ? canbus_fd(lg->bus) : -1, POLLIN, 0}};
        (void)poll(pfd, 2, 200);
        struct signalfd_siginfo si;
        while (read(sfd, &si, sizeof si) == (ssize_t)sizeof si) {
            if (si.ssi_signo == SIGINT || si.ssi_signo == SIGTERM || si.ssi_signo == SIGHUP) {
                if (c->verbose)
                    (void)fprintf(stderr, PROG ": %s: stopping\n", strsignal((int)si.ssi_signo));
                stop = 1;
            }
        }
        if (reap(c->verbose, 0, &bus_status)) {
            /* the bus ended: --until reached (lockstep), or it was stopped */
            int ok = WIFEXITED(bus_status) && WEXITSTATUS(bus_status) == 0;
            if (!ok)
                rc = 1;
            stop = 1;
        }
        /* every node saw the bus go (--until): its end is reaped soon */
        int bus_ending = nodes_bus_gone == SP_WORLD_NODES && bus_pid > 0;
        if (bus_ending && bus_gone_at == 0.0)
            bus_gone_at = mono_s();
        if (bus_ending && mono_s() - bus_gone_at < 5.0)
            continue;
        if (nodes_alive() == 0 && !stop && !c->one_process) {
            (void)fprintf(stderr, PROG ": every node has ended\n");
            rc = 1;
            stop = 1;
        }
        drain_log(lg);
        if (c->until_s > 0.0 && !c->lockstep && mono_s() - wall0 >= c->until_s)
            stop = 1;
        if (c->until_s > 0.0 && c->lockstep && !own_bus &&
            (double)max_steps(shm) * (double)shm->period_us * 1e-6 >= c->until_s)
            stop = 1;
    }
    return rc;
}

int main(int argc, char **argv)
{
    static struct sim_config cfg;
    struct sim_config *c = &cfg;
    config_defaults(c);
    int rc = parse_args(argc, argv, c);
    if (rc >= 0)
        return rc;
    if (find_exe_dir() != 0)
        return 1;
    int mfd;
    simshm_t *shm = make_segment(c, &mfd);
    if (shm == NULL)
        return 1;

    /* signals: handled through a signalfd */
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

    int own_bus;
    if (start_bus(c, mfd, &oldmask, &own_bus) != 0)
        return 1;
    struct logger lg;
    if (open_logger(c, own_bus, &lg) != 0) {
        stop_all(c->verbose);
        return 1;
    }
    double wall0 = mono_s();
    if (c->one_process)
        (void)fprintf(stderr, PROG ": nine nodes on %s (lockstep clock, %ld Hz), in one process "
                              "with the bus, pid %d\n", c->bus_spec, c->rate, (int)bus_pid);
    else if (start_nodes(c, mfd, &oldmask) != 0) {
        stop_all(c->verbose);
        return 1;
    }
    rc = supervise(c, shm, sfd, own_bus, &lg, wall0);
    double wall = mono_s() - wall0;
    /* simulated time: the steps of the node that got furthest (lockstep: the
     * bus's virtual time; real time: the nodes' steps since they started) */
    uint64_t steps = max_steps(shm);
    stop_all(c->verbose);
    if (lg.f)
        (void)fclose(lg.f);
    if (lg.bus)
        canbus_close(lg.bus);
    if (c->lockstep) {
        double sim_s = (double)steps * (double)shm->period_us * 1e-6;
        (void)fprintf(stderr, PROG ": %.3f s of simulated time in %.3f s of real time (%.2fx real "
                              "time)\n", sim_s, wall, wall > 0 ? sim_s / wall : 0.0);
    } else {
        (void)fprintf(stderr, PROG ": ran %.3f s (real-time clock)\n", wall);
    }
    return rc;
}
