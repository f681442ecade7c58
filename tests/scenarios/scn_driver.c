/*
 * scn_driver -- the integration scenarios of the simulated arm, driven over
 * CAN with CANopen (NMT, SDO, SYNC, TPDOs, EMCY) like a host would, against
 * build/bin/jaco2-sim on a sim bus (lockstep participant "host": the
 * scenario is part of the deterministic run) or on a SocketCAN interface.
 *
 *   scn_driver --bus SPEC SCENARIO      SCENARIO: hold speed finger thermal
 *                                       limit torque
 *
 * Every check prints "ok"/"FAIL" with the figures; the last line is
 * "SCENARIO: N passed, N failed"; exit 1 when a check failed or the run
 * could not go on. Predictions come from the host's kinematics
 * (host/kin/jaco2_kin_c.h), not from the simulator's own arm model.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>

#include "canbus.h"
#include "jaco2_arm.h"
#include "jaco2_kin_c.h"

#define PERIOD_NS 1000000ull
#define DEG (3.14159265358979323846 / 180.0)
/* A finger position (mdeg of its motor) in mm of travel. */
#define MM_PER_MDEG (JACO2_FINGER_TRAVEL_MM / JACO2_FINGER_TRAVEL_MDEG)

static canbus_t *bus;
static uint64_t now_ns;
static int passed, failed;
static const char *scn_name;

/* what the nodes report */
typedef struct {
    int32_t pos_mdeg, vel_mdeg_s;    /* TPDO2 */
    int16_t cur_pm, torque_pm, temp_dC, derate_pm; /* TPDO3 */
    int16_t acc[3];                  /* TPDO4 */
    uint16_t sw;                     /* TPDO1 */
    uint64_t t2_ns;                  /* time of the last TPDO2 */
    unsigned n_emcy;
    uint16_t emcy[64];
    uint64_t emcy_t[64];
    int hb_state;
} node_rep_t;
static node_rep_t rep[10];

/* a pending SDO answer */
static int sdo_node, sdo_done;
static uint8_t sdo_resp[8];

static void check(int ok, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    (void)printf("%s ", ok ? "ok  " : "FAIL");
    (void)vprintf(fmt, ap);
    (void)printf("\n");
    va_end(ap);
    (void)fflush(stdout);
    if (ok)
        passed++;
    else
        failed++;
}

static void die(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    (void)printf("FAIL ");
    (void)vprintf(fmt, ap);
    (void)printf("\n%s: %d passed, %d failed\n", scn_name, passed, failed + 1);
    va_end(ap);
    canbus_close(bus);
    exit(1);
}

static int16_t le16(const uint8_t *p) { return (int16_t)(uint16_t)(p[0] | (p[1] << 8)); }
static int32_t le32(const uint8_t *p)
{
    return (int32_t)((uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) |
                     ((uint32_t)p[3] << 24));
}

static void handle(const struct canfd_frame *f, const struct canbus_meta *m)
{
    uint32_t id = f->can_id & CAN_SFF_MASK;
    unsigned node = id & 0x7Fu, fn = id & 0x780u;
    if (node < 1 || node > 9 || (f->can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)))
        return;
    node_rep_t *r = &rep[node];
    if (fn == 0x080u && f->len >= 2) {
        if (r->n_emcy < 64) {
            r->emcy[r->n_emcy] = (uint16_t)le16(f->data);
            r->emcy_t[r->n_emcy] = m->time_ns;
            r->n_emcy++;
        }
    } else if (fn == 0x180u && f->len >= 2) {
        r->sw = (uint16_t)le16(f->data);
    } else if (fn == 0x280u && f->len >= 8) {
        r->pos_mdeg = le32(f->data);
        r->vel_mdeg_s = le32(f->data + 4);
        r->t2_ns = m->time_ns;
    } else if (fn == 0x380u && f->len >= 8) {
        r->cur_pm = le16(f->data);
        r->torque_pm = le16(f->data + 2);
        r->temp_dC = le16(f->data + 4);
        r->derate_pm = le16(f->data + 6);
    } else if (fn == 0x480u && f->len >= 6) {
        for (int i = 0; i < 3; i++)
            r->acc[i] = le16(f->data + 2 * i);
    } else if (fn == 0x580u && (int)node == sdo_node && f->len == 8) {
        memcpy(sdo_resp, f->data, 8);
        sdo_done = 1;
    } else if (fn == 0x700u && f->len >= 1) {
        r->hb_state = f->data[0];
    }
}

