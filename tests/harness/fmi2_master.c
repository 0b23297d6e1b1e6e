/*
 * A scripted FMI 2.0 Co-Simulation master in plain C, the same source for every platform.
 *
 * The test suite compiles it with gcc (Linux, dlopen) and with x86_64-w64-mingw32-gcc
 * (Windows, LoadLibrary; run under wine64), feeds both the same script of FMI calls and
 * compares what they print: the win64 DLL and the linux64 library of one FMU must give
 * the same statuses, the same log-message counts and the same numbers.
 *
 * Usage: fmi2_master SCRIPT   (or "-" for standard input)
 *
 * A script has one command per line; `#` starts a comment. An instance slot S is 0..7,
 * or `null` for a NULL fmi2Component (misuse checks). Values are C doubles (strtod:
 * `nan`, `inf`, `1e300` are accepted).
 *
 *   load S ID DIR...          load DIR/ID.so (Linux) or DIR\ID.dll (Windows)
 *   inst S NAME GUID URI...   fmi2Instantiate(NAME, fmi2CoSimulation, GUID, URI, logging on)
 *   setup S T0 STOP|-         fmi2SetupExperiment (no tolerance; `-`: no stop time)
 *   enter S | exit S | term S | reset S | free S
 *   setr S N VR... V...       fmi2SetReal of N values
 *   getr S N VR...            fmi2GetReal; prints the values
 *   seti S N VR... V... | geti S N VR...   the same for Integer
 *   step S T H                fmi2DoStep(T, H, noSetFMUStatePriorToCurrentPoint = true)
 *   copy S VR S2 VR2          get a Real of S, set it on S2 (one coupling of a master loop)
 *   getstate S K | setstate S K | freestate S K   fmi2Get/Set/FreeFMUstate, state slot K
 *   ser S K                   serialize state K into buffer K (prints its size)
 *   deser S K                 deserialize buffer K into state slot K
 *   corrupt K OFFSET          flip the bits of byte OFFSET of buffer K
 *   truncate K N              keep the first N bytes of buffer K
 *   fuzz S SEED CALLS T0 N VR...   CALLS pseudo-random calls on S (see fuzz below)
 *
 * Every command prints one line, `<line> <command> <status> logs=<n> [values…]`, where
 * <n> counts the log messages the FMU sent during the call. The messages themselves
 * are printed as `LOG …` lines (they may name platform-specific paths). Values are
 * printed with 17 significant digits (exact for doubles). The output ends with `END`.
 */
#include <stdarg.h>

#include "master_common.h"

/* The FMI 2.0 types this master uses (FMI 2.0 §2.1.2). */
typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Byte;
typedef const char *fmi2String;
typedef int fmi2Status; /* fmi2OK .. fmi2Pending */
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status,
                                   fmi2String, fmi2String, ...);
typedef struct {
    fmi2CallbackLogger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef struct {
    lib_handle lib;
    fmi2Component (*instantiate)(fmi2String, int, fmi2String, fmi2String,
                                 const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
    void (*free_instance)(fmi2Component);
    fmi2Status (*setup)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real);
    fmi2Status (*enter)(fmi2Component);
    fmi2Status (*exit)(fmi2Component);
    fmi2Status (*terminate)(fmi2Component);
    fmi2Status (*reset)(fmi2Component);
    fmi2Status (*get_real)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
    fmi2Status (*set_real)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Real *);
    fmi2Status (*get_integer)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Integer *);
    fmi2Status (*set_integer)(fmi2Component, const fmi2ValueReference *, size_t,
                              const fmi2Integer *);
    fmi2Status (*do_step)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
    fmi2Status (*get_state)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*set_state)(fmi2Component, fmi2FMUstate);
    fmi2Status (*free_state)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*ser_size)(fmi2Component, fmi2FMUstate, size_t *);
    fmi2Status (*serialize)(fmi2Component, fmi2FMUstate, fmi2Byte *, size_t);
    fmi2Status (*deserialize)(fmi2Component, const fmi2Byte *, size_t, fmi2FMUstate *);
    fmi2Component c;
} Slot;

static Slot slots[SLOTS];
static fmi2FMUstate states[SLOTS];
static fmi2Byte *buffers[SLOTS];
static size_t buffer_len[SLOTS];
static fmi2CallbackFunctions callbacks;

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    char text[2048];
    va_list ap;
    (void)env;
    va_start(ap, message);
    vsnprintf(text, sizeof text, message ? message : "(null)", ap);
    va_end(ap);
    log_line(instance, status, category, text);
}

