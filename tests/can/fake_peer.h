/*
 * fake_peer.h -- a fake simulated bus for the CAN library's suites
 * (test_can_lib.c, test_bus_proto.c): a listening Unix socket in a fresh
 * directory, the hello of one client taken, a welcome and hand-made
 * messages sent raw (a header's len as given, so it may lie).
 */
#ifndef FAKE_PEER_H
#define FAKE_PEER_H

#include <stddef.h>
#include <stdint.h>

struct fake_peer {
    char dir[64];    /* the fresh directory */
    char path[128];  /* its socket */
    char spec[160];  /* "sim:" path, for canbus_open() */
    int listen_fd;
};

/* Makes the directory (/tmp/TAG.XXXXXX) and listens on its socket. */
void fake_peer_listen(struct fake_peer *p, const char *tag);
/* Accepts one client and reads its hello; the connection, or -1. */
int fake_peer_accept(int listen_fd);
/* Sends one message: a header of type, flags and len, then n bytes of
 * body; 0, or -1 when it could not be sent whole. */
int fake_peer_send(int fd, uint8_t type, uint8_t flags, uint16_t len, const void *body, size_t n);
/* The welcome of client 3 at 1 Mbit/s, CAN FD when fd_bus. */
int fake_peer_welcome(int fd, int fd_bus);
/* Removes the socket and the directory. */
void fake_peer_remove(struct fake_peer *p);

#endif