static void send_frame(uint32_t id, const uint8_t *data, uint8_t len)
{
    struct can_frame f;
    memset(&f, 0, sizeof f);
    f.can_id = id;
    f.len = len;
    if (len)
        memcpy(f.data, data, len);
    if (canbus_send(bus, &f, CAN_MTU) != 0)
        die("send %03X: %s", id, canbus_error(bus));
}

/* One 1 ms step: done with now, read frames until the next tick. */
static int sync_every_ms;
static uint64_t step_count;
static void step(void)
{
    if (canbus_done(bus, now_ns + PERIOD_NS) != 0)
        die("bus: %s", canbus_error(bus));
    struct canfd_frame f;
    struct canbus_meta m;
    int r;
    while ((r = canbus_recv(bus, &f, 5000, &m)) > CANBUS_TICK)
        handle(&f, &m);
    if (r == 0)
        die("no tick from the bus within 5 s");
    if (r < 0)
        die("bus: %s", canbus_error(bus));
    now_ns = m.time_ns;
    if (!canbus_is_lockstep(bus)) /* late: the tick came before the frames */
        while ((r = canbus_recv(bus, &f, 0, &m)) > CANBUS_TICK)
            handle(&f, &m);
    step_count++;
    if (sync_every_ms > 0 && step_count % (uint64_t)sync_every_ms == 0)
        send_frame(0x080, NULL, 0);
}

static void wait_ms(unsigned ms)
{
    for (unsigned i = 0; i < ms; i++)
        step();
}

static uint64_t start_ns;
static double t_s(void) { return (double)(now_ns - start_ns) * 1e-9; }

/* Expedited SDO; returns the abort code (0 = done). */
static uint32_t sdo_xfer(int node, uint8_t cmd, uint16_t idx, uint8_t sub, uint32_t val,
                         uint32_t *out)
{
    uint8_t d[8] = {cmd, (uint8_t)idx, (uint8_t)(idx >> 8), sub, (uint8_t)val,
                    (uint8_t)(val >> 8), (uint8_t)(val >> 16), (uint8_t)(val >> 24)};
    sdo_node = node;
    sdo_done = 0;
    send_frame(0x600u + (uint32_t)node, d, 8);
    for (int i = 0; i < 5000 && !sdo_done; i++)
        step();
    sdo_node = 0;
    if (!sdo_done)
        die("node %d: no SDO answer for %04X:%u", node, idx, sub);
    if (sdo_resp[0] == 0x80)
        return (uint32_t)le32(sdo_resp + 4);
    if (out) {
        /* expedited upload: sign-extend by the size given (INTEGER8/16) */
        unsigned unused = (sdo_resp[0] & 0x03u) == 0x03u ? (sdo_resp[0] >> 2) & 3u : 0u;
        int32_t v = le32(sdo_resp + 4);
        if (unused == 2u)
            v = le16(sdo_resp + 4);
        else if (unused == 3u)
            v = (int8_t)sdo_resp[4];
        *out = (uint32_t)v;
    }
    return 0;
}

static uint32_t sdo_write(int node, uint16_t idx, uint8_t sub, uint32_t val, int size)
{
    uint8_t cmd = size == 1 ? 0x2F : size == 2 ? 0x2B : 0x23;
    return sdo_xfer(node, cmd, idx, sub, val, NULL);
}

static void sdo_write_ok(int node, uint16_t idx, uint8_t sub, uint32_t val, int size)
{
    uint32_t ab = sdo_write(node, idx, sub, val, size);
    if (ab != 0)
        die("node %d: SDO write %04X:%u = %u aborted 0x%08X", node, idx, sub, val, ab);
}

static int32_t sdo_read_ok(int node, uint16_t idx, uint8_t sub)
{
    uint32_t v = 0;
    uint32_t ab = sdo_xfer(node, 0x40, idx, sub, 0, &v);
    if (ab != 0)
        die("node %d: SDO read %04X:%u aborted 0x%08X", node, idx, sub, ab);
    return (int32_t)v;
}

static int emcy_seen(int node, uint16_t code)
{
    for (unsigned i = 0; i < rep[node].n_emcy; i++)
        if (rep[node].emcy[i] == code)
            return 1;
    return 0;
}

