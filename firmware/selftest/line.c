/* line.c -- a line of text built without the C library (line.h). */
#include "line.h"

void line_put_s(line_t *l, const char *s)
{
    while (*s != '\0' && l->n + 1u < sizeof l->buf) {
        l->buf[l->n++] = *s++;
    }
    l->buf[l->n] = '\0';
}

void line_put_u(line_t *l, uint32_t v, unsigned base)
{
    char tmp[12];
    unsigned k = 0;
    do {
        uint32_t d = v % base;
        tmp[k++] = (char)(d < 10u ? '0' + d : 'a' + (d - 10u));
        v /= base;
    } while (v != 0u && k < sizeof tmp);
    while (k > 0u && l->n + 1u < sizeof l->buf) {
        l->buf[l->n++] = tmp[--k];
    }
    l->buf[l->n] = '\0';
}

void line_put_i(line_t *l, int32_t v)
{
    if (v < 0) {
        line_put_s(l, "-");
        line_put_u(l, 0u - (uint32_t)v, 10u);
    } else {
        line_put_u(l, (uint32_t)v, 10u);
    }
}
