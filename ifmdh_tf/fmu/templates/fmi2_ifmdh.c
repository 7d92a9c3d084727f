/* FMI 2.0 Model-Exchange interface of an IFMDH model exported by ifmdh_tf.
 *
 * The model functions (right-hand side, outputs, analytic Jacobian, reduced steady-state
 * residual with its Jacobian) are generated from the symbolic model into ifmdh_model.h;
 * this file only maps them onto the FMI 2.0 calls.  Value references:
 *   [0, NP)            parameters (tunable)
 *   [VR_X, +NX)        continuous states
 *   [VR_DX, +NX)       state derivatives
 *   [VR_U, +NU)        inputs f_s [Hz], T_l [N.m]
 *   [VR_Y, +NY)        outputs (SI)
 * Build:  cc -shared -fPIC -O2 -I. -o MODEL.so fmi2_ifmdh.c -lm
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "ifmdh_runtime.h"
#include "ifmdh_model.h"

#define VR_X (IFMDH_NP)
#define VR_DX (VR_X + IFMDH_NX)
#define VR_U (VR_DX + IFMDH_NX)
#define VR_Y (VR_U + IFMDH_NU)
#define VR_END (VR_Y + IFMDH_NY)
#define NP1 (IFMDH_NP > 0 ? IFMDH_NP : 1)

typedef enum { M_INSTANTIATED, M_INIT, M_EVENT, M_CONT, M_TERMINATED, M_ERROR } Mode;

typedef struct {
    double p[NP1], x[IFMDH_NX], u[IFMDH_NU];
    double time, t0;
    int steady_valid; /* x holds the steady state of the present u, p (initialisation) */
    Mode mode;
} Values;

typedef struct {
    Values v;
    fmi2CallbackFunctions cb;
    char name[256];
    int logging;
} Inst;

static void logmsg(Inst *c, fmi2Status st, const char *cat, const char *fmt, ...)
{
    char buf[1024], esc[2048];
    size_t i, k = 0;
    va_list ap;
    if (c == NULL || c->cb.logger == NULL) return;
    if (st == fmi2OK && !c->logging) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    for (i = 0; buf[i] && k + 2 < sizeof esc; i++) { /* the logger takes a format string */
        if (buf[i] == '%') esc[k++] = '%';
        esc[k++] = buf[i];
    }
    esc[k] = 0;
    c->cb.logger(c->cb.componentEnvironment, c->name, st, cat, esc);
}

static fmi2Status fail(Inst *c, const char *fmt, const char *what)
{
    logmsg(c, fmi2Error, "logStatusError", fmt, what);
    return fmi2Error;
}

static void set_defaults(Values *v)
{
    memset(v, 0, sizeof *v);
    memcpy(v->p, ifmdh_p_default, sizeof(double) * IFMDH_NP);
    memcpy(v->u, ifmdh_u_default, sizeof(double) * IFMDH_NU);
    v->mode = M_INSTANTIATED;
}

/* Newton on the reduced steady-state residual, from z. 0 on success. */
static int newton(double *z, const double *u, const double *p, int *iters)
{
    double res[IFMDH_NZ], jac[IFMDH_NZ * IFMDH_NZ];
    int it, i;
    for (it = 0; it < 60; it++) {
        double worst = 0.0, shrink = 1.0;
        ifmdh_steady(z, u, p, res, jac);
        for (i = 0; i < IFMDH_NZ; i++)
            if (!isfinite(res[i])) return 1;
        if (ifmdh_solve(IFMDH_NZ, jac, res)) return 1;
        for (i = 0; i < IFMDH_NZ; i++) { /* limit each step to half the variable's scale */
            double r = fabs(res[i]) / ifmdh_z_scale[i];
            if (!isfinite(r)) return 1;
            if (r > worst) worst = r;
        }
        if (worst > 0.5) shrink = 0.5 / worst;
        for (i = 0; i < IFMDH_NZ; i++) z[i] -= shrink * res[i];
        *iters = it + 1;
        if (worst < 1e-14) return 0;
    }
    return 1;
}