/* NMT start, then the CiA 402 enable sequence in the given mode. */
static void start_and_enable(int node, int mode)
{
    uint8_t nmt[2] = {0x01, (uint8_t)node};
    send_frame(0x000, nmt, 2);
    step();
    sdo_write_ok(node, 0x6060, 0, (uint32_t)mode, 1);
    sdo_write_ok(node, 0x6040, 0, 0x06, 2);
    sdo_write_ok(node, 0x6040, 0, 0x07, 2);
    sdo_write_ok(node, 0x6040, 0, 0x0F, 2);
    uint16_t sw = (uint16_t)sdo_read_ok(node, 0x6041, 0);
    if ((sw & 0x6F) != 0x27)
        die("node %d: not operation enabled after the enable sequence (statusword 0x%04X)", node,
            sw);
}

/* Profile position: a new set-point (absolute, change immediately). */
static void pp_move(int node, int32_t target_mdeg)
{
    sdo_write_ok(node, 0x607A, 0, (uint32_t)target_mdeg, 4);
    sdo_write_ok(node, 0x6040, 0, 0x0F, 2);
    sdo_write_ok(node, 0x6040, 0, 0x3F, 2); /* bit 4 new set-point, bit 5 immediately */
    sdo_write_ok(node, 0x6040, 0, 0x0F, 2);
}

/* ---- scenarios --------------------------------------------------------- */

static const double reset_pose[6] = {180, 180, 180, 180, 180, 180};

static void scn_hold(void)
{
    for (int n = 1; n <= 6; n++)
        start_and_enable(n, 1);
    sync_every_ms = 10;
    wait_ms(1500);
    int32_t p0[7];
    for (int n = 1; n <= 6; n++)
        p0[n] = rep[n].pos_mdeg;
    wait_ms(1000);
    int32_t worst = 0;
    for (int n = 1; n <= 6; n++) {
        int32_t dev = abs(rep[n].pos_mdeg - 180000), drift = abs(rep[n].pos_mdeg - p0[n]);
        if (dev > worst)
            worst = dev;
        check(dev <= 100 && drift <= 20,
              "joint %d holds still at 180 deg: %.3f deg, drift %.3f deg over 1 s", n,
              rep[n].pos_mdeg / 1000.0, drift / 1000.0);
        check(abs(rep[n].vel_mdeg_s) <= 200, "joint %d velocity %.3f deg/s", n,
              rep[n].vel_mdeg_s / 1000.0);
    }
    double q[6], acc[6][3];
    for (int i = 0; i < 6; i++)
        q[i] = reset_pose[i] * DEG;
    if (jaco2_kin_at_rest(q, NULL, NULL, NULL, acc) != 0)
        die("kinematics refused the reset pose");
    for (int n = 1; n <= 6; n++) {
        double a[3], na = 0, dot = 0, ng = 0;
        for (int i = 0; i < 3; i++) {
            a[i] = (double)sdo_read_ok(n, 0x2020, (uint8_t)(i + 1)) / 1000.0;
            na += a[i] * a[i];
            ng += acc[n - 1][i] * acc[n - 1][i];
            dot += a[i] * acc[n - 1][i];
        }
        na = sqrt(na);
        ng = sqrt(ng);
        double ang = acos(fmin(1.0, fmax(-1.0, dot / (na * ng)))) / DEG;
        check(fabs(na - 9.80665) < 0.1 && ang < 1.0,
              "joint %d accelerometer (%.3f, %.3f, %.3f) m/s^2: |a| = %.3f (1 g = 9.807), "
              "%.2f deg from the kinematics' (%.2f, %.2f, %.2f)",
              n, a[0], a[1], a[2], na, ang, acc[n - 1][0], acc[n - 1][1], acc[n - 1][2]);
    }
}

/* A move far beyond what the speed cap allows in one step: CSP with a target
 * jump (the core's trajectory caps the speed), measured from the reported
 * positions during the cruise. */
