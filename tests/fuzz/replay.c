/*
 * replay.c -- runs a fuzz harness over files instead of a fuzzer: every
 * regular file of every DIR (or each FILE) is one input to the harness's
 * LLVMFuzzerTestOneInput. Built with the sanitizers of the test build (gcc,
 * ASan + UBSan), it is how `make test` replays the checked-in corpora and
 * every past finding (tests/fuzz/README.md). A crash or a sanitizer report
 * ends the run with its file named (printed before each input).
 *
 *   fuzz_X_replay DIR|FILE ...
 *
 * Prints "NAME: N inputs from M paths"; exits 0 when every input ran (at
 * least one), 2 on a path it cannot read.
 */
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerInitialize(int *argc, char ***argv) __attribute__((weak));

static int run_file(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        perror(path);
        return -1;
    }
    static uint8_t buf[1u << 20];
    size_t n = fread(buf, 1, sizeof buf, f);
    int err = ferror(f);
    (void)fclose(f);
    if (err != 0 || n == sizeof buf) {
        (void)fprintf(stderr, "replay: %s: %s\n", path, err ? "read error" : "larger than 1 MiB");
        return -1;
    }
    (void)fprintf(stderr, "replay: %s\n", path);
    /* a copy of exactly n bytes, so that ASan sees reads past the input */
    uint8_t *copy = malloc(n ? n : 1u);
    if (copy == NULL) {
        return -1;
    }
    memcpy(copy, buf, n);
    (void)LLVMFuzzerTestOneInput(copy, n);
    free(copy);
    return 0;
}

static int cmp(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* Every regular file of dir, in name order (the run is the same every time). */
static long run_dir(const char *dir)
{
    DIR *d = opendir(dir);
    if (d == NULL) {
        perror(dir);
        return -1;
    }
    char **names = NULL;
    size_t n = 0, cap = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        if (e->d_name[0] == '.') {
            continue;
        }
        if (n == cap) {
            cap = cap ? 2u * cap : 64u;
            char **grown = realloc(names, cap * sizeof *names);
            if (grown == NULL) {
                break;
            }
            names = grown;
        }
        size_t len = strlen(dir) + strlen(e->d_name) + 2u;
        names[n] = malloc(len);
        if (names[n] == NULL) {
            break;
        }
        (void)snprintf(names[n], len, "%s/%s", dir, e->d_name);
        n++;
    }
    (void)closedir(d);
    if (n > 0u) {
        qsort(names, n, sizeof *names, cmp);
    }
    long ran = 0;
    for (size_t i = 0; i < n; i++) {
        struct stat st;
        if (stat(names[i], &st) == 0 && S_ISREG(st.st_mode) && run_file(names[i]) == 0) {
            ran++;
        }
        free(names[i]);
    }
    free(names);
    return ran;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        (void)fprintf(stderr, "usage: %s DIR|FILE ...\n", argv[0]);
        return 2;
    }
    if (LLVMFuzzerInitialize != NULL) {
        (void)LLVMFuzzerInitialize(&argc, &argv);
    }
    long total = 0;
    for (int i = 1; i < argc; i++) {
        struct stat st;
        if (stat(argv[i], &st) != 0) {
            perror(argv[i]);
            return 2;
        }
        long r = S_ISDIR(st.st_mode) ? run_dir(argv[i]) : (run_file(argv[i]) == 0 ? 1 : -1);
        if (r < 0) {
            return 2;
        }
        total += r;
    }
    const char *name = strrchr(argv[0], '/');
    printf("%s: %ld inputs from %d paths\n", name ? name + 1 : argv[0], total, argc - 1);
    return total > 0 ? 0 : 1;
}