/* Steady state of (u, p), by continuation from the exported reference point. */
static int steady(Inst *c)
{
    Values *v = &c->v;
    double z[IFMDH_NZ], zt[IFMDH_NZ], uu[IFMDH_NU], pp[NP1];
    double lam = 0.0, h = 1.0;
    int i, iters = 0, total = 0;
    memcpy(z, ifmdh_z_ref, sizeof z);
    while (lam < 1.0) {
        double l1 = lam + h > 1.0 ? 1.0 : lam + h;
        for (i = 0; i < IFMDH_NU; i++) uu[i] = ifmdh_u_default[i] + l1 * (v->u[i] - ifmdh_u_default[i]);
        for (i = 0; i < IFMDH_NP; i++) pp[i] = ifmdh_p_default[i] + l1 * (v->p[i] - ifmdh_p_default[i]);
        memcpy(zt, z, sizeof z);
        if (newton(zt, uu, pp, &iters) == 0) {
            memcpy(z, zt, sizeof z);
            lam = l1;
            total += iters;
            h = h * 2.0 > 1.0 ? 1.0 : h * 2.0;
        } else {
            h *= 0.5;
            if (h < 1.0 / 4096.0) {
                logmsg(c, fmi2Error, "logStatusError",
                       "no steady state of the start inputs f_s = %g Hz, T_l = %g N.m with the "
                       "present parameters: Newton did not converge (continuation from the "
                       "exported operating point stopped at %.4g of the way)",
                       v->u[0], v->u[1], lam);
                return 1;
            }
        }
    }
    ifmdh_steady_states(z, v->u, v->p, v->x);
    for (i = 0; i < IFMDH_NX; i++)
        if (!isfinite(v->x[i])) {
            logmsg(c, fmi2Error, "logStatusError", "steady state is not finite (state %d)", i);
            return 1;
        }
    logmsg(c, fmi2OK, "logAll", "steady state of f_s = %g Hz, T_l = %g N.m: %d Newton steps",
           v->u[0], v->u[1], total);
    v->steady_valid = 1;
    return 0;
}

static int ensure_states(Inst *c)
{
    if ((c->v.mode == M_INSTANTIATED || c->v.mode == M_INIT) && !c->v.steady_valid)
        return steady(c);
    return 0;
}

static double model_time(const Values *v) { return v->time - v->t0; }

/* ---------------------------------------------------------------- common functions */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[])
{
    (void)n; (void)cat;
    ((Inst *)c)->logging = on ? 1 : 0;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String location, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean logging)
{
    Inst *c;
    (void)location; (void)visible;
    if (cb == NULL || cb->allocateMemory == NULL || cb->freeMemory == NULL) return NULL;
    c = (Inst *)cb->allocateMemory(1, sizeof(Inst));
    if (c == NULL) return NULL;
    memcpy((void *)&c->cb, cb, sizeof(fmi2CallbackFunctions));
    snprintf(c->name, sizeof c->name, "%s", name ? name : "ifmdh");
    c->logging = logging ? 1 : 0;
    set_defaults(&c->v);
    if (type != fmi2ModelExchange) {
        logmsg(c, fmi2Error, "logStatusError", "this FMU supports Model Exchange only");
        cb->freeMemory(c);
        return NULL;
    }
    if (guid == NULL || strcmp(guid, IFMDH_GUID) != 0) {
        logmsg(c, fmi2Error, "logStatusError", "GUID mismatch: expected %s", IFMDH_GUID);
        cb->freeMemory(c);
        return NULL;
    }
    return c;
}

