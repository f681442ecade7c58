/*
 * line.h -- a line of text built without the C library: the self-test
 * scenario (fw_scenario.c) and the HAL checks (hal_check.c) report through
 * it, on the host and on a microcontroller alike.
 */
#ifndef FW_SELFTEST_LINE_H
#define FW_SELFTEST_LINE_H

#include <stddef.h>
#include <stdint.h>

typedef struct line {
    char buf[160];
    size_t n;
} line_t;

/* Appends text (cut at the buffer's end; always terminated). */
void line_put_s(line_t *l, const char *s);
/* Appends an unsigned number in base 10 or 16. */
void line_put_u(line_t *l, uint32_t v, unsigned base);
/* Appends a signed decimal number. */
void line_put_i(line_t *l, int32_t v);

#endif /* FW_SELFTEST_LINE_H */
