/*
 * Replays the host's closed-loop vectors through an exported nanoservo controller, over the
 * C ABI (include/nanoservo.h), and checks that every command matches the host's to 1e-12 V.
 *
 *   replay EXPORT.nsv VECTORS.csv      load, step every row, compare; exit 1 on a mismatch
 *   replay --refuse FILE               expect the load to fail (corrupted or truncated file)
 *
 * Build (see .ci/run):
 *   cargo build --release -p nanoservo-ffi
 *   cc -std=c99 -Wall -Wextra -O2 -Iinclude examples/c/replay.c \
 *      target/release/libnanoservo_ffi.a -lpthread -ldl -lm -o replay
 *
 * The vectors CSV (nanoservo export --vectors) has the header k,y_v,u_v, then d0,...,dn
 * (the true derivatives, m/s^k) for a controller exported with ideal sensing. An export with
 * a learned feedforward (nanoservo export --learn ilc|rc) replays the same way: the learner
 * runs inside nsv_step.
 */
#include "nanoservo.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_COLUMNS 16
#define TOLERANCE_V 1e-12

static int refuse(const char *path) {
    nsv_controller *c = nsv_load(path);
    if (c != NULL) {
        fprintf(stderr, "FAIL: %s was accepted\n", path);
        nsv_free(c);
        return 1;
    }
    printf("refused %s: %s\n", path, nsv_last_error());
    return 0;
}

/* Splits `line` at commas into at most MAX_COLUMNS numbers; returns how many. */
static int parse_row(char *line, double *out) {
    int n = 0;
    for (char *tok = strtok(line, ",\r\n"); tok != NULL && n < MAX_COLUMNS;
         tok = strtok(NULL, ",\r\n")) {
        char *end;
        out[n] = strtod(tok, &end);
        if (end == tok) {
            return -1;
        }
        n++;
    }
    return n;
}

int main(int argc, char **argv) {
    if (argc == 3 && strcmp(argv[1], "--refuse") == 0) {
        return refuse(argv[2]);
    }
    if (argc != 3) {
        fprintf(stderr, "usage: %s EXPORT.nsv VECTORS.csv | --refuse FILE\n", argv[0]);
        return 2;
    }
    nsv_controller *c = nsv_load(argv[1]);
    if (c == NULL) {
        fprintf(stderr, "FAIL: %s\n", nsv_last_error());
        return 1;
    }
    FILE *f = fopen(argv[2], "r");
    if (f == NULL) {
        perror(argv[2]);
        nsv_free(c);
        return 1;
    }
    char line[1024];
    if (fgets(line, sizeof line, f) == NULL || strncmp(line, "k,y_v,u_v", 9) != 0) {
        fprintf(stderr, "FAIL: %s: header is not k,y_v,u_v\n", argv[2]);
        return 1;
    }
    int needed = nsv_derivatives_needed(c);
    long steps = 0, faulted = 0;
    double worst = 0.0;
    while (fgets(line, sizeof line, f) != NULL) {
        double row[MAX_COLUMNS];
        int n = parse_row(line, row);
        if (n == 0) {
            continue;
        }
        if (n < 3 + needed) {
            fprintf(stderr, "FAIL: row %ld has %d values, %d needed\n", steps, n, 3 + needed);
            return 1;
        }
        double u = NAN;
        int code = needed > 0 ? nsv_step_derivatives(c, row[1], row + 3, (size_t)needed, &u)
                              : nsv_step(c, row[1], &u);
        if (code != NSV_OK) {
            faulted++;
        }
        double diff = fabs(u - row[2]);
        if (!(diff <= worst)) {
            worst = isnan(diff) ? INFINITY : diff;
        }
        steps++;
    }
    fclose(f);
    printf("{\"controller\": \"%s\", \"steps\": %ld, \"max_abs_diff_v\": %.3e, "
           "\"faulted_steps\": %ld, \"sample_period_s\": %g, \"learner_period\": %d, "
           "\"learner_iteration\": %lld}\n",
           argv[1], steps, worst, faulted, nsv_sample_period_s(c), nsv_learner_period(c),
           (long long)nsv_learner_iteration(c));
    nsv_free(c);
    if (steps < 1 || faulted > 0 || !(worst <= TOLERANCE_V)) {
        fprintf(stderr, "FAIL: replay differs from the host\n");
        return 1;
    }
    return 0;
}