void fmi2FreeInstance(fmi2Component c)
{
    Inst *i = (Inst *)c;
    if (i) i->cb.freeMemory(i);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDefined, fmi2Real tol,
                               fmi2Real start, fmi2Boolean stopDefined, fmi2Real stop)
{
    Inst *i = (Inst *)c;
    (void)tolDefined; (void)tol; (void)stopDefined; (void)stop;
    i->v.t0 = start;
    i->v.time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    ((Inst *)c)->v.mode = M_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Inst *i = (Inst *)c;
    if (ensure_states(i)) { i->v.mode = M_ERROR; return fmi2Error; }
    i->v.mode = M_EVENT;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { ((Inst *)c)->v.mode = M_TERMINATED; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { set_defaults(&((Inst *)c)->v); return fmi2OK; }

/* ---------------------------------------------------------------- values */
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[])
{
    Inst *i = (Inst *)c;
    Values *v = &i->v;
    double dx[IFMDH_NX], y[IFMDH_NY];
    int have_dx = 0, have_y = 0;
    size_t k;
    for (k = 0; k < n; k++) {
        fmi2ValueReference r = vr[k];
        if (r < VR_X) { value[k] = v->p[r]; continue; }
        if (r >= VR_U && r < VR_Y) { value[k] = v->u[r - VR_U]; continue; }
        if (r >= VR_END) return fail(i, "fmi2GetReal: unknown value reference%s", "");
        if (ensure_states(i)) return fmi2Error;
        if (r < VR_DX) { value[k] = v->x[r - VR_X]; continue; }
        if (r < VR_U) {
            if (!have_dx) { ifmdh_rhs(model_time(v), v->x, v->u, v->p, dx); have_dx = 1; }
            value[k] = dx[r - VR_DX];
            continue;
        }
        if (!have_y) { ifmdh_outputs(model_time(v), v->x, v->u, v->p, y); have_y = 1; }
        value[k] = y[r - VR_Y];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[])
{
    Inst *i = (Inst *)c;
    size_t k;
    for (k = 0; k < n; k++) {
        fmi2ValueReference r = vr[k];
        if (!isfinite(value[k])) return fail(i, "fmi2SetReal: value is not finite%s", "");
        if (r < VR_X) i->v.p[r] = value[k];
        else if (r >= VR_U && r < VR_Y) i->v.u[r - VR_U] = value[k];
        else return fail(i, "fmi2SetReal: value reference %s is not a parameter or an input", "");
        i->v.steady_valid = 0;
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[])
{ (void)vr; (void)v; return n ? fail((Inst *)c, "fmi2GetInteger: no Integer variables%s", "") : fmi2OK; }
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[])
{ (void)vr; (void)v; return n ? fail((Inst *)c, "fmi2GetBoolean: no Boolean variables%s", "") : fmi2OK; }
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[])
{ (void)vr; (void)v; return n ? fail((Inst *)c, "fmi2GetString: no String variables%s", "") : fmi2OK; }
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[])
{ (void)vr; (void)v; return n ? fail((Inst *)c, "fmi2SetInteger: no Integer variables%s", "") : fmi2OK; }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[])
{ (void)vr; (void)v; return n ? fail((Inst *)c, "fmi2SetBoolean: no Boolean variables%s", "") : fmi2OK; }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[])
{ (void)vr; (void)v; return n ? fail((Inst *)c, "fmi2SetString: no String variables%s", "") : fmi2OK; }

/* ---------------------------------------------------------------- FMU state */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s)
{
    Inst *i = (Inst *)c;
    Values *copy = *s ? (Values *)*s : (Values *)i->cb.allocateMemory(1, sizeof(Values));
    if (copy == NULL) return fail(i, "fmi2GetFMUstate: out of memory%s", "");
    *copy = i->v;
    *s = copy;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s)
{
    if (s == NULL) return fail((Inst *)c, "fmi2SetFMUstate: no state%s", "");
    ((Inst *)c)->v = *(Values *)s;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s)
{
    if (s && *s) { ((Inst *)c)->cb.freeMemory(*s); *s = NULL; }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *size)
{ (void)c; (void)s; *size = sizeof(Values); return fmi2OK; }

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte out[], size_t size)
{
    if (size < sizeof(Values)) return fail((Inst *)c, "fmi2SerializeFMUstate: buffer too small%s", "");
    memcpy(out, s, sizeof(Values));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte in[], size_t size, fmi2FMUstate *s)
{
    Inst *i = (Inst *)c;
    if (size != sizeof(Values)) return fail(i, "fmi2DeSerializeFMUstate: wrong size%s", "");
    if (*s == NULL) *s = i->cb.allocateMemory(1, sizeof(Values));
    if (*s == NULL) return fail(i, "fmi2DeSerializeFMUstate: out of memory%s", "");
    memcpy(*s, in, sizeof(Values));
    return fmi2OK;
}