static Slot *lib_of(int s, int line) {
    /* A NULL component still needs a library to call into: slot 0's. */
    Slot *sl = &slots[s < 0 ? 0 : s];
    if (!sl->lib) fail(line, "slot has no library loaded");
    return sl;
}

static fmi2Component comp(int s) { return s < 0 ? NULL : slots[s].c; }

static void load(int s, const char *id, const char *dir, int line) {
    Slot *sl = &slots[s];
    sl->lib = load_library(id, dir, line);
#define SYM(field, name) *(void **)(&sl->field) = sym(sl->lib, name, line)
    SYM(instantiate, "fmi2Instantiate");
    SYM(free_instance, "fmi2FreeInstance");
    SYM(setup, "fmi2SetupExperiment");
    SYM(enter, "fmi2EnterInitializationMode");
    SYM(exit, "fmi2ExitInitializationMode");
    SYM(terminate, "fmi2Terminate");
    SYM(reset, "fmi2Reset");
    SYM(get_real, "fmi2GetReal");
    SYM(set_real, "fmi2SetReal");
    SYM(get_integer, "fmi2GetInteger");
    SYM(set_integer, "fmi2SetInteger");
    SYM(do_step, "fmi2DoStep");
    SYM(get_state, "fmi2GetFMUstate");
    SYM(set_state, "fmi2SetFMUstate");
    SYM(free_state, "fmi2FreeFMUstate");
    SYM(ser_size, "fmi2SerializedFMUstateSize");
    SYM(serialize, "fmi2SerializeFMUstate");
    SYM(deserialize, "fmi2DeSerializeFMUstate");
#undef SYM
}

/* A xorshift64* generator: the same sequence on every platform. */
static uint64_t rng_state;
static uint64_t rng(void) {
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return rng_state * 2685821657736338717ULL;
}
static double rng_real(void) {
    static const double special[] = {0.0, -1.0, 1e300, -1e300, 1e-300, 0.5, 500.0};
    uint64_t k = rng() % 16;
    if (k == 0) return NAN;
    if (k == 1) return INFINITY;
    if (k < 9) return special[k - 2];
    return ((double)(rng() >> 11) / 9007199254740992.0 - 0.5) * 200.0;
}

/*
 * CALLS pseudo-random calls on slot S: get/set of valid and invalid value references,
 * NaN/huge inputs, steps of random size (some at a wrong communication point), state
 * snapshots, serialization, reset and the initialization calls out of order. The
 * master keeps its own time t (advanced by each accepted step) and prints one line per
 * call. A getr that says OK with a non-finite output is reported as a failure.
 */
static void fuzz(int s, int line, char **p) {
    Slot *sl = lib_of(s, line);
    uint64_t seed = strtoull(need(p, line), NULL, 10);
    long calls = need_long(p, line), k, i;
    double t = need_double(p, line), t0 = t;
    fmi2ValueReference vr[MAXN];
    int n = read_vrs(p, line, vr);
    fmi2FMUstate st = NULL;
    rng_state = seed * 0x9E3779B97F4A7C15ULL + 1;
    for (k = 0; k < calls; k++) {
        int before = log_count, op = (int)(rng() % 12);
        fmi2Status r = 0;
        fmi2ValueReference v[4];
        fmi2Real x[4];
        size_t m = (size_t)(rng() % 4);
        for (i = 0; i < (long)m; i++) {
            v[i] = (rng() % 8 == 0) ? (fmi2ValueReference)(rng() % 100000) : vr[rng() % n];
            x[i] = rng_real();
        }
        switch (op) {
        case 0:
        case 1:
            r = sl->set_real(sl->c, v, m, x);
            break;
        case 2:
        case 3:
            r = sl->get_real(sl->c, v, m, x);
            break;
        case 4:
        case 5: {
            double h = (rng() % 10 == 0) ? rng_real() : 1e-3 * (double)(1 + rng() % 5);
            double at = (rng() % 10 == 0) ? t + 1.0 : t;
            r = sl->do_step(sl->c, at, h, 1);
            if (r == 0 && at == t) t += h;
            break;
        }
        case 6:
            r = sl->get_state(sl->c, &st);
            break;
        case 7:
            r = st ? sl->set_state(sl->c, st) : sl->free_state(sl->c, &st);
            break;
        case 8: {
            size_t size = 0;
            r = st ? sl->ser_size(sl->c, st, &size) : sl->ser_size(sl->c, NULL, &size);
            if (r == 0 && st && size > 0 && size < (1u << 26)) {
                fmi2Byte *b = (fmi2Byte *)malloc(size);
                fmi2FMUstate back = NULL;
                r = sl->serialize(sl->c, st, b, size);
                if (r == 0) {
                    if (rng() % 2) b[rng() % size] ^= (fmi2Byte)(1 + rng() % 255);
                    r = sl->deserialize(sl->c, b, size, &back);
                    if (r == 0) sl->free_state(sl->c, &back);
                }
                free(b);
            }
            break;
        }
        case 9:
            r = sl->reset(sl->c);
            if (r == 0) t = t0;
            break;
        case 10:
            r = (rng() % 2) ? sl->enter(sl->c) : sl->exit(sl->c);
            break;
        default:
            r = sl->setup(sl->c, 0, 0.0, t0, 0, 0.0);
            break;
        }
        printf("%d fuzz-%ld op=%d %d logs=%d", line, k, op, r, log_count - before);
        if (op == 2 || op == 3) {
            if (r <= 1) {
                for (i = 0; i < (long)m; i++) {
                    print_real(x[i]);
                    if (!isfinite(x[i])) printf(" NONFINITE-OK");
                }
            }
        }
        printf("\n");
    }
    if (st) sl->free_state(sl->c, &st);
}

