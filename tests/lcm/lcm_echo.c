/*
 * lcm_echo -- the C side of the LCM smoke test.
 *
 *   lcm_echo URL IN_CHANNEL OUT_CHANNEL COUNT
 *
 * Subscribes to IN_CHANNEL through the C library (liblcm from the project's
 * venv) and answers each message on OUT_CHANNEL with its bytes reversed, until
 * COUNT messages have been answered. Prints "ready" once subscribed. Exits 0
 * after COUNT answers, 1 on bad arguments, 2 when no message came for 5 s.
 */
#include <lcm/lcm.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/select.h>

struct echo {
    lcm_t *lcm;
    const char *out;
    long answered;
};

static void on_message(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    struct echo *e = user;
    unsigned char buf[4096];
    size_t n = rbuf->data_size < sizeof buf ? rbuf->data_size : sizeof buf;
    const unsigned char *in = rbuf->data;
    for (size_t i = 0; i < n; i++) {
        buf[i] = in[n - 1 - i];
    }
    if (lcm_publish(e->lcm, e->out, buf, (unsigned)n) != 0) {
        fprintf(stderr, "lcm_echo: lcm_publish on %s failed\n", e->out);
    }
    (void)channel;
    e->answered++;
}

int main(int argc, char **argv)
{
    if (argc != 5) {
        fprintf(stderr, "usage: lcm_echo URL IN_CHANNEL OUT_CHANNEL COUNT\n");
        return 1;
    }
    char *end = NULL;
    long count = strtol(argv[4], &end, 10);
    if (*end != '\0' || count < 1) {
        fprintf(stderr, "lcm_echo: COUNT must be a positive integer, not '%s'\n", argv[4]);
        return 1;
    }
    struct echo e = {lcm_create(argv[1]), argv[3], 0};
    if (e.lcm == NULL) {
        fprintf(stderr, "lcm_echo: lcm_create(%s) failed\n", argv[1]);
        return 2;
    }
    lcm_subscribe(e.lcm, argv[2], on_message, &e);
    printf("ready\n");
    fflush(stdout);
    int fd = lcm_get_fileno(e.lcm);
    while (e.answered < count) {
        fd_set fds;
        FD_ZERO(&fds);
        FD_SET(fd, &fds);
        struct timeval tv = {5, 0};
        int r = select(fd + 1, &fds, NULL, NULL, &tv);
        if (r <= 0) {
            fprintf(stderr, "lcm_echo: no message on %s within 5 s\n", argv[2]);
            lcm_destroy(e.lcm);
            return 2;
        }
        lcm_handle(e.lcm);
    }
    lcm_destroy(e.lcm);
    return 0;
}