static void speed_case(int node, int32_t from, int32_t to, double cap_deg_s)
{
    start_and_enable(node, 8);
    sync_every_ms = 5;
    wait_ms(200);
    double vmax = 0;
    sdo_write_ok(node, 0x607A, 0, (uint32_t)to, 4);
    /* record (t, pos) from TPDO2 until arrival */
    double ts[4000], ps[4000], vs[4000];
    unsigned n = 0;
    uint64_t last = 0;
    double dist = fabs((double)(to - from)) / 1000.0;
    unsigned budget = (unsigned)(dist / cap_deg_s * 1000.0) + 6000; /* slack for a late node */
    /* until it has arrived and been still there for 300 ms (of the driver's
     * clock: a node running late reports its arrival late), or the budget */
    unsigned still = 0;
    for (unsigned i = 0; i < budget && still < 300; i++) {
        step();
        still = abs(rep[node].pos_mdeg - to) <= 50 && abs(rep[node].vel_mdeg_s) <= 100 ? still + 1u
                                                                                     : 0u;
        if (rep[node].t2_ns != last && n < 4000) {
            last = rep[node].t2_ns;
            ts[n] = (double)last * 1e-9;
            ps[n] = rep[node].pos_mdeg / 1000.0;
            double v = fabs(rep[node].vel_mdeg_s / 1000.0);
            vs[n] = v;
            if (v > vmax)
                vmax = v;
            n++;
        }
    }
    if (n < 20)
        die("node %d: too few position reports (%u)", node, n);
    /* cruise: the middle 60 % of the travel */
    unsigned a = 0, b = 0;
    for (unsigned i = 0; i < n; i++) {
        double done = fabs(ps[i] - from / 1000.0) / dist;
        if (a == 0 && done >= 0.2)
            a = i;
        if (done <= 0.8)
            b = i;
    }
    double cruise = 0.0, peak = 0.0;
    const char *how;
    if (canbus_is_lockstep(bus)) {
        /* virtual time is exact: speed from positions and report times */
        how = "from positions over bus time";
        cruise = b > a ? fabs(ps[b] - ps[a]) / (ts[b] - ts[a]) : 0.0;
        for (unsigned i = 1; i < n; i++) {
            double v = fabs(ps[i] - ps[i - 1]) / (ts[i] - ts[i - 1]);
            if (v > peak)
                peak = v;
        }
    } else {
        /* real time: a node running late sends its reports in bursts, so
         * arrival times say nothing about its speed; its own velocity
         * (0x606C, measured over its control periods) does */
        how = "node's 0x606C";
        for (unsigned i = a; i <= b && b > a; i++)
            cruise += vs[i] / (double)(b - a + 1u);
        peak = vmax;
    }
    check(cruise >= 0.95 * cap_deg_s && cruise <= 1.02 * cap_deg_s,
          "node %d cruises at %.3f deg/s (cap %.1f; %s)", node, cruise, cap_deg_s, how);
    check(peak <= 1.03 * cap_deg_s && vmax <= 1.03 * cap_deg_s,
          "node %d never faster than its cap: peak %.3f deg/s (%s), %.3f reported", node, peak,
          how, vmax);
    check(fabs(ps[n - 1] - to / 1000.0) < 0.2, "node %d arrives at %.3f deg (target %.3f)", node,
          ps[n - 1], to / 1000.0);
    check(emcy_seen(node, 0x8400), "node %d reported its speed held at the cap (EMCY 0x8400)",
          node);
}

static void scn_speed(void)
{
    uint32_t ab = sdo_write(2, 0x6081, 0, 40000, 4);
    check(ab == 0x06090031, "profile velocity above the cap refused: abort 0x%08X", ab);
    speed_case(2, 180000, 230000, 36.0);
    speed_case(5, 180000, 300000, 48.0);
}

static void scn_finger(void)
{
    /* object at 10 mm (jaco2-sim --object 1:10): close finger 1 fully */
    start_and_enable(7, 1);
    sync_every_ms = 10;
    pp_move(7, JACO2_FINGER_TRAVEL_MDEG);
    wait_ms(2500);
    double mm = rep[7].pos_mdeg * MM_PER_MDEG;
    int cur = rep[7].cur_pm; /* per mille of 0x6075, the finger's current cap */
    check(fabs(mm - 10.0) < 0.02, "finger 1 stopped on the object: %.3f mm (object at 10 mm)", mm);
    check(cur >= 950 && cur <= 1010, "finger 1 holds at its current cap: %d per mille of 1.4 A", cur);
    int32_t p1 = rep[7].pos_mdeg;
    wait_ms(1000);
    check(abs(rep[7].pos_mdeg - p1) < 100 && rep[7].cur_pm >= 950,
          "finger 1 still holding 1 s later: %.3f mm, %d per mille", rep[7].pos_mdeg * MM_PER_MDEG,
          rep[7].cur_pm);
    check((rep[7].sw & 0x08) == 0, "no fault (statusword 0x%04X)", rep[7].sw);
}

