/*
 * What the two C importers of the platform tests (fmi2_cs_harness.c, fmi3_cs_harness.c)
 * share and that belongs to neither standard: the value reference lists of the command
 * line, the input lines read from stdin, and doubles as IEEE 754 bit patterns, so that both
 * print the same format and two runs can be compared bytewise. The including program
 * defines IMPORTER_NAME (its name in messages) first.
 */
#ifndef IMPORTER_IO_H
#define IMPORTER_IO_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef IMPORTER_NAME
#error "define IMPORTER_NAME before including importer_io.h"
#endif

enum { MAX_VR = 64 };
typedef struct {
    uint32_t vr[MAX_VR];
    size_t n;
} VrList;

/* The lists the command line names: real-in=VR,VR bool-in=... real-out=... int-out=... bool-out=... */
typedef struct {
    VrList real_in, bool_in, real_out, int_out, bool_out;
} Lists;

/* Every step's inputs, read before the FMU is loaded (so that timed replays read no file). */
typedef struct {
    double *reals; /* steps x real_in.n */
    int *bools;    /* steps x bool_in.n, 0 or 1 */
    long steps;
} Inputs;

static void die(const char *what) {
    fprintf(stderr, IMPORTER_NAME ": %s\n", what);
    exit(2);
}

static double from_bits(uint64_t b) {
    double x;
    memcpy(&x, &b, sizeof x);
    return x;
}

static uint64_t bits(double x) {
    uint64_t b;
    memcpy(&b, &x, sizeof b);
    return b;
}

static void parse_list(const char *text, VrList *list) {
    char *end;
    list->n = 0;
    while (*text) {
        unsigned long vr = strtoul(text, &end, 10);
        if (end == text || list->n == MAX_VR) die("bad value reference list");
        list->vr[list->n++] = (uint32_t)vr;
        text = *end == ',' ? end + 1 : end;
        if (*end && *end != ',') die("bad value reference list");
    }
}

/* Reads one NAME=VR,... argument into its list; 0 when NAME is none of the lists. */
static int parse_list_argument(const char *arg, Lists *lists) {
    static const struct {
        const char *prefix;
        size_t offset;
    } names[] = {
        {"real-in=", offsetof(Lists, real_in)},   {"bool-in=", offsetof(Lists, bool_in)},
        {"real-out=", offsetof(Lists, real_out)}, {"int-out=", offsetof(Lists, int_out)},
        {"bool-out=", offsetof(Lists, bool_out)},
    };
    size_t i;
    for (i = 0; i < sizeof names / sizeof names[0]; i++) {
        size_t len = strlen(names[i].prefix);
        if (!strncmp(arg, names[i].prefix, len)) {
            parse_list(arg + len, (VrList *)((char *)lists + names[i].offset));
            return 1;
        }
    }
    return 0;
}

/* One line per step from stdin: the real inputs as 16 hex digits (exact on every C runtime),
 * then the boolean inputs as 0 or 1, in list order. */
static Inputs read_inputs(const Lists *lists) {
    Inputs in = {NULL, NULL, 0};
    long capacity = 1024;
    char line[4096];
    size_t nr = lists->real_in.n, nb = lists->bool_in.n;
    in.reals = malloc(sizeof(double) * (nr + 1) * (size_t)capacity);
    in.bools = malloc(sizeof(int) * (nb + 1) * (size_t)capacity);
    if (!in.reals || !in.bools) die("out of memory");
    while (fgets(line, sizeof line, stdin)) {
        char *p = line, *end;
        size_t j;
        if (in.steps == capacity) {
            capacity *= 2;
            in.reals = realloc(in.reals, sizeof(double) * (nr + 1) * (size_t)capacity);
            in.bools = realloc(in.bools, sizeof(int) * (nb + 1) * (size_t)capacity);
            if (!in.reals || !in.bools) die("out of memory");
        }
        for (j = 0; j < nr; j++, p = end) {
            in.reals[(size_t)in.steps * nr + j] = from_bits((uint64_t)strtoull(p, &end, 16));
            if (end == p) die("too few real inputs on a line");
        }
        for (j = 0; j < nb; j++, p = end) {
            in.bools[(size_t)in.steps * nb + j] = strtol(p, &end, 10) != 0;
            if (end == p) die("too few boolean inputs on a line");
        }
        in.steps++;
    }
    return in;
}

static void free_inputs(Inputs *in) {
    free(in->reals);
    free(in->bools);
}

#endif
