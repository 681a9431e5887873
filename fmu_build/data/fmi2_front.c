/*
 * The FMU's own binary on Linux: every FMI 2.0 co-simulation function, forwarded to
 * pythonfmu's C wrapper (binaries/linux64/<id>_pythonfmu.so, loaded from beside this
 * file), with three defects of that wrapper (pythonfmu 0.7) kept from the host:
 *
 * 1. Exit.  The wrapper keeps a global std::shared_ptr<PyState> and also clears it
 *    from an __attribute__((destructor)) function.  Its library is never unloaded
 *    (GNU_UNIQUE symbols), so both run inside exit(): the static destructor frees the
 *    control block first, then the destructor function decrements a count inside the
 *    freed block, which corrupts malloc's free lists (an abort later in exit, often in
 *    another library's handler).  This file registers, once, an exit handler that
 *    clears the pointer through the wrapper's exported finalizePythonInterpreter().
 *    Exit handlers run in the reverse order of registration and ours is registered
 *    after the wrapper was loaded, so it runs first; the static destructor and the
 *    destructor function then find an empty pointer and do nothing.  In a C host,
 *    where the wrapper created the interpreter, clearing the pointer is what finalizes
 *    it (on the wrapper's own thread), as the wrapper intends.
 *
 * 2. Status.  The wrapper answers fmi2OK to every setter, state and mode call whose
 *    Python method returned, and fmi2Fatal to one that raised.  The slaves of this
 *    project never raise; they log a refusal with status fmi2Error.  The wrapper hands
 *    those messages to the logger callback before it returns, so this file gives it a
 *    logger of its own, notes the worst status logged during each call and returns
 *    fmi2Error when that was an error.  Strings that are not UTF-8 (which the wrapper
 *    turns into fmi2Fatal) and serialized states that are not a JSON object's text
 *    are refused here, before the wrapper sees them.
 *
 * 3. Fatal.  After fmi2Fatal the wrapper has released its Python objects but keeps
 *    the pointers; fmi2FreeInstance would release them again.  An instance that saw
 *    fmi2Fatal is therefore never handed back to the wrapper: later calls return
 *    fmi2Error, and fmi2FreeInstance frees only this file's part of it.
 *
 * Messages: the wrapper always logs to this file (so that it sees every refusal); they
 * reach the host when the host turned logging on (fmi2Instantiate's loggingOn,
 * fmi2SetDebugLogging and its categories), as with pythonfmu alone. Not more: FMPy's
 * simulate_fmu with a logger of its own leaves FMPy's process-wide logger proxy
 * pointing at that logger after the run, when it is freed, so an FMU that logged with
 * logging off would crash the next run of the process. Only a failed fmi2Instantiate
 * (the wrapper cannot be loaded) is reported whatever the setting.
 *
 * Built by `cvt-fmu build` (fmu_build/front.py) with the machine's C compiler.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <pthread.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define EXPORT __attribute__((visibility("default")))

/* ---- FMI 2.0 types (fmi2TypesPlatform.h, fmi2FunctionTypes.h of the standard) ---- */
typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;
#define fmi2True 1
#define fmi2False 0

typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum {
    fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated
} fmi2StatusKind;

typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status,
                                   fmi2String, fmi2String, ...);
typedef void *(*fmi2CallbackAllocateMemory)(size_t, size_t);
typedef void (*fmi2CallbackFreeMemory)(void *);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);