/* Over-temperature: finger 1 squeezing its object at the cap heats into
 * derating; the air around it then gets hot (jaco2-sim --ambient 7:C@SEC),
 * heat the current does not make, until the over-temperature fault. */
static void scn_thermal(void)
{
    start_and_enable(7, 1);
    sync_every_ms = 50;
    pp_move(7, JACO2_FINGER_TRAVEL_MDEG);
    double t_derate = -1, t_fault = -1;
    int derate_min = 1000;
    for (unsigned i = 0; i < 900000 && t_fault < 0; i++) {
        step();
        if (t_derate < 0 && emcy_seen(7, 0x4210))
            t_derate = t_s();
        if (rep[7].derate_pm < derate_min && rep[7].derate_pm > 0)
            derate_min = rep[7].derate_pm;
        if (emcy_seen(7, 0x4310))
            t_fault = t_s();
        if (i % 10000 == 0)
            (void)printf("  t %.0f s: estimate %.1f degC, derated cap %d per mille, current %d\n",
                         t_s(), rep[7].temp_dC / 10.0, rep[7].derate_pm, rep[7].cur_pm);
    }
    check(t_derate > 0, "derating reported (EMCY 0x4210) at %.1f s", t_derate);
    check(derate_min < 1000, "derated cap fell to %d per mille", derate_min);
    check(t_fault > t_derate && t_derate > 0, "over-temperature fault (EMCY 0x4310) at %.1f s",
          t_fault);
    wait_ms(200);
    uint16_t sw = (uint16_t)sdo_read_ok(7, 0x6041, 0);
    check((sw & 0x08) != 0 && (sw & 0x04) == 0, "drive in fault, output off (statusword 0x%04X)",
          sw);
}

static void scn_limit(void)
{
    start_and_enable(2, 1);
    sync_every_ms = 10;
    pp_move(2, 330000);
    wait_ms(3000);
    /* until it has stopped (still for 1 s): a node running behind the
     * driver's clock (real time on a slow machine) takes longer */
    unsigned still = 0;
    int32_t last = rep[2].pos_mdeg;
    for (unsigned i = 0; i < 30000 && still < 1000; i++) {
        step();
        still = abs(rep[2].pos_mdeg - last) < 20 && abs(rep[2].vel_mdeg_s) < 100 ? still + 1u : 0u;
        last = rep[2].pos_mdeg;
    }
    double deg = rep[2].pos_mdeg / 1000.0;
    check(deg <= 310.05 && deg >= 309.5, "joint 2 stopped at its limit: %.3f deg (limit 310)", deg);
    check(emcy_seen(2, 0x8612), "reference limit reported (EMCY 0x8612)");
    check((rep[2].sw & 0x0800) != 0, "statusword internal limit active (0x%04X)", rep[2].sw);
    int32_t p = rep[2].pos_mdeg;
    wait_ms(1000);
    check(abs(rep[2].pos_mdeg - p) < 50, "held there against gravity: %.3f deg a second later",
          rep[2].pos_mdeg / 1000.0);
}

/* Joint torques (0x6077, per mille of 0x6076) at the seed's zero pose,
 * zeroed (0x2030), then with joints 2 and 3 moved out as gravity predicts. */
