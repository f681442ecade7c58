/*
 * bench_simphys.c -- cost of one physics step of the whole simulated arm
 * (six joint plants, three finger plants, the arm's gravity, inertia and
 * accelerometers), built optimised without sanitizers. Prints figures only.
 *
 *   bench_simphys [STEPS [world]]   default 200000 steps of 1 ms; 'world'
 *                                   skips the arm-alone loop
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "world.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

int main(int argc, char **argv)
{
    long steps = argc > 1 ? strtol(argv[1], NULL, 10) : 200000L;
    if (steps <= 0) {
        fprintf(stderr, "usage: bench_simphys [STEPS>0]\n");
        return 1;
    }
    const double d = 3.14159265358979323846 / 180.0;
    const double pose[6] = {180 * d, 180 * d, 180 * d, 180 * d, 180 * d, 180 * d};
    static sp_world_t w;
    if (sp_world_init(&w, pose, NULL, 25.0, 1u) != SP_OK)
        return 1;
    /* keep everything moving: a sinusoidal current on every node */
    for (unsigned n = 1; n <= SP_WORLD_NODES; n++)
        sp_plant_enable(sp_world_plant(&w, n), true);
    double t0 = now_s();
    for (long k = 0; k < steps; k++) {
        double ph = (double)k * 1e-3;
        for (unsigned n = 1; n <= SP_WORLD_NODES; n++) {
            sp_plant_t *pl = sp_world_plant(&w, n);
            sp_plant_set_current(pl, 0.5 * pl->p.current_cap_A * sin(ph * (double)n));
        }
        sp_world_step(&w, 1000u);
    }
    double el = now_s() - t0;
    double ns = el * 1e9 / (double)steps;
    printf("simphys: %ld steps of 1 ms, whole arm (9 plants + arm eval): %.0f ns/step\n", steps, ns);
    if (argc > 2)
        return 0;
    double arm_only_t0 = now_s();
    sp_arm_state_t s;
    double q[6] = {1, 2, 3, 4, 5, 6}, v[6] = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6};
    volatile double sink = 0.0;
    for (long k = 0; k < steps; k++) {
        q[k % 6] += 1e-6;
        sp_arm_eval(&w.model, q, v, v, &s);
        sink += s.gravity_Nm[1];
    }
    double arm_ns = (now_s() - arm_only_t0) * 1e9 / (double)steps;
    printf("simphys: arm eval alone (FK, gravity, inertia, 6 accelerometers): %.0f ns\n", arm_ns);
    printf("simphys: whole-arm step = %.5f of the 1 ms it simulates (%.0fx faster than real time)\n",
           ns / 1e6, 1e6 / ns);
    (void)sink;
    return 0;
}