typedef struct {
    fmi2CallbackLogger logger;
    fmi2CallbackAllocateMemory allocateMemory;
    fmi2CallbackFreeMemory freeMemory;
    fmi2StepFinished stepFinished;
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

/* ---- the wrapper's functions ---- */
#define WRAPPED(X)                                                                      \
    X(fmi2Component, Instantiate, (fmi2String, fmi2Type, fmi2String, fmi2String,        \
                                   const fmi2CallbackFunctions *, fmi2Boolean,          \
                                   fmi2Boolean))                                        \
    X(void, FreeInstance, (fmi2Component))                                              \
    X(fmi2Status, SetupExperiment, (fmi2Component, fmi2Boolean, fmi2Real, fmi2Real,     \
                                    fmi2Boolean, fmi2Real))                             \
    X(fmi2Status, EnterInitializationMode, (fmi2Component))                             \
    X(fmi2Status, ExitInitializationMode, (fmi2Component))                              \
    X(fmi2Status, Terminate, (fmi2Component))                                           \
    X(fmi2Status, Reset, (fmi2Component))                                               \
    X(fmi2Status, GetReal, (fmi2Component, const fmi2ValueReference *, size_t,          \
                            fmi2Real *))                                                \
    X(fmi2Status, GetInteger, (fmi2Component, const fmi2ValueReference *, size_t,       \
                               fmi2Integer *))                                          \
    X(fmi2Status, GetBoolean, (fmi2Component, const fmi2ValueReference *, size_t,       \
                               fmi2Boolean *))                                          \
    X(fmi2Status, GetString, (fmi2Component, const fmi2ValueReference *, size_t,        \
                              fmi2String *))                                            \
    X(fmi2Status, SetReal, (fmi2Component, const fmi2ValueReference *, size_t,          \
                            const fmi2Real *))                                          \
    X(fmi2Status, SetInteger, (fmi2Component, const fmi2ValueReference *, size_t,       \
                               const fmi2Integer *))                                    \
    X(fmi2Status, SetBoolean, (fmi2Component, const fmi2ValueReference *, size_t,       \
                               const fmi2Boolean *))                                    \
    X(fmi2Status, SetString, (fmi2Component, const fmi2ValueReference *, size_t,        \
                              const fmi2String *))                                      \
    X(fmi2Status, GetFMUstate, (fmi2Component, fmi2FMUstate *))                         \
    X(fmi2Status, SetFMUstate, (fmi2Component, fmi2FMUstate))                           \
    X(fmi2Status, FreeFMUstate, (fmi2Component, fmi2FMUstate *))                        \
    X(fmi2Status, SerializedFMUstateSize, (fmi2Component, fmi2FMUstate, size_t *))      \
    X(fmi2Status, SerializeFMUstate, (fmi2Component, fmi2FMUstate, fmi2Byte *, size_t)) \
    X(fmi2Status, DeSerializeFMUstate, (fmi2Component, const fmi2Byte *, size_t,        \
                                        fmi2FMUstate *))                                \
    X(fmi2Status, GetDirectionalDerivative, (fmi2Component, const fmi2ValueReference *, \
                                             size_t, const fmi2ValueReference *,        \
                                             size_t, const fmi2Real *, fmi2Real *))     \
    X(fmi2Status, SetRealInputDerivatives, (fmi2Component, const fmi2ValueReference *,  \
                                            size_t, const fmi2Integer *,                \
                                            const fmi2Real *))                          \
    X(fmi2Status, GetRealOutputDerivatives, (fmi2Component,                             \
                                             const fmi2ValueReference *, size_t,        \
                                             const fmi2Integer *, fmi2Real *))          \
    X(fmi2Status, DoStep, (fmi2Component, fmi2Real, fmi2Real, fmi2Boolean))             \
    X(fmi2Status, CancelStep, (fmi2Component))                                          \
    X(fmi2Status, GetStatus, (fmi2Component, const fmi2StatusKind, fmi2Status *))       \
    X(fmi2Status, GetRealStatus, (fmi2Component, const fmi2StatusKind, fmi2Real *))     \
    X(fmi2Status, GetIntegerStatus, (fmi2Component, const fmi2StatusKind,               \
                                     fmi2Integer *))                                    \
    X(fmi2Status, GetBooleanStatus, (fmi2Component, const fmi2StatusKind,               \
                                     fmi2Boolean *))                                    \
    X(fmi2Status, GetStringStatus, (fmi2Component, const fmi2StatusKind, fmi2String *))

#define DECLARE(ret, name, args) ret(*name) args;
static struct {
    WRAPPED(DECLARE)
    void (*finalize)(void);
} wrapper;
#undef DECLARE

static void *wrapper_handle;
static char load_error[4400];
static pthread_once_t load_once = PTHREAD_ONCE_INIT;

/* The exit handler of defect 1. */
static void clear_python_state_at_exit(void) {
    if (wrapper.finalize != NULL) wrapper.finalize();
}

static void load_wrapper(void) {
    Dl_info self;
    if (dladdr((void *)&load_wrapper, &self) == 0 || self.dli_fname == NULL) {
        snprintf(load_error, sizeof load_error, "cannot find the path of this FMU binary");
        return;
    }
    char path[4096];
    size_t n = strlen(self.dli_fname);
    const char *dot = strrchr(self.dli_fname, '.');
    size_t stem = (dot != NULL && strchr(dot, '/') == NULL) ? (size_t)(dot - self.dli_fname) : n;
    if (stem + sizeof "_pythonfmu.so" > sizeof path) {
        snprintf(load_error, sizeof load_error, "path of this FMU binary is too long");
        return;
    }
    memcpy(path, self.dli_fname, stem);
    memcpy(path + stem, "_pythonfmu.so", sizeof "_pythonfmu.so");
    wrapper_handle = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (wrapper_handle == NULL) {
        snprintf(load_error, sizeof load_error, "cannot load pythonfmu's wrapper: %s",
                 dlerror());
        return;
    }
#define RESOLVE(ret, name, args)                                                     \
    *(void **)&wrapper.name = dlsym(wrapper_handle, "fmi2" #name);                  \
    if (wrapper.name == NULL) {                                                      \
        snprintf(load_error, sizeof load_error, "%s lacks fmi2" #name, path);       \
        return;                                                                      \
    }
    WRAPPED(RESOLVE)
#undef RESOLVE
    *(void **)&wrapper.finalize = dlsym(wrapper_handle, "finalizePythonInterpreter");
    if (wrapper.finalize != NULL && atexit(clear_python_state_at_exit) != 0) {
        snprintf(load_error, sizeof load_error, "cannot register the exit handler");
        return;
    }
}

/* ---- one instance ---- */
typedef struct {
    fmi2CallbackFunctions to_wrapper; /* what the wrapper calls: our logger */
    fmi2CallbackFunctions host;       /* the host's callbacks, copied */
    fmi2Component inner;
    char *name;
    fmi2Status worst; /* worst status logged during the current call */
    int fatal;        /* the wrapper answered fmi2Fatal once: never call it again */
    int logging_on;
    size_t n_categories;
    char **categories;
} Instance;

static int category_enabled(const Instance *self, fmi2String category) {
    if (!self->logging_on) return 0;
    if (self->n_categories == 0) return 1;
    for (size_t i = 0; i < self->n_categories; i++)
        if (category != NULL && strcmp(self->categories[i], category) == 0) return 1;
    return 0;
}

/* The wrapper passes each message as it is (no format arguments); so do we. */
static void relay(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                  fmi2String category, fmi2String message, ...) {
    Instance *self = (Instance *)env;
    if (status > self->worst && status != fmi2Pending) self->worst = status;
    if (self->host.logger != NULL && category_enabled(self, category))
        self->host.logger(self->host.componentEnvironment, name, status, category, message);
}

static void say(Instance *self, fmi2Status status, const char *format, ...) {
    const char *category = status >= fmi2Error ? "logStatusError" : "logStatusWarning";
    if (!category_enabled(self, category) && self->inner != NULL) return;
    char text[4600];
    va_list args;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    if (self->host.logger != NULL)
        self->host.logger(self->host.componentEnvironment, self->name, status, category, text);
}

static fmi2Status finish(Instance *self, fmi2Status status) {
    if (status == fmi2Fatal) {
        self->fatal = 1;
        return fmi2Fatal;
    }
    if (self->worst >= fmi2Error && status < fmi2Discard) return fmi2Error;
    return status;
}

#define BEGIN(c)                                                                       \
    Instance *self = (Instance *)(c);                                                  \
    if (self == NULL) return fmi2Error;                                                \
    if (self->fatal) {                                                                 \
        say(self, fmi2Error, "%s: refused after an earlier fmi2Fatal", __func__);      \
        return fmi2Error;                                                              \
    }                                                                                  \
    self->worst = fmi2OK;

/* RFC 3629 UTF-8, without overlong forms and surrogates. */
static int is_utf8(const unsigned char *s, size_t n) {
    size_t i = 0;
    while (i < n) {
        unsigned char c = s[i];
        size_t len;
        unsigned int cp;
        if (c < 0x80) { i++; continue; }
        if ((c & 0xE0) == 0xC0) { len = 2; cp = c & 0x1F; }
        else if ((c & 0xF0) == 0xE0) { len = 3; cp = c & 0x0F; }
        else if ((c & 0xF8) == 0xF0) { len = 4; cp = c & 0x07; }
        else return 0;
        if (i + len > n) return 0;
        for (size_t k = 1; k < len; k++) {
            if ((s[i + k] & 0xC0) != 0x80) return 0;
            cp = (cp << 6) | (s[i + k] & 0x3F);
        }
        if ((len == 2 && cp < 0x80) || (len == 3 && cp < 0x800) || (len == 4 && cp < 0x10000)
            || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF))
            return 0;
        i += len;
    }
    return 1;
}

/* ---- the FMI functions ---- */

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType,
                                     fmi2String fmuGUID, fmi2String fmuResourceLocation,
                                     const fmi2CallbackFunctions *functions,
                                     fmi2Boolean visible, fmi2Boolean loggingOn) {
    pthread_once(&load_once, load_wrapper);
    if (functions == NULL || instanceName == NULL || fmuResourceLocation == NULL) return NULL;
    Instance *self = calloc(1, sizeof *self);
    if (self == NULL) return NULL;
    self->host = *functions;
    self->name = strdup(instanceName);
    self->logging_on = loggingOn == fmi2True;
    if (load_error[0] != '\0' || self->name == NULL) {
        if (self->name != NULL) say(self, fmi2Fatal, "fmi2Instantiate: %s", load_error);
        free(self->name);
        free(self);
        return NULL;
    }
    self->to_wrapper = *functions;
    self->to_wrapper.logger = relay;
    self->to_wrapper.componentEnvironment = self;
    self->inner = wrapper.Instantiate(instanceName, fmuType, fmuGUID, fmuResourceLocation,
                                      &self->to_wrapper, visible, fmi2True);
    if (self->inner == NULL) {
        free(self->name);
        free(self);
        return NULL;
    }
    return self;
}

static void free_categories(Instance *self) {
    for (size_t i = 0; i < self->n_categories; i++) free(self->categories[i]);
    free(self->categories);
    self->categories = NULL;
    self->n_categories = 0;
}

EXPORT void fmi2FreeInstance(fmi2Component c) {
    Instance *self = (Instance *)c;
    if (self == NULL) return;
    if (!self->fatal) wrapper.FreeInstance(self->inner); /* defect 3: never after Fatal */
    free_categories(self);
    free(self->name);
    free(self);
}

EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn,
                                      size_t nCategories, const fmi2String categories[]) {
    Instance *self = (Instance *)c;
    if (self == NULL) return fmi2Error;
    free_categories(self);
    self->logging_on = loggingOn == fmi2True;
    if (nCategories > 0 && categories == NULL) return fmi2Error;
    if (nCategories > 0) {
        self->categories = calloc(nCategories, sizeof(char *));
        if (self->categories == NULL) return fmi2Error;
        for (size_t i = 0; i < nCategories; i++) {
            self->categories[i] = strdup(categories[i] != NULL ? categories[i] : "");
            if (self->categories[i] == NULL) return fmi2Error;
            self->n_categories = i + 1;
        }
    }
    return fmi2OK;
}