static void scn_torque(void)
{
    static const double rated_Nm[7] = {0, 30, 30, 30, 7, 7, 7};
    for (int n = 1; n <= 6; n++)
        start_and_enable(n, 1);
    sync_every_ms = 10;
    wait_ms(1500);
    int before[7];
    for (int n = 1; n <= 6; n++) {
        before[n] = (int16_t)sdo_read_ok(n, 0x6077, 0);
        check(abs(before[n]) >= 2, "joint %d reads its sensor's offset before the zero: %.3f N*m",
              n, before[n] * rated_Nm[n] / 1000.0);
    }
    for (int n = 1; n <= 6; n++)
        sdo_write_ok(n, 0x2030, 0, 1, 1);
    wait_ms(100);
    for (int n = 1; n <= 6; n++) {
        int v = (int16_t)sdo_read_ok(n, 0x6077, 0);
        check(abs(v) <= 1, "joint %d reads zero after the torque zero: %d per mille", n, v);
    }
    /* out of the zero pose: 50 deg on joint 2, 40 on joint 3 */
    pp_move(2, 230000);
    pp_move(3, 220000);
    wait_ms(1500);
    /* settled: both on their targets and still for 1 s (on a slow machine
     * the nodes may run behind the driver's clock) */
    unsigned still = 0;
    for (unsigned i = 0; i < 30000 && still < 1000; i++) {
        step();
        int ok2 = abs(rep[2].pos_mdeg - 230000) < 50 && abs(rep[2].vel_mdeg_s) < 100;
        int ok3 = abs(rep[3].pos_mdeg - 220000) < 50 && abs(rep[3].vel_mdeg_s) < 100;
        still = ok2 && ok3 ? still + 1u : 0u;
    }
    check(still >= 1000, "joints 2 and 3 settled at 230 and 220 deg (%.3f, %.3f)",
          rep[2].pos_mdeg / 1000.0, rep[3].pos_mdeg / 1000.0);
    double q[6], tau[6];
    for (int i = 0; i < 6; i++)
        q[i] = (double)rep[i + 1].pos_mdeg / 1000.0 * DEG;
    if (jaco2_kin_at_rest(q, NULL, NULL, tau, NULL) != 0)
        die("kinematics refused the pose");
    for (int n = 2; n <= 3; n++) {
        double meas = (int16_t)sdo_read_ok(n, 0x6077, 0) * rated_Nm[n] / 1000.0;
        check(fabs(meas - tau[n - 1]) <= fmax(0.05 * fabs(tau[n - 1]), 0.06),
              "joint %d at %.1f deg reads %.3f N*m, gravity predicts %.3f N*m", n,
              rep[n].pos_mdeg / 1000.0, meas, tau[n - 1]);
    }
    check(fabs(tau[1]) > 3.0, "the pose loads joint 2 (%.3f N*m predicted)", tau[1]);
    uint32_t ab = sdo_write(2, 0x2030, 0, 1, 1);
    check(ab == 0x08000022, "torque zero refused away from the zero pose: abort 0x%08X", ab);
}

int main(int argc, char **argv)
{
    if (argc != 4 || strcmp(argv[1], "--bus") != 0) {
        (void)fprintf(stderr, "Usage: %s --bus SPEC hold|speed|finger|thermal|limit|torque\n",
                      argv[0]);
        return 1;
    }
    scn_name = argv[3];
    void (*fn)(void) = NULL;
    if (strcmp(scn_name, "hold") == 0)
        fn = scn_hold;
    else if (strcmp(scn_name, "speed") == 0)
        fn = scn_speed;
    else if (strcmp(scn_name, "finger") == 0)
        fn = scn_finger;
    else if (strcmp(scn_name, "thermal") == 0)
        fn = scn_thermal;
    else if (strcmp(scn_name, "limit") == 0)
        fn = scn_limit;
    else if (strcmp(scn_name, "torque") == 0)
        fn = scn_torque;
    if (fn == NULL) {
        (void)fprintf(stderr, "%s: unknown scenario '%s'\n", argv[0], scn_name);
        return 1;
    }
    char err[256];
    struct canbus_opts o = {.name = "host", .lockstep = CANBUS_LS_WAKE_AT_T};
    bus = canbus_open(argv[2], &o, err, sizeof err);
    if (bus == NULL) {
        (void)fprintf(stderr, "%s: %s\n", argv[0], err);
        return 1;
    }
    /* a big receive buffer: every node's PDOs arrive at each SYNC, and on a
     * slow machine the driver may be late reading them (an overflowing
     * socket would lose SDO answers) */
    int rcv = 8 << 20;
    if (setsockopt(canbus_fd(bus), SOL_SOCKET, SO_RCVBUFFORCE, &rcv, sizeof rcv) != 0)
        (void)setsockopt(canbus_fd(bus), SOL_SOCKET, SO_RCVBUF, &rcv, sizeof rcv);
    now_ns = canbus_time_ns(bus) / PERIOD_NS * PERIOD_NS;
    start_ns = now_ns;
    /* every node's boot-up or heartbeat first (on a slow machine the nodes
     * may still be starting when the driver is) */
    for (int n = 1; n <= 9; n++)
        rep[n].hb_state = -1;
    for (unsigned i = 0;; i++) {
        int all = 1;
        for (int n = 1; n <= 9; n++)
            all &= rep[n].hb_state >= 0;
        if (all)
            break;
        if (i == 60000)
            die("not every node is on the bus after 60 s");
        step();
    }
    wait_ms(20);
    fn();
    (void)printf("%s: %d passed, %d failed\n", scn_name, passed, failed);
    canbus_close(bus);
    return failed ? 1 : 0;
}
