/*
 * The importer's fmi2CallbackLogger (see fmi2/src/host.rs).
 *
 * FMI 2.0 declares the logger as a C-variadic function: `message` is a printf format
 * and its arguments follow it. Stable Rust cannot define a variadic function, so this
 * one formats the message with vsnprintf and forwards the finished text to a plain
 * (non-variadic) callback taken from the component environment, where the Rust side
 * keeps a `LogEnv { forward, ctx }`.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void (*smartbeam_log_forward)(void *ctx, const char *instance, unsigned int status,
                                      const char *category, const char *message);

/* Layout shared with `LogEnv` in host.rs (#[repr(C)]). */
struct smartbeam_log_env {
    smartbeam_log_forward forward;
    void *ctx;
};

void smartbeam_fmi2_host_logger(void *env, const char *instance, unsigned int status,
                                const char *category, const char *message, ...) {
    struct smartbeam_log_env *e = (struct smartbeam_log_env *)env;
    char small[1024];
    char *heap;
    va_list ap;
    int n;

    if (e == NULL || e->forward == NULL) {
        return;
    }
    if (message == NULL) {
        e->forward(e->ctx, instance, status, category, NULL);
        return;
    }
    va_start(ap, message);
    n = vsnprintf(small, sizeof small, message, ap);
    va_end(ap);
    if (n < 0) {
        /* Not a valid format: hand over the text as it came. */
        e->forward(e->ctx, instance, status, category, message);
        return;
    }
    if ((size_t)n < sizeof small) {
        e->forward(e->ctx, instance, status, category, small);
        return;
    }
    heap = (char *)malloc((size_t)n + 1);
    if (heap == NULL) {
        /* Out of memory: the first 1023 characters are better than nothing. */
        e->forward(e->ctx, instance, status, category, small);
        return;
    }
    va_start(ap, message);
    vsnprintf(heap, (size_t)n + 1, message, ap);
    va_end(ap);
    e->forward(e->ctx, instance, status, category, heap);
    free(heap);
}