#define FORWARD(name, params, args)                                                    \
    EXPORT fmi2Status fmi2##name params {                                              \
        BEGIN(c)                                                                       \
        return finish(self, wrapper.name args);                                        \
    }

FORWARD(SetupExperiment,
        (fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
         fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime),
        (self->inner, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime))
FORWARD(EnterInitializationMode, (fmi2Component c), (self->inner))
FORWARD(ExitInitializationMode, (fmi2Component c), (self->inner))
FORWARD(Terminate, (fmi2Component c), (self->inner))
FORWARD(Reset, (fmi2Component c), (self->inner))
FORWARD(GetReal, (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real v[]),
        (self->inner, vr, nvr, v))
FORWARD(GetInteger,
        (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer v[]),
        (self->inner, vr, nvr, v))
FORWARD(GetBoolean,
        (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean v[]),
        (self->inner, vr, nvr, v))
FORWARD(GetString,
        (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String v[]),
        (self->inner, vr, nvr, v))
FORWARD(SetReal,
        (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real v[]),
        (self->inner, vr, nvr, v))
FORWARD(SetInteger,
        (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer v[]),
        (self->inner, vr, nvr, v))
FORWARD(SetBoolean,
        (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean v[]),
        (self->inner, vr, nvr, v))
FORWARD(GetFMUstate, (fmi2Component c, fmi2FMUstate *state), (self->inner, state))
FORWARD(SetFMUstate, (fmi2Component c, fmi2FMUstate state), (self->inner, state))
FORWARD(FreeFMUstate, (fmi2Component c, fmi2FMUstate *state), (self->inner, state))
FORWARD(SerializedFMUstateSize, (fmi2Component c, fmi2FMUstate state, size_t *size),
        (self->inner, state, size))
