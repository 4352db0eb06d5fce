/*
 * The FMI 2.0 logger callback is variadic (printf-style). Stable Rust cannot
 * define a variadic function, so this shim formats the message with vsnprintf
 * and hands the finished text to a Rust function reached through the
 * componentEnvironment pointer. It also provides the memory callbacks.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>

/* Mirrors `binding::LogEnvironment` (repr(C)) on the Rust side. */
typedef struct {
    void (*forward)(void *sink, const char *instance_name, int status,
                    const char *category, const char *message);
    void *sink;
} fmi_master_log_environment;

void fmi_master_logger(void *component_environment, const char *instance_name,
                       int status, const char *category, const char *message,
                       ...) {
    fmi_master_log_environment *env =
        (fmi_master_log_environment *)component_environment;
    if (env == NULL || env->forward == NULL) {
        return;
    }
    if (message == NULL) {
        env->forward(env->sink, instance_name, status, category, "");
        return;
    }

    char small[1024];
    va_list args;
    va_list retry;
    va_start(args, message);
    va_copy(retry, args);
    int needed = vsnprintf(small, sizeof small, message, args);
    va_end(args);

    if (needed < 0) {
        /* An invalid format: pass the raw text rather than lose the message. */
        env->forward(env->sink, instance_name, status, category, message);
    } else if ((size_t)needed < sizeof small) {
        env->forward(env->sink, instance_name, status, category, small);
    } else {
        char *large = (char *)malloc((size_t)needed + 1);
        if (large == NULL) {
            env->forward(env->sink, instance_name, status, category, small);
        } else {
            vsnprintf(large, (size_t)needed + 1, message, retry);
            env->forward(env->sink, instance_name, status, category, large);
            free(large);
        }
    }
    va_end(retry);
}

void *fmi_master_allocate_memory(size_t count, size_t size) {
    return calloc(count, size);
}

void fmi_master_free_memory(void *pointer) { free(pointer); }
