/*
 * simshm.h -- the state the nine node processes of build/bin/jaco2-sim
 * share: one memfd segment created by the launcher, mapped by every node.
 *
 * The arm couples the joints (gravity and the accelerometers of joint i
 * depend on every joint's position, velocity and acceleration), but each
 * actuator's state has exactly one writer: its own node process. Node k
 * steps only its own plant and publishes, after each of its steps n, the
 * joint's (position, velocity, acceleration) in slot n % 2 of its entry,
 * under that slot's sequence counter (a seqlock: odd while writing). At its
 * step n every node reads every joint's state of step n - 1 and evaluates
 * the whole arm itself (sp_arm_eval: the same inputs, the same code, so
 * every node computes the same arm bit for bit), then uses its own joint's
 * gravity, load inertia and accelerometer. This is what sp_world_step()
 * does in one process: loads from the pose at the start of the step,
 * accelerometers from the state after the last one.
 *
 * Lockstep clock: the bus does not start step n + 1 before every node has
 * finished step n, so the slot of step n - 1 is never being rewritten while
 * it is read, and every run computes the same numbers (docs/simulation.md,
 * section 6). Real time: each node reads the newest complete slot of every
 * other joint (at most a step or so old); runs are not reproducible.
 *
 * The segment has no pointers (plain data, sp_world_t included), so it maps
 * at any address. The launcher fills it before starting the nodes; after
 * that only the nodes write (each its own entry).
 */
#ifndef SIM_SIMSHM_H
#define SIM_SIMSHM_H

#include <stdatomic.h>
#include <stdint.h>

#include "world.h"

#define SIMSHM_MAGIC 0x4A325348u /* "J2SH" */
#define SIMSHM_VERSION 2u
#define SIMSHM_MAX_FAULTS 16u

/* One joint's published state after one step. */
typedef struct simshm_slot {
    _Atomic uint32_t seq; /* odd while being written */
    uint64_t step;        /* 0: the initial state */
    double pos_rad, vel_rad_s, acc_rad_s2;
} simshm_slot_t;

/* Faults a node applies to itself at a given bus time. */
enum simshm_fault_kind {
    SIMSHM_FAULT_SENSOR = 1, /* arg: SB_FAIL_* mask */
    SIMSHM_FAULT_CUT = 2,    /* the node's transceiver disconnected */
};

typedef struct simshm_fault {
    uint32_t kind;     /* simshm_fault_kind */
    uint32_t node;     /* 1..9 */
    uint32_t arg;
    uint64_t at_ns;    /* from this long after the start (t0_ns) on */
} simshm_fault_t;

typedef struct simshm_node {
    simshm_slot_t slot[2];
    _Atomic int32_t pid;        /* the node's process, 0 before it started */
    _Atomic uint64_t steps;     /* steps done */
    _Atomic uint32_t state402;  /* co_402_state_t, for observers */
    _Atomic uint32_t faults;    /* the core's latched FW_FAULT_* */
    double ambient_C;           /* ambient from the start */
    double ambient2_C;          /* ambient after ambient_at_ns (NaN: none) */
    uint64_t ambient_at_ns;
    double object_rad;          /* finger: an object here (NaN: none) */
} simshm_node_t;

typedef struct simshm {
    uint32_t magic, version, size;
    uint32_t period_us;   /* control period of every node */
    uint32_t lockstep;    /* 1: the bus runs a lockstep clock */
    uint32_t n_faults;
    uint64_t seed;
    uint64_t t0_ns;       /* bus time of the start: the origin of every @SEC
                             (lockstep 0; real time the launch's CLOCK_REALTIME) */
    simshm_fault_t fault[SIMSHM_MAX_FAULTS];
    sp_world_t world0;    /* the world at the start (model, plants) */
    simshm_node_t node[SP_WORLD_NODES];
} simshm_t;

/* Publish a joint's state after step `step` (the node's own entry only). */
static inline void simshm_publish(simshm_node_t *n, uint64_t step, double pos, double vel,
                                  double acc)
{
    simshm_slot_t *s = &n->slot[step & 1u];
    uint32_t q = atomic_load_explicit(&s->seq, memory_order_relaxed);
    atomic_store_explicit(&s->seq, q + 1u, memory_order_relaxed);
    atomic_thread_fence(memory_order_release);
    s->step = step;
    s->pos_rad = pos;
    s->vel_rad_s = vel;
    s->acc_rad_s2 = acc;
    atomic_store_explicit(&s->seq, q + 2u, memory_order_release);
}

/* Read a joint's newest complete state with step <= max_step; 0 when found,
 * -1 when none (both slots newer or being written persistently). */
static inline int simshm_read(const simshm_node_t *n, uint64_t max_step, simshm_slot_t *out)
{
    int found = -1;
    uint64_t best = 0;
    for (unsigned i = 0; i < 2u; i++) {
        const simshm_slot_t *s = &n->slot[i];
        for (unsigned tries = 0; tries < 1000u; tries++) {
            uint32_t q1 = atomic_load_explicit(&s->seq, memory_order_acquire);
            if (q1 & 1u)
                continue;
            uint64_t step = s->step;
            double p = s->pos_rad, v = s->vel_rad_s, a = s->acc_rad_s2;
            atomic_thread_fence(memory_order_acquire);
            uint32_t q2 = atomic_load_explicit(&s->seq, memory_order_relaxed);
            if (q1 != q2)
                continue;
            if (step <= max_step && (found < 0 || step > best)) {
                best = step;
                out->step = step;
                out->pos_rad = p;
                out->vel_rad_s = v;
                out->acc_rad_s2 = a;
                found = 0;
            }
            break;
        }
    }
    return found;
}

#endif /* SIM_SIMSHM_H */
