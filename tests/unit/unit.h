/*
 * unit.h -- the shared main of every Check suite of the project.
 *
 * A suite file defines its Suite and ends with UNIT_MAIN(suite_fn). The
 * program runs the suite (forking per test, so one crash fails one test),
 * prints Check's own report and then one line
 *     <suite>: N passed, N failed
 * that tests/run_suites.sh adds up; it exits 0 only if nothing failed.
 */
#ifndef UNIT_H
#define UNIT_H

#include <check.h>
#include <stdio.h>
#include <stdlib.h>

static inline int unit_run(Suite *s, const char *name)
{
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int run = srunner_ntests_run(sr);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    printf("%s: %d passed, %d failed\n", name, run - failed, failed);
    return failed == 0 && run > 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}

#define UNIT_MAIN(suite_fn)                                                    \
    int main(void) { return unit_run(suite_fn(), #suite_fn); }

#endif /* UNIT_H */
