/* The call-cost harness of `fmu-build bench --calls` (docs/PERFORMANCE.md, "Instructions per
 * call"). It loads one unit binary through the FMI C ABI (dlopen, nothing else), instantiates it
 * (FMI 2.0 or 3.0, co-simulation or Model Exchange), runs WARM steps of one call sequence in
 * warm_up() and then K more in bench_loop(). Both run the same inlined loop; callgrind, started
 * with --toggle-collect=bench_loop, counts only the second, so instructions per step =
 * collected / K. The loop keeps what it needs in registers and ORs the statuses together
 * (checked once after the loop): its own cost is what the stub binary "-" measures.
 *
 * usage: harness FMI SEQUENCE BINARY RESOURCES TOKEN H WARM K NX NZ DU IN_VRS OUT_VRS
 *   FMI        2 or 3
 *   SEQUENCE   cs-step-get, cs-step, cs-get, cs-set-step-get, cs-set-get-step, me-euler,
 *              me-first3 (see run_steps)
 *   BINARY     the unit's shared library, or "-" for stubs that return OK (the harness alone)
 *   RESOURCES  FMI 2.0: the resources folder as a file:// URI; FMI 3.0: its path, ending in /
 *   TOKEN      the GUID (2.0) or instantiation token (3.0)
 *   H          the step: communication step (CS), Euler step (ME)
 *   NX NZ      states and event indicators (ME; 0 0 for CS)
 *   DU         what each step adds to every input before setting them (cs-set-*)
 *   IN_VRS     comma-separated value references of the inputs set ("-": none); FMI 3.0: an
 *              array variable as VR*N, N its number of elements (nValues counts them all)
 *   OUT_VRS    comma-separated value references of the values read ("-": none), as IN_VRS
 * On success it prints one line "values: v1 v2 ..." (%.17g): the values read after the last
 * step (CS, one read after the measured loop) or the states (ME), for the same-work check. */

#include <alloca.h>
#include <dlfcn.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- the FMI types this harness uses (FMI 2.0 fmi2TypesPlatform.h, FMI 3.0
 * fmi3PlatformTypes.h) ---- */