FORWARD(SerializeFMUstate, (fmi2Component c, fmi2FMUstate state, fmi2Byte b[], size_t size),
        (self->inner, state, b, size))
FORWARD(GetDirectionalDerivative,
        (fmi2Component c, const fmi2ValueReference vUnknown[], size_t nUnknown,
         const fmi2ValueReference vKnown[], size_t nKnown, const fmi2Real dvKnown[],
         fmi2Real dvUnknown[]),
        (self->inner, vUnknown, nUnknown, vKnown, nKnown, dvKnown, dvUnknown))
FORWARD(SetRealInputDerivatives,
        (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer order[],
         const fmi2Real value[]),
        (self->inner, vr, nvr, order, value))
FORWARD(GetRealOutputDerivatives,
        (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer order[],
         fmi2Real value[]),
        (self->inner, vr, nvr, order, value))
FORWARD(DoStep,
        (fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
         fmi2Boolean noSetFMUStatePriorToCurrentPoint),
        (self->inner, currentCommunicationPoint, communicationStepSize,
         noSetFMUStatePriorToCurrentPoint))
FORWARD(CancelStep, (fmi2Component c), (self->inner))
FORWARD(GetStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Status *value),
        (self->inner, s, value))
FORWARD(GetRealStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Real *value),
        (self->inner, s, value))
