/*
 * simbus_embed.h -- the simulated bus's server (jaco2-bus) inside another
 * program, with clients in the same process: jaco2-sim --one-process runs
 * the bus and its nine nodes in one process (docs/simbus.md, "One
 * process"). The program is the bus itself, options and all, as jaco2-bus
 * (sim/bus/jaco2_bus.c compiled with -DJACO2_BUS_EMBED, which leaves out its
 * main()); its socket still serves the other clients (the host, ctl).
 *
 * An in-process client speaks the same messages (simbus_proto.h) through a
 * canbus_pipe (canbus.h) instead of a socket: its messages are handled the
 * moment it sends them, and what the bus sends it waits in its connection's
 * queue until it takes it. So the bus does with it exactly what it does
 * with a socket client, and a lockstep run's frames are the same.
 */
#ifndef SIM_SIMBUS_EMBED_H
#define SIM_SIMBUS_EMBED_H

#include "canbus.h"

struct server; /* the bus (jaco2_bus.c) */

struct jaco2_bus_hooks {
    void *ctx;
    /* After the bus serves its path, before its loop: opens the in-process
     * clients (jaco2_bus_local()). 0, or -1: the bus stops, exit status 1. */
    int (*start)(void *ctx, struct server *bus);
    /* The in-process clients' turn: once before the loop, and after every
     * lockstep time point (take what waits, step, say done). */
    void (*run)(void *ctx);
    /* After the loop, before the bus closes: the clients end. */
    void (*stop)(void *ctx);
};

/* jaco2-bus's main() with in-process clients (hooks NULL: jaco2-bus). */
int jaco2_bus_main(int argc, char **argv, const struct jaco2_bus_hooks *hooks);

/* A new in-process client's pipe (for canbus_open_pipe()): 0, or -ENOSPC. */
int jaco2_bus_local(struct server *bus, struct canbus_pipe *out);

#endif /* SIM_SIMBUS_EMBED_H */
