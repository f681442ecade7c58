/*
 * simbus_rawrtt -- the peer of the simulated bus's latency benchmark: the
 * round trip of one frame-sized message over a raw Unix SOCK_SEQPACKET
 * socket pair between two processes, the floor under any Unix-socket bus.
 *
 *   simbus_rawrtt [N]     prints "raw_rtt_us n N min X median Y p99 Z"
 */
#define _GNU_SOURCE
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#define MSG 96

static uint64_t mono_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

int main(int argc, char **argv)
{
    long n = argc > 1 ? strtol(argv[1], NULL, 0) : 10000;
    if (n <= 0)
        n = 10000;
    int sv[2];
    if (socketpair(AF_UNIX, SOCK_SEQPACKET, 0, sv) < 0) {
        perror("socketpair");
        return 1;
    }
    pid_t pid = fork();
    if (pid < 0) {
        perror("fork");
        return 1;
    }
    char buf[MSG];
    memset(buf, 0x5A, sizeof(buf));
    if (pid == 0) {
        close(sv[0]);
        for (;;) {
            ssize_t r = recv(sv[1], buf, sizeof(buf), 0);
            if (r <= 0)
                _exit(0);
            if (send(sv[1], buf, (size_t)r, 0) < 0)
                _exit(1);
        }
    }
    close(sv[1]);
    uint64_t *t = calloc((size_t)n, sizeof(*t));
    if (!t)
        return 1;
    for (long i = 0; i < n; i++) {
        uint64_t a = mono_ns();
        if (send(sv[0], buf, sizeof(buf), 0) < 0 || recv(sv[0], buf, sizeof(buf), 0) <= 0) {
            perror("round trip");
            return 1;
        }
        t[i] = mono_ns() - a;
    }
    close(sv[0]);
    waitpid(pid, NULL, 0);
    qsort(t, (size_t)n, sizeof(*t), cmp);
    printf("raw_rtt_us n %ld min %.1f median %.1f p99 %.1f\n", n, (double)t[0] / 1e3,
           (double)t[n / 2] / 1e3, (double)t[(n * 99) / 100] / 1e3);
    free(t);
    return 0;
}
