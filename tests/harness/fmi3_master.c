/*
 * A scripted FMI 3.0 master (Co-Simulation and Model Exchange) in plain C, the same
 * source for every platform.
 *
 * The test suite compiles it with gcc (Linux) and with x86_64-w64-mingw32-gcc (Windows,
 * run under wine64), feeds both the same script of FMI calls and compares what they
 * print: the x86_64-windows DLL and the x86_64-linux library of one FMU must give the
 * same statuses, log-message counts and numbers. The scaffolding (libraries, script,
 * log counting, printing) is master_common.h, shared with fmi2_master.c.
 *
 * Usage: fmi3_master SCRIPT   (or "-" for standard input)
 *
 * One command per line; `#` starts a comment. S is an instance slot 0..7. FMI 3.0
 * variables may be arrays, so the value calls take a count of value references and a
 * count of values (all elements of the arrays, in order).
 *
 *   load S ID DIR...              load DIR/ID.so (Linux) or DIR\ID.dll (Windows)
 *   cs S NAME TOKEN PATH...       fmi3InstantiateCoSimulation (logging on, no event mode,
 *                                 no early return); PATH the resource directory
 *   me S NAME TOKEN PATH...       fmi3InstantiateModelExchange (logging on)
 *   enter S T0                    fmi3EnterInitializationMode (no tolerance, no stop time)
 *   exit S | term S | reset S | free S | event S | cont S
 *                                 cont: fmi3EnterContinuousTimeMode, event: ...EventMode
 *   update S                      fmi3UpdateDiscreteStates; prints its six results
 *   setf S N VR... M V...         fmi3SetFloat64 of M values
 *   getf S N VR... M              fmi3GetFloat64 of M values; prints them
 *   geti S N VR... M              fmi3GetInt32 of M values; prints them
 *   copy S VR M S2 VR2            get M Float64 values of S, set them on S2
 *   step S T H                    fmi3DoStep(T, H, noSetFMUStatePriorToCurrentPoint =
 *                                 true); prints eventHandlingNeeded, terminateSimulation,
 *                                 earlyReturn, lastSuccessfulTime
 *   nx S                          fmi3GetNumberOfContinuousStates; prints it
 *   time S T                      fmi3SetTime
 *   setx S M V...                 fmi3SetContinuousStates
 *   getx S M | getdx S M          fmi3GetContinuousStates / ...StateDerivatives; prints them
 *   done S                        fmi3CompletedIntegratorStep(true); prints enterEventMode,
 *                                 terminateSimulation
 *   dd S N VR... N2 VR... M SEED... K
 *                                 fmi3GetDirectionalDerivative of the unknowns VR (K
 *                                 values) w.r.t. the knowns VR2 with the M seeds; prints
 *                                 the K sensitivities
 *
 * Every command prints `<line> <command> <status> logs=<n> [values…]`, n the log
 * messages the FMU sent during the call (themselves printed as `LOG …` lines). Values
 * are printed with 17 significant digits (exact for doubles). The output ends with `END`.
 */
#include <stdbool.h>

#include "master_common.h"

/* The FMI 3.0 types this master uses (FMI 3.0 §2.2.2, fmi3PlatformTypes.h). */
typedef void *fmi3Instance;
typedef void *fmi3InstanceEnvironment;
typedef uint32_t fmi3ValueReference;
typedef double fmi3Float64;
typedef int32_t fmi3Int32;
typedef bool fmi3Boolean;
typedef const char *fmi3String;
typedef int fmi3Status; /* fmi3OK .. fmi3Fatal */
typedef void (*fmi3LogMessageCallback)(fmi3InstanceEnvironment, fmi3Status, fmi3String,
                                       fmi3String);
typedef void (*fmi3IntermediateUpdateCallback)(fmi3InstanceEnvironment, fmi3Float64,
                                               fmi3Boolean, fmi3Boolean, fmi3Boolean,
                                               fmi3Boolean, fmi3Boolean *, fmi3Float64 *);