/* ---------------------------------------------------------------- analytic Jacobian */
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference unk[], size_t nu,
                                        const fmi2ValueReference kn[], size_t nk,
                                        const fmi2Real dk[], fmi2Real du[])
{
    Inst *i = (Inst *)c;
    Values *v = &i->v;
    static const int nx = IFMDH_NX, nin = IFMDH_NU;
    double A[IFMDH_NX * IFMDH_NX], B[IFMDH_NX * IFMDH_NU], C[IFMDH_NY * IFMDH_NX], D[IFMDH_NY * IFMDH_NU];
    size_t a, b;
    for (b = 0; b < nk; b++)
        if (kn[b] < VR_X || kn[b] >= VR_Y || (kn[b] >= VR_DX && kn[b] < VR_U))
            return fail(i, "fmi2GetDirectionalDerivative: knowns must be states or inputs%s", "");
    if (ensure_states(i)) return fmi2Error;
    ifmdh_jacobian(model_time(v), v->x, v->u, v->p, A, B, C, D);
    for (a = 0; a < nu; a++) {
        fmi2ValueReference r = unk[a];
        int row;
        const double *Mx, *Mu;
        double s = 0.0;
        if (r >= VR_DX && r < VR_U) { row = (int)(r - VR_DX); Mx = A; Mu = B; }
        else if (r >= VR_Y && r < VR_END) { row = (int)(r - VR_Y); Mx = C; Mu = D; }
        else return fail(i, "fmi2GetDirectionalDerivative: unknowns must be derivatives or outputs%s", "");
        for (b = 0; b < nk; b++) {
            if (kn[b] < VR_DX) s += Mx[row * nx + (int)(kn[b] - VR_X)] * dk[b];
            else s += Mu[row * nin + (int)(kn[b] - VR_U)] * dk[b];
        }
        du[a] = s;
    }
    return fmi2OK;
}

/* ---------------------------------------------------------------- model exchange */
fmi2Status fmi2EnterEventMode(fmi2Component c) { ((Inst *)c)->v.mode = M_EVENT; return fmi2OK; }

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *e)
{
    (void)c;
    e->newDiscreteStatesNeeded = fmi2False;
    e->terminateSimulation = fmi2False;
    e->nominalsOfContinuousStatesChanged = fmi2False;
    e->valuesOfContinuousStatesChanged = fmi2False;
    e->nextEventTimeDefined = fmi2False;
    e->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { ((Inst *)c)->v.mode = M_CONT; return fmi2OK; }

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSet, fmi2Boolean *enter,
                                       fmi2Boolean *term)
{
    (void)c; (void)noSet;
    *enter = fmi2False;
    *term = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) { ((Inst *)c)->v.time = t; return fmi2OK; }

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t n)
{
    Inst *i = (Inst *)c;
    if (n != IFMDH_NX) return fail(i, "fmi2SetContinuousStates: expected %s states", "all");
    memcpy(i->v.x, x, sizeof(double) * IFMDH_NX);
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t n)
{
    Inst *i = (Inst *)c;
    size_t k;
    if (n != IFMDH_NX) return fail(i, "fmi2GetDerivatives: expected %s derivatives", "all");
    if (ensure_states(i)) return fmi2Error;
    ifmdh_rhs(model_time(&i->v), i->v.x, i->v.u, i->v.p, dx);
    for (k = 0; k < n; k++)
        if (!isfinite(dx[k])) return fail(i, "fmi2GetDerivatives: the model is not finite here%s", "");
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t n)
{ (void)z; return n ? fail((Inst *)c, "fmi2GetEventIndicators: the model has none%s", "") : fmi2OK; }

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t n)
{
    Inst *i = (Inst *)c;
    if (n != IFMDH_NX) return fail(i, "fmi2GetContinuousStates: expected %s states", "all");
    if (ensure_states(i)) return fmi2Error;
    memcpy(x, i->v.x, sizeof(double) * IFMDH_NX);
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t n)
{
    if (n != IFMDH_NX) return fail((Inst *)c, "fmi2GetNominalsOfContinuousStates: expected %s", "all");
    memcpy(x, ifmdh_x_nominal, sizeof(double) * IFMDH_NX);
    return fmi2OK;
}

/* Co-Simulation entry points are not provided (Model Exchange only). */