static void command(const char *cmd, char **rest_of_line, int line) {
    char *p = *rest_of_line;
    fmi2ValueReference vr[MAXN];
    fmi2Real x[MAXN];
    fmi2Integer xi[MAXN];
    int before = log_count, s, n, i;
    fmi2Status st;
    if (strcmp(cmd, "load") == 0) {
        char *id;
        s = slot_of(&p, line);
        if (s < 0) fail(line, "load needs a slot");
        id = need(&p, line);
        load(s, id, rest(&p), line);
        printf("%d load ok\n", line);
    } else if (strcmp(cmd, "inst") == 0) {
        char *name, *guid;
        Slot *sl;
        s = slot_of(&p, line);
        if (s < 0) fail(line, "inst needs a slot");
        sl = lib_of(s, line);
        name = need(&p, line);
        guid = need(&p, line);
        sl->c = sl->instantiate(name, 1, guid, rest(&p), &callbacks, 0, 1);
        printf("%d inst %s logs=%d\n", line, sl->c ? "ok" : "null", log_count - before);
    } else if (strcmp(cmd, "setup") == 0) {
        char *stop;
        double t0;
        s = slot_of(&p, line);
        t0 = need_double(&p, line);
        stop = need(&p, line);
        st = lib_of(s, line)->setup(comp(s), 0, 0.0, t0, strcmp(stop, "-") != 0,
                                    strcmp(stop, "-") ? strtod(stop, NULL) : 0.0);
        status_line(line, cmd, st, before);
        printf("\n");
    } else if (strcmp(cmd, "enter") == 0 || strcmp(cmd, "exit") == 0 ||
               strcmp(cmd, "term") == 0 || strcmp(cmd, "reset") == 0) {
        Slot *sl;
        s = slot_of(&p, line);
        sl = lib_of(s, line);
        st = cmd[0] == 'e' ? (cmd[1] == 'n' ? sl->enter(comp(s)) : sl->exit(comp(s)))
             : cmd[0] == 't' ? sl->terminate(comp(s))
                             : sl->reset(comp(s));
        status_line(line, cmd, st, before);
        printf("\n");
    } else if (strcmp(cmd, "free") == 0) {
        s = slot_of(&p, line);
        lib_of(s, line)->free_instance(comp(s));
        if (s >= 0) slots[s].c = NULL;
        printf("%d free logs=%d\n", line, log_count - before);
    } else if (strcmp(cmd, "setr") == 0 || strcmp(cmd, "seti") == 0) {
        int real = cmd[3] == 'r';
        s = slot_of(&p, line);
        n = read_vrs(&p, line, vr);
        for (i = 0; i < n; i++) {
            if (real)
                x[i] = need_double(&p, line);
            else
                xi[i] = (fmi2Integer)need_long(&p, line);
        }
        st = real ? lib_of(s, line)->set_real(comp(s), n ? vr : NULL, (size_t)n, n ? x : NULL)
                  : lib_of(s, line)->set_integer(comp(s), n ? vr : NULL, (size_t)n,
                                                 n ? xi : NULL);
        status_line(line, cmd, st, before);
        printf("\n");
    } else if (strcmp(cmd, "getr") == 0 || strcmp(cmd, "geti") == 0) {
        int real = cmd[3] == 'r';
        s = slot_of(&p, line);
        n = read_vrs(&p, line, vr);
        st = real ? lib_of(s, line)->get_real(comp(s), n ? vr : NULL, (size_t)n, n ? x : NULL)
                  : lib_of(s, line)->get_integer(comp(s), n ? vr : NULL, (size_t)n,
                                                 n ? xi : NULL);
        status_line(line, cmd, st, before);
        if (st <= 1) {
            for (i = 0; i < n; i++) {
                if (real)
                    print_real(x[i]);
                else
                    printf(" %d", xi[i]);
            }
        }
        printf("\n");
    } else if (strcmp(cmd, "step") == 0) {
        double t, h;
        s = slot_of(&p, line);
        t = need_double(&p, line);
        h = need_double(&p, line);
        st = lib_of(s, line)->do_step(comp(s), t, h, 1);
        status_line(line, cmd, st, before);
        printf("\n");
    } else if (strcmp(cmd, "copy") == 0) {
        int s2;
        fmi2ValueReference a, b;
        fmi2Real v = 0.0;
        s = slot_of(&p, line);
        a = (fmi2ValueReference)need_long(&p, line);
        s2 = slot_of(&p, line);
        b = (fmi2ValueReference)need_long(&p, line);
        st = lib_of(s, line)->get_real(comp(s), &a, 1, &v);
        if (st <= 1) st = lib_of(s2, line)->set_real(comp(s2), &b, 1, &v);
        status_line(line, cmd, st, before);
        print_real(v);
        printf("\n");
    } else if (strcmp(cmd, "getstate") == 0 || strcmp(cmd, "setstate") == 0 ||
               strcmp(cmd, "freestate") == 0) {
        long k;
        Slot *sl;
        s = slot_of(&p, line);
        sl = lib_of(s, line);
        k = need_long(&p, line);
        if (k < 0 || k >= SLOTS) fail(line, "bad state slot");
        st = cmd[0] == 'g'   ? sl->get_state(comp(s), &states[k])
             : cmd[0] == 's' ? sl->set_state(comp(s), states[k])
                             : sl->free_state(comp(s), &states[k]);
        status_line(line, cmd, st, before);
        printf("\n");
    } else if (strcmp(cmd, "ser") == 0) {
        long k;
        size_t size = 0;
        Slot *sl;
        s = slot_of(&p, line);
        sl = lib_of(s, line);
        k = need_long(&p, line);
        if (k < 0 || k >= SLOTS) fail(line, "bad state slot");
        st = sl->ser_size(comp(s), states[k], &size);
        if (st <= 1) {
            free(buffers[k]);
            buffers[k] = (fmi2Byte *)malloc(size ? size : 1);
            buffer_len[k] = size;
            st = sl->serialize(comp(s), states[k], buffers[k], size);
        }
        status_line(line, cmd, st, before);
        printf(" %lu\n", (unsigned long)size);
    } else if (strcmp(cmd, "deser") == 0) {
        long k;
        s = slot_of(&p, line);
        k = need_long(&p, line);
        if (k < 0 || k >= SLOTS || !buffers[k]) fail(line, "no buffer");
        st = lib_of(s, line)->deserialize(comp(s), buffers[k], buffer_len[k], &states[k]);
        status_line(line, cmd, st, before);
        printf("\n");
    } else if (strcmp(cmd, "corrupt") == 0 || strcmp(cmd, "truncate") == 0) {
        long k = need_long(&p, line), at = need_long(&p, line);
        if (k < 0 || k >= SLOTS || !buffers[k] || at < 0 || (size_t)at >= buffer_len[k])
            fail(line, "bad buffer position");
        if (cmd[0] == 'c')
            buffers[k][at] ^= (fmi2Byte)0xff;
        else
            buffer_len[k] = (size_t)at;
        printf("%d %s ok\n", line, cmd);
    } else if (strcmp(cmd, "fuzz") == 0) {
        s = slot_of(&p, line);
        if (s < 0) fail(line, "fuzz needs a slot");
        fuzz(s, line, &p);
    } else {
        fail(line, "unknown command");
    }
}

int main(int argc, char **argv) {
    callbacks.logger = logger;
    callbacks.allocateMemory = calloc;
    callbacks.freeMemory = free;
    return master_main(argc, argv);
}