typedef struct {
    lib_handle lib;
    fmi3Instance (*instantiate_cs)(fmi3String, fmi3String, fmi3String, fmi3Boolean,
                                   fmi3Boolean, fmi3Boolean, fmi3Boolean,
                                   const fmi3ValueReference *, size_t,
                                   fmi3InstanceEnvironment, fmi3LogMessageCallback,
                                   fmi3IntermediateUpdateCallback);
    fmi3Instance (*instantiate_me)(fmi3String, fmi3String, fmi3String, fmi3Boolean,
                                   fmi3Boolean, fmi3InstanceEnvironment,
                                   fmi3LogMessageCallback);
    void (*free_instance)(fmi3Instance);
    fmi3Status (*enter)(fmi3Instance, fmi3Boolean, fmi3Float64, fmi3Float64, fmi3Boolean,
                        fmi3Float64);
    fmi3Status (*exit)(fmi3Instance);
    fmi3Status (*terminate)(fmi3Instance);
    fmi3Status (*reset)(fmi3Instance);
    fmi3Status (*enter_event)(fmi3Instance);
    fmi3Status (*enter_cont)(fmi3Instance);
    fmi3Status (*update)(fmi3Instance, fmi3Boolean *, fmi3Boolean *, fmi3Boolean *,
                         fmi3Boolean *, fmi3Boolean *, fmi3Float64 *);
    fmi3Status (*get_f64)(fmi3Instance, const fmi3ValueReference *, size_t, fmi3Float64 *,
                          size_t);
    fmi3Status (*set_f64)(fmi3Instance, const fmi3ValueReference *, size_t,
                          const fmi3Float64 *, size_t);
    fmi3Status (*get_i32)(fmi3Instance, const fmi3ValueReference *, size_t, fmi3Int32 *,
                          size_t);
    fmi3Status (*do_step)(fmi3Instance, fmi3Float64, fmi3Float64, fmi3Boolean, fmi3Boolean *,
                          fmi3Boolean *, fmi3Boolean *, fmi3Float64 *);
    /* Model Exchange: absent (NULL) in a Co-Simulation-only library. */
    fmi3Status (*n_states)(fmi3Instance, size_t *);
    fmi3Status (*set_time)(fmi3Instance, fmi3Float64);
    fmi3Status (*set_x)(fmi3Instance, const fmi3Float64 *, size_t);
    fmi3Status (*get_x)(fmi3Instance, fmi3Float64 *, size_t);
    fmi3Status (*get_dx)(fmi3Instance, fmi3Float64 *, size_t);
    fmi3Status (*completed)(fmi3Instance, fmi3Boolean, fmi3Boolean *, fmi3Boolean *);
    fmi3Status (*dir_der)(fmi3Instance, const fmi3ValueReference *, size_t,
                          const fmi3ValueReference *, size_t, const fmi3Float64 *, size_t,
                          fmi3Float64 *, size_t);
    fmi3Instance c;
    char name[64];
} Slot;

static Slot slots[SLOTS];

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                   fmi3String message) {
    /* The environment is the slot: its instance name goes into the LOG line. */
    log_line(env ? ((Slot *)env)->name : NULL, status, category, message);
}

static Slot *slot(int s, int line) {
    if (s < 0) fail(line, "FMI 3.0 calls need a slot");
    if (!slots[s].lib) fail(line, "slot has no library loaded");
    return &slots[s];
}

