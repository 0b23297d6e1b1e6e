/*
 * What the scripted FMI masters (fmi2_master.c, fmi3_master.c) share: loading a shared
 * library on Linux (dlopen) and Windows (LoadLibrary), reading the script, counting and
 * printing the FMU's log messages, and printing values exactly.
 *
 * A master includes this file once and defines
 *
 *   static void command(const char *cmd, char **p, int line);
 *
 * which runs one script command (the rest of its line in *p) and prints its one line;
 * master_main reads the script (`#` starts a comment), calls it for every command and
 * ends the output with `END`.
 */
#ifndef SMARTBEAM_MASTER_COMMON_H
#define SMARTBEAM_MASTER_COMMON_H

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
#define LIB_SUFFIX ".dll"
#define PATH_SEP "\\"
typedef HMODULE lib_handle;
static lib_handle lib_open(const char *path) {
    return LoadLibraryExA(path, NULL, LOAD_WITH_ALTERED_SEARCH_PATH);
}
static void *lib_sym(lib_handle h, const char *name) { return (void *)GetProcAddress(h, name); }
#else
#include <dlfcn.h>
#define LIB_SUFFIX ".so"
#define PATH_SEP "/"
typedef void *lib_handle;
static lib_handle lib_open(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *lib_sym(lib_handle h, const char *name) { return dlsym(h, name); }
#endif

#define SLOTS 8
#define MAXN 256

/* Log messages the FMUs sent so far (a command prints how many arrived during it). */
static int log_count;

static void log_line(const char *instance, int status, const char *category,
                     const char *text) {
    log_count++;
    printf("LOG %s %d %s %s\n", instance ? instance : "(null)", status,
           category ? category : "(null)", text ? text : "(null)");
}

static void fail(int line, const char *what) {
    printf("%d HARNESS-ERROR %s\n", line, what);
    fflush(stdout);
    exit(2);
}

static void print_real(double v) {
    if (isnan(v)) {
        printf(" nan");
    } else if (isinf(v)) {
        printf(v > 0 ? " inf" : " -inf");
    } else {
        printf(" %.17g", v);
    }
}

/* The next whitespace-separated token of *p, or NULL. */
static char *token(char **p) {
    char *s = *p, *t;
    while (*s == ' ' || *s == '\t') s++;
    if (*s == '\0' || *s == '\n' || *s == '\r') return NULL;
    t = s;
    while (*s && *s != ' ' && *s != '\t' && *s != '\n' && *s != '\r') s++;
    if (*s) *s++ = '\0';
    *p = s;
    return t;
}

/* The rest of the line, without leading blanks and the line end. */
static char *rest(char **p) {
    char *s = *p, *e;
    while (*s == ' ' || *s == '\t') s++;
    e = s + strlen(s);
    while (e > s && (e[-1] == '\n' || e[-1] == '\r')) *--e = '\0';
    return s;
}

static char *need(char **p, int line) {
    char *t = token(p);
    if (!t) fail(line, "missing argument");
    return t;
}

static long need_long(char **p, int line) { return strtol(need(p, line), NULL, 10); }
static double need_double(char **p, int line) { return strtod(need(p, line), NULL); }

/* A count N (0..MAXN) followed by N unsigned value references. */
static int read_vrs(char **p, int line, uint32_t *vr) {
    long n = need_long(p, line), i;
    if (n < 0 || n > MAXN) fail(line, "bad count");
    for (i = 0; i < n; i++) vr[i] = (uint32_t)strtoul(need(p, line), NULL, 10);
    return (int)n;
}

/* Slot index of a token, or -1 for `null`. */
static int slot_of(char **p, int line) {
    char *t = need(p, line);
    long s;
    if (strcmp(t, "null") == 0) return -1;
    s = strtol(t, NULL, 10);
    if (s < 0 || s >= SLOTS) fail(line, "bad slot");
    return (int)s;
}

static void *sym(lib_handle h, const char *name, int line) {
    void *f = lib_sym(h, name);
    if (!f) {
        printf("%d HARNESS-ERROR missing symbol %s\n", line, name);
        exit(2);
    }
    return f;
}

/* DIR/ID.so (Linux) or DIR\ID.dll (Windows), loaded; fails the script if it cannot be. */
static lib_handle load_library(const char *id, const char *dir, int line) {
    char path[4096];
    lib_handle h;
    snprintf(path, sizeof path, "%s" PATH_SEP "%s" LIB_SUFFIX, dir, id);
    h = lib_open(path);
    if (!h) fail(line, "cannot load the library");
    return h;
}

static void status_line(int line, const char *cmd, int st, int logs_before) {
    printf("%d %s %d logs=%d", line, cmd, st, log_count - logs_before);
}

static void command(const char *cmd, char **p, int line);

static int master_main(int argc, char **argv) {
    FILE *in = stdin;
    char buf[65536];
    int line = 0;
    if (argc != 2) {
        fprintf(stderr, "usage: %s SCRIPT|-\n", argv[0]);
        return 2;
    }
    if (strcmp(argv[1], "-") != 0) {
        in = fopen(argv[1], "r");
        if (!in) {
            fprintf(stderr, "%s: cannot open\n", argv[1]);
            return 2;
        }
    }
    while (fgets(buf, sizeof buf, in)) {
        char *p = buf, *cmd;
        line++;
        cmd = token(&p);
        if (!cmd || cmd[0] == '#') continue;
        command(cmd, &p, line);
        fflush(stdout);
    }
    printf("END\n");
    return 0;
}

#endif