FORWARD(GetIntegerStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Integer *value),
        (self->inner, s, value))
FORWARD(GetBooleanStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value),
        (self->inner, s, value))
FORWARD(GetStringStatus, (fmi2Component c, const fmi2StatusKind s, fmi2String *value),
        (self->inner, s, value))

EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                const fmi2String value[]) {
    BEGIN(c)
    if (nvr > 0 && (vr == NULL || value == NULL)) {
        say(self, fmi2Error, "fmi2SetString: no value references or values given");
        return fmi2Error;
    }
    for (size_t i = 0; i < nvr; i++) {
        if (value[i] == NULL || !is_utf8((const unsigned char *)value[i], strlen(value[i]))) {
            say(self, fmi2Error,
                "fmi2SetString: the value for value reference %u is %s; accepted: UTF-8 text "
                "(nothing was set)", vr[i], value[i] == NULL ? "NULL" : "not UTF-8");
            return fmi2Error;
        }
    }
    return finish(self, wrapper.SetString(self->inner, vr, nvr, value));
}

EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                          size_t size, fmi2FMUstate *state) {
    BEGIN(c)
    int ok = serializedState != NULL && state != NULL && size >= 2;
    size_t first = 0, last = size;
    if (ok) {
        while (first < size && (serializedState[first] == ' ' || serializedState[first] == '\t'
                                || serializedState[first] == '\r' || serializedState[first] == '\n'))
            first++;
        while (last > first && (serializedState[last - 1] == ' ' || serializedState[last - 1] == '\t'
                                || serializedState[last - 1] == '\r' || serializedState[last - 1] == '\n'))
            last--;
        ok = last - first >= 2 && serializedState[first] == '{' && serializedState[last - 1] == '}'
             && memchr(serializedState, '\0', size) == NULL
             && is_utf8((const unsigned char *)serializedState, size);
    }
    if (!ok) {
        say(self, fmi2Error,
            "fmi2DeSerializeFMUstate: %zu bytes that are not a serialized state of this FMU "
            "(UTF-8 JSON object text); the instance is unchanged", size);
        return fmi2Error;
    }
    return finish(self, wrapper.DeSerializeFMUstate(self->inner, serializedState, size, state));
}