/* A Model Exchange function the library may lack: fails the script if it does. */
#define NEED(sl, field, line) \
    if (!(sl)->field) fail(line, "the library has no " #field " function")

static void load(int s, const char *id, const char *dir, int line) {
    Slot *sl = &slots[s];
    sl->lib = load_library(id, dir, line);
#define SYM(field, name) *(void **)(&sl->field) = sym(sl->lib, name, line)
#define OPT(field, name) *(void **)(&sl->field) = lib_sym(sl->lib, name)
    SYM(instantiate_cs, "fmi3InstantiateCoSimulation");
    SYM(instantiate_me, "fmi3InstantiateModelExchange");
    SYM(free_instance, "fmi3FreeInstance");
    SYM(enter, "fmi3EnterInitializationMode");
    SYM(exit, "fmi3ExitInitializationMode");
    SYM(terminate, "fmi3Terminate");
    SYM(reset, "fmi3Reset");
    SYM(enter_event, "fmi3EnterEventMode");
    SYM(enter_cont, "fmi3EnterContinuousTimeMode");
    SYM(update, "fmi3UpdateDiscreteStates");
    SYM(get_f64, "fmi3GetFloat64");
    SYM(set_f64, "fmi3SetFloat64");
    SYM(get_i32, "fmi3GetInt32");
    SYM(do_step, "fmi3DoStep");
    OPT(n_states, "fmi3GetNumberOfContinuousStates");
    OPT(set_time, "fmi3SetTime");
    OPT(set_x, "fmi3SetContinuousStates");
    OPT(get_x, "fmi3GetContinuousStates");
    OPT(get_dx, "fmi3GetContinuousStateDerivatives");
    OPT(completed, "fmi3CompletedIntegratorStep");
    OPT(dir_der, "fmi3GetDirectionalDerivative");
#undef OPT
#undef SYM
}

/* A count M (0..MAXN) followed by M doubles (strtod: `nan`, `inf`, `1e300`). */
static size_t read_reals(char **p, int line, fmi3Float64 *x) {
    long n = need_long(p, line), i;
    if (n < 0 || n > MAXN) fail(line, "bad count");
    for (i = 0; i < n; i++) x[i] = need_double(p, line);
    return (size_t)n;
}

static size_t read_count(char **p, int line) {
    long n = need_long(p, line);
    if (n < 0 || n > MAXN) fail(line, "bad count");
    return (size_t)n;
}

static void print_reals(fmi3Status st, const fmi3Float64 *x, size_t n) {
    size_t i;
    if (st <= 1)
        for (i = 0; i < n; i++) print_real(x[i]);
    printf("\n");
}

static void command(const char *cmd, char **rest_of_line, int line) {
    char *p = *rest_of_line;
    fmi3ValueReference vr[MAXN], vr2[MAXN];
    fmi3Float64 x[MAXN], y[MAXN];
    fmi3Int32 xi[MAXN];
    int before = log_count, s = slot_of(&p, line), n, n2;
    size_t m, k, i;
    fmi3Status st;
    Slot *sl;
    if (strcmp(cmd, "load") == 0) {
        char *id;
        if (s < 0) fail(line, "load needs a slot");
        id = need(&p, line);
        load(s, id, rest(&p), line);
        printf("%d load ok\n", line);
        return;
    }
    sl = slot(s, line);
    if (strcmp(cmd, "cs") == 0 || strcmp(cmd, "me") == 0) {
        char *name = need(&p, line), *tok = need(&p, line), *path = rest(&p);
        snprintf(sl->name, sizeof sl->name, "%s", name);
        sl->c = cmd[0] == 'c'
                    ? sl->instantiate_cs(name, tok, path, false, true, false, false, NULL, 0,
                                         sl, logger, NULL)
                    : sl->instantiate_me(name, tok, path, false, true, sl, logger);
        printf("%d %s %s logs=%d\n", line, cmd, sl->c ? "ok" : "null", log_count - before);
    } else if (strcmp(cmd, "enter") == 0) {
        st = sl->enter(sl->c, false, 0.0, need_double(&p, line), false, 0.0);
        status_line(line, cmd, st, before);
        printf("\n");
    } else if (strcmp(cmd, "exit") == 0 || strcmp(cmd, "term") == 0 ||
               strcmp(cmd, "reset") == 0 || strcmp(cmd, "event") == 0 ||
               strcmp(cmd, "cont") == 0) {
        st = cmd[0] == 'e' ? (cmd[1] == 'x' ? sl->exit(sl->c) : sl->enter_event(sl->c))
             : cmd[0] == 't' ? sl->terminate(sl->c)
             : cmd[0] == 'r' ? sl->reset(sl->c)
                             : sl->enter_cont(sl->c);
        status_line(line, cmd, st, before);
        printf("\n");
    } else if (strcmp(cmd, "free") == 0) {
        sl->free_instance(sl->c);
        sl->c = NULL;
        printf("%d free logs=%d\n", line, log_count - before);
    } else if (strcmp(cmd, "update") == 0) {
        fmi3Boolean f[5] = {false, false, false, false, false};
        fmi3Float64 next = 0.0;
        st = sl->update(sl->c, &f[0], &f[1], &f[2], &f[3], &f[4], &next);
        status_line(line, cmd, st, before);
        for (i = 0; i < 5; i++) printf(" %d", (int)f[i]);
        print_real(next);
        printf("\n");
    } else if (strcmp(cmd, "setf") == 0) {
        n = read_vrs(&p, line, vr);
        m = read_reals(&p, line, x);
        st = sl->set_f64(sl->c, n ? vr : NULL, (size_t)n, m ? x : NULL, m);
        status_line(line, cmd, st, before);
        printf("\n");
    } else if (strcmp(cmd, "getf") == 0 || strcmp(cmd, "geti") == 0) {
        n = read_vrs(&p, line, vr);
        m = read_count(&p, line);
        if (cmd[3] == 'f') {
            st = sl->get_f64(sl->c, n ? vr : NULL, (size_t)n, m ? x : NULL, m);
            status_line(line, cmd, st, before);
            print_reals(st, x, m);
        } else {
            st = sl->get_i32(sl->c, n ? vr : NULL, (size_t)n, m ? xi : NULL, m);
            status_line(line, cmd, st, before);
            if (st <= 1)
                for (i = 0; i < m; i++) printf(" %d", (int)xi[i]);
            printf("\n");
        }
    } else if (strcmp(cmd, "copy") == 0) {
        fmi3ValueReference a, b;
        int s2;
        a = (fmi3ValueReference)need_long(&p, line);
        m = read_count(&p, line);
        s2 = slot_of(&p, line);
        b = (fmi3ValueReference)need_long(&p, line);
        st = sl->get_f64(sl->c, &a, 1, x, m);
        if (st <= 1) st = slot(s2, line)->set_f64(slots[s2].c, &b, 1, x, m);
        status_line(line, cmd, st, before);
        print_reals(0, x, m);
    } else if (strcmp(cmd, "step") == 0) {
        fmi3Boolean f[3] = {false, false, false};
        fmi3Float64 t = need_double(&p, line), h = need_double(&p, line), last = 0.0;
        st = sl->do_step(sl->c, t, h, true, &f[0], &f[1], &f[2], &last);
        status_line(line, cmd, st, before);
        printf(" %d %d %d", (int)f[0], (int)f[1], (int)f[2]);
        print_real(last);
        printf("\n");
    } else if (strcmp(cmd, "nx") == 0) {
        size_t count = 0;
        NEED(sl, n_states, line);
        st = sl->n_states(sl->c, &count);
        status_line(line, cmd, st, before);
        printf(" %lu\n", (unsigned long)count);
    } else if (strcmp(cmd, "time") == 0) {
        NEED(sl, set_time, line);
        st = sl->set_time(sl->c, need_double(&p, line));
        status_line(line, cmd, st, before);
        printf("\n");
    } else if (strcmp(cmd, "setx") == 0) {
        NEED(sl, set_x, line);
        m = read_reals(&p, line, x);
        st = sl->set_x(sl->c, m ? x : NULL, m);
        status_line(line, cmd, st, before);
        printf("\n");
    } else if (strcmp(cmd, "getx") == 0 || strcmp(cmd, "getdx") == 0) {
        m = read_count(&p, line);
        if (cmd[3] == 'x') {
            NEED(sl, get_x, line);
            st = sl->get_x(sl->c, m ? x : NULL, m);
        } else {
            NEED(sl, get_dx, line);
            st = sl->get_dx(sl->c, m ? x : NULL, m);
        }
        status_line(line, cmd, st, before);
        print_reals(st, x, m);
    } else if (strcmp(cmd, "done") == 0) {
        fmi3Boolean f[2] = {false, false};
        NEED(sl, completed, line);
        st = sl->completed(sl->c, true, &f[0], &f[1]);
        status_line(line, cmd, st, before);
        printf(" %d %d\n", (int)f[0], (int)f[1]);
    } else if (strcmp(cmd, "dd") == 0) {
        NEED(sl, dir_der, line);
        n = read_vrs(&p, line, vr);
        n2 = read_vrs(&p, line, vr2);
        m = read_reals(&p, line, x);
        k = read_count(&p, line);
        st = sl->dir_der(sl->c, vr, (size_t)n, vr2, (size_t)n2, x, m, y, k);
        status_line(line, cmd, st, before);
        print_reals(st, y, k);
    } else {
        fail(line, "unknown command");
    }
}

int main(int argc, char **argv) { return master_main(argc, argv); }