typedef void *fmi2Component;
typedef int fmi2Status;
typedef int fmi2Boolean;
typedef unsigned int fmi2ValueReference;
typedef struct {
    void (*logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} fmi2CallbackFunctions;
typedef struct {
    fmi2Boolean newDiscreteStatesNeeded, terminateSimulation, nominalsOfContinuousStatesChanged,
        valuesOfContinuousStatesChanged, nextEventTimeDefined;
    double nextEventTime;
} fmi2EventInfo;

typedef void *fmi3Instance;
typedef int fmi3Status;
typedef uint32_t fmi3ValueReference;
typedef void (*fmi3LogMessageCallback)(void *, fmi3Status, const char *, const char *);

enum { MAX_VALUES = 64 };

/* Every entry point the harness calls: the set-up ones, then the per-step ones. */
typedef struct {
    fmi2Component (*instantiate2)(const char *, int, const char *, const char *,
                                  const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
    fmi2Status (*setup2)(fmi2Component, fmi2Boolean, double, double, fmi2Boolean, double);
    fmi2Status (*enter_init2)(fmi2Component);
    fmi2Status (*exit_init2)(fmi2Component);
    fmi2Status (*new_discrete2)(fmi2Component, fmi2EventInfo *);
    fmi2Status (*enter_ct2)(fmi2Component);
    fmi2Status (*terminate2)(fmi2Component);
    void (*free2)(fmi2Component);
    fmi2Status (*do_step2)(fmi2Component, double, double, fmi2Boolean);
    fmi2Status (*get_real2)(fmi2Component, const fmi2ValueReference *, size_t, double *);
    fmi2Status (*set_real2)(fmi2Component, const fmi2ValueReference *, size_t, const double *);
    fmi2Status (*set_time2)(fmi2Component, double);
    fmi2Status (*set_states2)(fmi2Component, const double *, size_t);
    fmi2Status (*get_derivatives2)(fmi2Component, double *, size_t);
    fmi2Status (*get_indicators2)(fmi2Component, double *, size_t);
    fmi2Status (*completed2)(fmi2Component, fmi2Boolean, fmi2Boolean *, fmi2Boolean *);

    fmi3Instance (*instantiate_cs3)(const char *, const char *, const char *, bool, bool, bool,
                                    bool, const fmi3ValueReference *, size_t, void *,
                                    fmi3LogMessageCallback, void *);
    fmi3Instance (*instantiate_me3)(const char *, const char *, const char *, bool, bool, void *,
                                    fmi3LogMessageCallback);
    fmi3Status (*enter_init3)(fmi3Instance, bool, double, double, bool, double);
    fmi3Status (*exit_init3)(fmi3Instance);
    fmi3Status (*update_discrete3)(fmi3Instance, bool *, bool *, bool *, bool *, bool *, double *);
    fmi3Status (*enter_ct3)(fmi3Instance);
    fmi3Status (*terminate3)(fmi3Instance);
    void (*free3)(fmi3Instance);
    fmi3Status (*do_step3)(fmi3Instance, double, double, bool, bool *, bool *, bool *, double *);
    fmi3Status (*get_float64_3)(fmi3Instance, const fmi3ValueReference *, size_t, double *, size_t);
    fmi3Status (*set_float64_3)(fmi3Instance, const fmi3ValueReference *, size_t, const double *,
                                size_t);
    fmi3Status (*set_time3)(fmi3Instance, double);
    fmi3Status (*set_states3)(fmi3Instance, const double *, size_t);
    fmi3Status (*get_derivatives3)(fmi3Instance, double *, size_t);
    fmi3Status (*get_indicators3)(fmi3Instance, double *, size_t);
    fmi3Status (*completed3)(fmi3Instance, bool, bool *, bool *);
} Api;

typedef enum {
    CS_STEP_GET,     /* DoStep, then Get the outputs */
    CS_STEP,         /* DoStep alone */
    CS_GET,          /* Get alone */
    CS_SET_STEP_GET, /* Set the inputs, DoStep, Get */
    CS_SET_GET_STEP, /* Set the inputs, Get, DoStep (a master's order for a feedthrough unit) */
    ME_EULER,        /* x += h dx, SetTime, SetContinuousStates, GetDerivatives,
                        GetEventIndicators, CompletedIntegratorStep (fmpy's Euler step) */
    ME_FIRST3,       /* x += h dx, SetTime, SetContinuousStates, GetDerivatives */
} Sequence;

static const char *const SEQUENCES[] = {"cs-step-get",     "cs-step",  "cs-get",
                                        "cs-set-step-get", "cs-set-get-step", "me-euler",
                                        "me-first3"};

typedef struct {
    Api api;
    void *instance;
    double t0, h, du;
    long steps; /* steps taken so far */
    fmi3ValueReference in_vr[MAX_VALUES], out_vr[MAX_VALUES];
    size_t n_in, n_out, nx, nz;
    size_t n_in_values, n_out_values; /* FMI 3.0's nValues (an array counts its elements) */
    double in[MAX_VALUES], out[MAX_VALUES], x[MAX_VALUES], dx[MAX_VALUES], z[MAX_VALUES];
    int flags; /* an event or a termination a CompletedIntegratorStep asked for */
} Run;

static void die(const char *what) {
    fprintf(stderr, "harness: %s\n", what);
    exit(1);
}

/* ---- one loop for both versions: the per-step calls, hot values in locals ---- */

/* The steps of `seq`, on FMI version `v`. Always inlined with a constant `v`, so each call
 * below is one indirect call: DoStep, Get, Set and CompletedIntegratorStep differ between the
 * versions, the time, state and indicator entries have the same signature in both. */
#define STEPS(BODY)                                                                           \
    for (long k = 0; k < n; k++) {                                                            \
        const double t = t0 + (double)(first + k) * h;                                        \
        (void)t;                                                                              \
        BODY                                                                                  \
    }
#define BY_VERSION(call2, call3) (v == 2 ? (call2) : (call3))
#define DO_STEP BY_VERSION(step2(c, t, h, 1), step3(c, t, h, true, &event3, &end3, &early, &last))
#define GET BY_VERSION(get2(c, out_vr, n_out, out), get3(c, out_vr, n_out, out, n_out_values))
#define SET BY_VERSION(set2(c, in_vr, n_in, in), set3(c, in_vr, n_in, in, n_in_values))
#define COMPLETED BY_VERSION(completed2(c, 1, &event2, &end2), completed3(c, true, &event3, &end3))
#define ADVANCE_INPUTS for (size_t j = 0; j < BY_VERSION(n_in, n_in_values); j++) in[j] += du;
#define EULER_STATES                                                                          \
    for (size_t i = 0; i < nx; i++) x[i] += h * dx[i];                                        \
    st |= set_time(c, t + h);                                                                 \
    st |= set_states(c, x, nx);                                                               \
    st |= get_dx(c, dx, nx);

static inline __attribute__((always_inline)) int run_steps(Run *r, Sequence seq, long n,
                                                           const int v) {
    const Api *a = &r->api;
    void *const c = r->instance;
    const double t0 = r->t0, h = r->h, du = r->du;
    const long first = r->steps;
    const size_t n_in = r->n_in, n_out = r->n_out, nx = r->nx, nz = r->nz;
    const size_t n_in_values = r->n_in_values, n_out_values = r->n_out_values;
    const fmi3ValueReference *const in_vr = r->in_vr, *const out_vr = r->out_vr;
    double *const in = r->in, *const out = r->out, *const x = r->x, *const dx = r->dx,
                  *const z = r->z;
    __typeof__(a->do_step2) const step2 = a->do_step2;
    __typeof__(a->do_step3) const step3 = a->do_step3;
    __typeof__(a->get_real2) const get2 = a->get_real2;
    __typeof__(a->get_float64_3) const get3 = a->get_float64_3;
    __typeof__(a->set_real2) const set2 = a->set_real2;
    __typeof__(a->set_float64_3) const set3 = a->set_float64_3;
    __typeof__(a->completed2) const completed2 = a->completed2;
    __typeof__(a->completed3) const completed3 = a->completed3;
    __typeof__(a->set_time2) const set_time = v == 2 ? a->set_time2 : a->set_time3;
    __typeof__(a->set_states2) const set_states = v == 2 ? a->set_states2 : a->set_states3;
    __typeof__(a->get_derivatives2) const get_dx =
        v == 2 ? a->get_derivatives2 : a->get_derivatives3;
    __typeof__(a->get_indicators2) const get_z = v == 2 ? a->get_indicators2 : a->get_indicators3;
    int st = 0, flags = 0;
    fmi2Boolean event2 = 0, end2 = 0;
    bool event3 = false, end3 = false, early = false;
    double last = 0.0;
    switch (seq) {
    case CS_STEP_GET:
        STEPS(st |= DO_STEP; st |= GET;)
        break;
    case CS_STEP:
        STEPS(st |= DO_STEP;)
        break;
    case CS_GET:
        STEPS(st |= GET;)
        return st; /* no step taken */
    case CS_SET_STEP_GET:
        STEPS(ADVANCE_INPUTS st |= SET; st |= DO_STEP; st |= GET;)
        break;
    case CS_SET_GET_STEP:
        STEPS(ADVANCE_INPUTS st |= SET; st |= GET; st |= DO_STEP;)
        break;
    case ME_EULER:
        STEPS(EULER_STATES st |= get_z(c, z, nz); st |= COMPLETED;
              flags |= event2 | end2 | event3 | end3;)
        break;
    case ME_FIRST3:
        STEPS(EULER_STATES)
        break;
    }
    /* A step that asked for event handling or the end of the run, or returned early, is not
     * a plain step: the run is refused after the loop. */
    r->flags |= flags | event2 | end2 | event3 | end3 | early;
    r->steps = first + n;
    return st;
}

static int version;

/* warm_up and bench_loop are the same loop; only bench_loop is counted (--toggle-collect). */
__attribute__((noinline, noclone)) int warm_up(Run *r, Sequence seq, long n) {
    return version == 2 ? run_steps(r, seq, n, 2) : run_steps(r, seq, n, 3);
}

__attribute__((noinline, noclone)) int bench_loop(Run *r, Sequence seq, long n) {
    return version == 2 ? run_steps(r, seq, n, 2) : run_steps(r, seq, n, 3);
}

/* ---- the stub binary: every per-step entry returns OK at once ---- */

#define STUB __attribute__((noinline)) static
STUB fmi2Status stub2_step(fmi2Component c, double t, double h, fmi2Boolean b) {
    (void)c, (void)t, (void)h, (void)b;
    return 0;
}
STUB fmi2Status stub2_get(fmi2Component c, const fmi2ValueReference *v, size_t n, double *x) {
    (void)c, (void)v, (void)n, (void)x;
    return 0;
}
STUB fmi2Status stub2_set(fmi2Component c, const fmi2ValueReference *v, size_t n,
                          const double *x) {
    (void)c, (void)v, (void)n, (void)x;
    return 0;
}
STUB fmi2Status stub2_time(fmi2Component c, double t) {
    (void)c, (void)t;
    return 0;
}
STUB fmi2Status stub2_states(fmi2Component c, const double *x, size_t n) {
    (void)c, (void)x, (void)n;
    return 0;
}
STUB fmi2Status stub2_values(fmi2Component c, double *x, size_t n) {
    (void)c, (void)x, (void)n;
    return 0;
}
STUB fmi2Status stub2_completed(fmi2Component c, fmi2Boolean b, fmi2Boolean *e, fmi2Boolean *t) {
    (void)c, (void)b, (void)e, (void)t;
    return 0;
}
STUB fmi3Status stub3_step(fmi3Instance c, double t, double h, bool b, bool *e, bool *s, bool *r,
                           double *l) {
    (void)c, (void)t, (void)h, (void)b, (void)e, (void)s, (void)r, (void)l;
    return 0;
}
STUB fmi3Status stub3_get(fmi3Instance c, const fmi3ValueReference *v, size_t nv, double *x,
                          size_t n) {
    (void)c, (void)v, (void)nv, (void)x, (void)n;
    return 0;
}
STUB fmi3Status stub3_set(fmi3Instance c, const fmi3ValueReference *v, size_t nv, const double *x,
                          size_t n) {
    (void)c, (void)v, (void)nv, (void)x, (void)n;
    return 0;
}
STUB fmi3Status stub3_completed(fmi3Instance c, bool b, bool *e, bool *t) {
    (void)c, (void)b, (void)e, (void)t;
    return 0;
}

static void stub_api(Api *a) {
    a->do_step2 = stub2_step;
    a->get_real2 = stub2_get;
    a->set_real2 = stub2_set;
    a->set_time2 = stub2_time;
    a->set_states2 = stub2_states;
    a->get_derivatives2 = stub2_values;
    a->get_indicators2 = stub2_values;
    a->completed2 = stub2_completed;
    /* The time, state and value entries have the same signatures in both versions. */
    a->do_step3 = stub3_step;
    a->get_float64_3 = stub3_get;
    a->set_float64_3 = stub3_set;
    a->set_time3 = stub2_time;
    a->set_states3 = stub2_states;
    a->get_derivatives3 = stub2_values;
    a->get_indicators3 = stub2_values;
    a->completed3 = stub3_completed;
}

/* ---- loading and set-up (not counted) ---- */

static void *symbol(void *lib, const char *name) {
    void *f = dlsym(lib, name);
    if (!f) {
        fprintf(stderr, "harness: the binary has no %s\n", name);
        exit(1);
    }
    return f;
}

#define BIND(field, name) *(void **)(&a->field) = symbol(lib, name)

/* The entries of the interface in use (a co-simulation-only unit has no Model Exchange ones). */
static void bind(Api *a, void *lib, bool me) {
    if (version == 2) {
        BIND(instantiate2, "fmi2Instantiate");
        BIND(setup2, "fmi2SetupExperiment");
        BIND(enter_init2, "fmi2EnterInitializationMode");
        BIND(exit_init2, "fmi2ExitInitializationMode");
        BIND(terminate2, "fmi2Terminate");
        BIND(free2, "fmi2FreeInstance");
        BIND(get_real2, "fmi2GetReal");
        BIND(set_real2, "fmi2SetReal");
        if (!me) {
            BIND(do_step2, "fmi2DoStep");
            return;
        }
        BIND(new_discrete2, "fmi2NewDiscreteStates");
        BIND(enter_ct2, "fmi2EnterContinuousTimeMode");
        BIND(set_time2, "fmi2SetTime");
        BIND(set_states2, "fmi2SetContinuousStates");
        BIND(get_derivatives2, "fmi2GetDerivatives");
        BIND(get_indicators2, "fmi2GetEventIndicators");
        BIND(completed2, "fmi2CompletedIntegratorStep");
    } else {
        BIND(enter_init3, "fmi3EnterInitializationMode");
        BIND(exit_init3, "fmi3ExitInitializationMode");
        BIND(terminate3, "fmi3Terminate");
        BIND(free3, "fmi3FreeInstance");
        BIND(get_float64_3, "fmi3GetFloat64");
        BIND(set_float64_3, "fmi3SetFloat64");
        if (!me) {
            BIND(instantiate_cs3, "fmi3InstantiateCoSimulation");
            BIND(do_step3, "fmi3DoStep");
            return;
        }
        BIND(instantiate_me3, "fmi3InstantiateModelExchange");
        BIND(update_discrete3, "fmi3UpdateDiscreteStates");
        BIND(enter_ct3, "fmi3EnterContinuousTimeMode");
        BIND(set_time3, "fmi3SetTime");
        BIND(set_states3, "fmi3SetContinuousStates");
        BIND(get_derivatives3, "fmi3GetContinuousStateDerivatives");
        BIND(get_indicators3, "fmi3GetEventIndicators");
        BIND(completed3, "fmi3CompletedIntegratorStep");
    }
}

static void logger2(void *env, const char *name, fmi2Status status, const char *category,
                    const char *message, ...) {
    (void)env;
    va_list args;
    va_start(args, message);
    fprintf(stderr, "%s [%s] status %d: ", name ? name : "?", category ? category : "", status);
    vfprintf(stderr, message, args);
    fputc('\n', stderr);
    va_end(args);
}

static void logger3(void *env, fmi3Status status, const char *category, const char *message) {
    (void)env;
    fprintf(stderr, "[%s] status %d: %s\n", category ? category : "", status, message);
}

static void check(int status, const char *what) {
    if (status != 0) {
        fprintf(stderr, "harness: %s returned status %d\n", what, status);
        exit(1);
    }
}

static const fmi2CallbackFunctions CALLBACKS = {logger2, calloc, free, NULL, NULL};

/* Instantiates and initialises at time 0; a Model Exchange instance ends in Continuous-Time
 * Mode with its states and derivatives read into r->x, r->dx. */
static void set_up(Run *r, bool me, const char *resources, const char *token) {
    Api *a = &r->api;
    if (version == 2) {
        r->instance = a->instantiate2("bench", me ? 0 : 1, token, resources, &CALLBACKS, 0, 0);
        if (!r->instance) die("fmi2Instantiate returned NULL");
        check(a->setup2(r->instance, 0, 0.0, r->t0, 0, 0.0), "fmi2SetupExperiment");
        check(a->enter_init2(r->instance), "fmi2EnterInitializationMode");
        check(a->exit_init2(r->instance), "fmi2ExitInitializationMode");
        if (me) {
            fmi2EventInfo info = {1, 0, 0, 0, 0, 0.0};
            while (info.newDiscreteStatesNeeded && !info.terminateSimulation)
                check(a->new_discrete2(r->instance, &info), "fmi2NewDiscreteStates");
            check(a->enter_ct2(r->instance), "fmi2EnterContinuousTimeMode");
        }
    } else {
        r->instance = me ? a->instantiate_me3("bench", token, resources, false, false, NULL, logger3)
                         : a->instantiate_cs3("bench", token, resources, false, false, false,
                                              false, NULL, 0, NULL, logger3, NULL);
        if (!r->instance) die("fmi3Instantiate* returned NULL");
        check(a->enter_init3(r->instance, false, 0.0, r->t0, false, 0.0),
              "fmi3EnterInitializationMode");
        check(a->exit_init3(r->instance), "fmi3ExitInitializationMode");
        if (me) {
            bool again = true, end = false, nominals, values, next_defined;
            double next;
            while (again && !end)
                check(a->update_discrete3(r->instance, &again, &end, &nominals, &values,
                                          &next_defined, &next),
                      "fmi3UpdateDiscreteStates");
            check(a->enter_ct3(r->instance), "fmi3EnterContinuousTimeMode");
        }
    }
}

/* The states and derivatives a Model Exchange run starts from. */
static void read_states(Run *r, void *lib) {
    if (version == 2) {
        fmi2Status (*get_x)(fmi2Component, double *, size_t);
        *(void **)(&get_x) = symbol(lib, "fmi2GetContinuousStates");
        check(get_x(r->instance, r->x, r->nx), "fmi2GetContinuousStates");
        check(r->api.get_derivatives2(r->instance, r->dx, r->nx), "fmi2GetDerivatives");
    } else {
        fmi3Status (*get_x)(fmi3Instance, double *, size_t);
        *(void **)(&get_x) = symbol(lib, "fmi3GetContinuousStates");
        check(get_x(r->instance, r->x, r->nx), "fmi3GetContinuousStates");
        check(r->api.get_derivatives3(r->instance, r->dx, r->nx),
              "fmi3GetContinuousStateDerivatives");
    }
}

static void tear_down(Run *r) {
    if (version == 2) {
        check(r->api.terminate2(r->instance), "fmi2Terminate");
        r->api.free2(r->instance);
    } else {
        check(r->api.terminate3(r->instance), "fmi3Terminate");
        r->api.free3(r->instance);
    }
}

/* The warm-up and the measured loop (a call of its own, below the stack padding of main). */
__attribute__((noinline)) static void measure(Run *r, Sequence seq, long warm, long k) {
    check(warm_up(r, seq, warm), "a warm-up step");
    check(bench_loop(r, seq, k), "a measured step");
}

/* The references of `text` into `vr` (their number returned), and the number of values they
 * hold into `values` (VR*N: an FMI 3.0 array of N elements). */
static size_t parse_vrs(const char *text, fmi3ValueReference *vr, size_t *values) {
    size_t n = 0;
    *values = 0;
    if (strcmp(text, "-") == 0) return 0;
    for (const char *p = text; *p;) {
        char *end;
        unsigned long v = strtoul(p, &end, 10), count = 1;
        if (end == p || n == MAX_VALUES) die("bad value reference list");
        if (*end == '*') {
            const char *c = end + 1;
            count = strtoul(c, &end, 10);
            if (end == c || count == 0 || version != 3) die("bad value reference list");
        }
        if (count > MAX_VALUES - *values) die("too many values");
        vr[n++] = (fmi3ValueReference)v;
        *values += count;
        p = *end == ',' ? end + 1 : end;
        if (*end && *end != ',') die("bad value reference list");
    }
    return n;
}

static long parse_count(const char *text, const char *what) {
    char *end;
    long v = strtol(text, &end, 10);
    if (*end || v < 0) die(what);
    return v;
}

int main(int argc, char **argv) {
    if (argc != 14)
        die("usage: harness FMI SEQUENCE BINARY RESOURCES TOKEN H WARM K NX NZ DU IN_VRS "
            "OUT_VRS");
    version = (int)parse_count(argv[1], "FMI must be 2 or 3");
    if (version != 2 && version != 3) die("FMI must be 2 or 3");
    int seq = -1;
    for (int i = 0; i < (int)(sizeof SEQUENCES / sizeof *SEQUENCES); i++)
        if (strcmp(argv[2], SEQUENCES[i]) == 0) seq = i;
    if (seq < 0) die("unknown sequence");
    static Run r; /* zeroed: inputs start at 0 */
    r.h = strtod(argv[6], NULL);
    long warm = parse_count(argv[7], "bad WARM"), k = parse_count(argv[8], "bad K");
    r.nx = (size_t)parse_count(argv[9], "bad NX");
    r.nz = (size_t)parse_count(argv[10], "bad NZ");
    r.du = strtod(argv[11], NULL);
    r.n_in = parse_vrs(argv[12], r.in_vr, &r.n_in_values);
    r.n_out = parse_vrs(argv[13], r.out_vr, &r.n_out_values);
    if (r.nx > MAX_VALUES || r.nz > MAX_VALUES) die("too many states or event indicators");
    const bool me = seq == ME_EULER || seq == ME_FIRST3;

    void *lib = NULL;
    if (strcmp(argv[3], "-") == 0) {
        stub_api(&r.api);
    } else {
        lib = dlopen(argv[3], RTLD_NOW | RTLD_LOCAL);
        if (!lib) die(dlerror());
        bind(&r.api, lib, me);
        set_up(&r, me, argv[4], argv[5]);
        if (me) read_states(&r, lib);
    }

    /* Some paths of memset and memcpy depend on the alignment of their buffers, those on the
     * stack too: the loops run on a stack pointer at a fixed offset in its page, so that the
     * counts depend neither on the size of the environment nor on address randomisation. */
    const uintptr_t frame = (uintptr_t)__builtin_frame_address(0);
    volatile char *pad = alloca((frame & 4095) + 256);
    pad[0] = 0;
    measure(&r, (Sequence)seq, warm, k);
    if (r.flags) die("a step asked for an event, the end of the run or returned early");

    if (lib) {
        if (!me) {
            int st = version == 2 ? r.api.get_real2(r.instance, r.out_vr, r.n_out, r.out)
                                  : r.api.get_float64_3(r.instance, r.out_vr, r.n_out, r.out,
                                                        r.n_out_values);
            check(st, "the final read");
        }
        tear_down(&r);
    }
    const double *values = me ? r.x : r.out;
    size_t n = me ? r.nx : r.n_out_values;
    printf("values:");
    for (size_t i = 0; i < n; i++) printf(" %.17g", values[i]);
    printf("\n");
    return 0;
}
