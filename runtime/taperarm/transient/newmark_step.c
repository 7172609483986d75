/* Newmark step loop in link axes with a bordered LDL^T factorisation (see taperarm/newmark_fast.py).
 *
 * From the state (u_init, v_init, a_init) at step 0, per step i = 1 .. nt-1 (all vectors in the permuted link-axes order, elbow (u, v) last):
 *   u~ = u + dt v + (1/2 - alpha) dt^2 a,   v~ = v + (1 - delta) dt a      (Newmark predictors)
 *   rotate the (u, v) pairs of link 1 / link 2 by the joint increments d2[i], d3[i]
 *   r  = f[i] (gathered through perm) - K(phi) (u~ + rb v~) - ra M(phi) v~        (K = constant CSR + link 2's first element)
 *   S(phi) a = r, S = [A B(phi); B^T D_e(phi)], A = L D L^T constant, L^-1 B = Y0 + Y1 R(phi)
 *   u = u~ + alpha dt^2 a,  v = v~ + delta dt a   (then the next step's u~, v~)
 * After step jump_at[k] the acceleration jumps by jump_da[k] (a switching instant of the motion).
 * The final state is left in work[0 .. 3n) as (u, v, a), rounded to double.
 * R(phi) = [[c, s], [-s, c]] (thesis Eq. 2.12) with phi the relative angle of link 2 at step i.
 */
#include <stddef.h>
#include <stdlib.h>

/* The state (u, v, a and the predictors) and the elastic forces r = f - K x are carried in REAL (long double:
 * 80-bit extended precision on x86-64): the residual of a move is what is left after large responses cancel,
 * K x is a small difference of large terms, and in double precision the round-off of thousands of steps
 * reaches 1e-9 of the residual.  The solve S a = r works in double on r once the cancellation is done (its
 * error is relative to r, hence to the acceleration); the matrices and the inputs are double. */
typedef long double REAL;

typedef struct {
    const long *Kp, *Ki; const double *Kx;
    const long *Mp, *Mi; const double *Mx;
    const long *Lp, *Li; const double *Lx; const double *D;
    const long *edofs; const double *ke, *me, *se, *De0;
    const long *support; const double *Y0, *Y1;
    const long *pairs1, *pairs2, *perm;
    const double *F, *cphi, *sphi, *d2, *d3, *a_init, *u_init, *v_init;
    const long *rec;
    double *U, *V, *A, *work;
    const long *jump_at; const double *jump_da;
    long n, nsupport, npairs1, npairs2, nload, nt, nrec, has_mass, njump;
    double alpha, delta, dt, ra, rb;
} Args;

static void rotate_pairs(REAL *x, const long *pairs, long m, double c, double s) {
    for (long k = 0; k < m; ++k) {
        long iu = pairs[2 * k], iv = pairs[2 * k + 1];
        REAL xu = x[iu], xv = x[iv];
        x[iu] = c * xu + s * xv;
        x[iv] = -s * xu + c * xv;
    }
}

static void csr_sub(REAL *r, const long *p, const long *ix, const double *x, const REAL *vec,
                    double scale, long n) {
    for (long i = 0; i < n; ++i) {
        REAL acc = 0.0;
        for (long q = p[i]; q < p[i + 1]; ++q) acc += x[q] * vec[ix[q]];
        r[i] -= scale * acc;
    }
}

/* r -= G^T k G vec for link 2's first element, G = blockdiag(R(phi), I4) on its six DOFs */
static void element_sub(REAL *r, const long *ed, const double *k, const REAL *vec, double c, double s,
                        double scale) {
    REAL xe[6], ye[6];
    xe[0] = c * vec[ed[0]] + s * vec[ed[1]];
    xe[1] = -s * vec[ed[0]] + c * vec[ed[1]];
    for (int j = 2; j < 6; ++j) xe[j] = vec[ed[j]];
    for (int i = 0; i < 6; ++i) {
        REAL acc = 0.0;
        for (int j = 0; j < 6; ++j) acc += k[6 * i + j] * xe[j];
        ye[i] = scale * acc;
    }
    r[ed[0]] -= c * ye[0] - s * ye[1];
    r[ed[1]] -= s * ye[0] + c * ye[1];
    for (int j = 2; j < 6; ++j) r[ed[j]] -= ye[j];
}

/* The loop fuses passes without changing a single operation or its order (the numbers are bit-identical
 * to the plain sequence above): the division by D is done as each forward row is final (w = z / D, kept
 * beside z), and the corrector u = u~ + alpha dt^2 a, v = v~ + delta dt a and the next step's predictors are
 * done as each backward row is final. */
static void correct_and_predict(REAL *u, REAL *v, REAL *a, REAL *ut, REAL *vt, long j, REAL x,
                                REAL dt, REAL c1, REAL c2, REAL c3, REAL c4) {
    a[j] = x;
    u[j] = ut[j] + c3 * x;
    v[j] = vt[j] + c4 * x;
    ut[j] = u[j] + dt * v[j] + c1 * a[j];
    vt[j] = v[j] + c2 * a[j];
}

int newmark_link_axes(Args *p) {
    const long n = p->n, nA = n - 2, ns = p->nsupport;
    REAL *buf = malloc(7 * (size_t)n * sizeof(REAL));
    if (buf == NULL) return 2;
    REAL *u = buf, *v = u + n, *a = v + n, *ut = a + n, *vt = ut + n, *xk = vt + n, *r = xk + n;
    double *rs = p->work + 3 * n, *w = rs + n;  /* the solve, in double */
    const REAL dt = p->dt, al = p->alpha, de = p->delta;
    const REAL c1 = (0.5L - al) * dt * dt, c2 = (1.0L - de) * dt, c3 = al * dt * dt, c4 = de * dt;
    double Y[2 * 64];
    long jn = 0;
    if (ns > 64) { free(buf); return 1; }
    for (long j = 0; j < n; ++j) {
        u[j] = p->u_init[j]; v[j] = p->v_init[j]; a[j] = p->a_init[j];
        ut[j] = u[j] + dt * v[j] + c1 * a[j];
        vt[j] = v[j] + c2 * a[j];
    }
    for (long j = 0; j < p->nrec; ++j) { p->U[j] = u[p->rec[j]]; p->V[j] = v[p->rec[j]]; p->A[j] = a[p->rec[j]]; }
    for (long i = 1; i < p->nt; ++i) {
        const double cp = p->cphi[i], sp = p->sphi[i];
        {
            double c = p->d2[2 * i], s = p->d2[2 * i + 1];
            if (s != 0.0 || c != 1.0) { rotate_pairs(ut, p->pairs1, p->npairs1, c, s); rotate_pairs(vt, p->pairs1, p->npairs1, c, s); }
            c = p->d3[2 * i]; s = p->d3[2 * i + 1];
            if (s != 0.0 || c != 1.0) { rotate_pairs(ut, p->pairs2, p->npairs2, c, s); rotate_pairs(vt, p->pairs2, p->npairs2, c, s); }
        }
        if (i < p->nload) {
            const double *Fi = p->F + i * n;  /* F in global DOF order */
            for (long j = 0; j < n; ++j) { xk[j] = ut[j] + p->rb * vt[j]; r[j] = Fi[p->perm[j]]; }
        } else {
            for (long j = 0; j < n; ++j) { xk[j] = ut[j] + p->rb * vt[j]; r[j] = 0.0; }
        }
        csr_sub(r, p->Kp, p->Ki, p->Kx, xk, 1.0, n);
        element_sub(r, p->edofs, p->ke, xk, cp, sp, 1.0);
        if (p->has_mass) {
            csr_sub(r, p->Mp, p->Mi, p->Mx, vt, p->ra, n);
            element_sub(r, p->edofs, p->me, vt, cp, sp, p->ra);
        }
        for (long j = 0; j < n; ++j) rs[j] = (double)r[j];
        /* border: Y = Y0 + Y1 R, Schur complement Sb = De0 + R^T se_ee R - Y^T D^-1 Y */
        double s00, s01, s11;
        {
            const double *se = p->se;
            double e00 = se[0], e01 = se[1], e10 = se[6], e11 = se[7];
            /* R^T E R with R = [[c, s], [-s, c]] */
            double t00 = cp * e00 - sp * e10, t01 = cp * e01 - sp * e11;
            double t10 = sp * e00 + cp * e10, t11 = sp * e01 + cp * e11;
            s00 = p->De0[0] + t00 * cp - t01 * sp;
            s01 = p->De0[1] + t00 * sp + t01 * cp;
            s11 = p->De0[3] + t10 * sp + t11 * cp;
        }
        for (long k = 0; k < ns; ++k) {
            double y0 = p->Y1[2 * k], y1 = p->Y1[2 * k + 1];
            double q0 = p->Y0[2 * k] + y0 * cp - y1 * sp;
            double q1 = p->Y0[2 * k + 1] + y0 * sp + y1 * cp;
            double dinv = 1.0 / p->D[p->support[k]];
            Y[2 * k] = q0; Y[2 * k + 1] = q1;
            s00 -= q0 * q0 * dinv; s01 -= q0 * q1 * dinv; s11 -= q1 * q1 * dinv;
        }
        /* forward: z = L^-1 r_A (in place in rs), w = D^-1 z */
        for (long row = 0; row < nA; ++row) {
            double acc = rs[row];
            for (long q = p->Lp[row]; q < p->Lp[row + 1]; ++q) acc -= p->Lx[q] * rs[p->Li[q]];
            rs[row] = acc;
            w[row] = acc / p->D[row];
        }
        double zb0 = rs[nA], zb1 = rs[nA + 1];
        for (long k = 0; k < ns; ++k) {
            double wk = w[p->support[k]];
            zb0 -= Y[2 * k] * wk; zb1 -= Y[2 * k + 1] * wk;
        }
        double det = s00 * s11 - s01 * s01;
        double xb0 = (s11 * zb0 - s01 * zb1) / det, xb1 = (s00 * zb1 - s01 * zb0) / det;
        for (long k = 0; k < ns; ++k) {
            long row = p->support[k];
            w[row] -= (Y[2 * k] * xb0 + Y[2 * k + 1] * xb1) / p->D[row];
        }
        /* backward: L^T x = w, using the rows of L; each row is final when reached */
        for (long row = nA - 1; row >= 0; --row) {
            double xr = w[row];
            for (long q = p->Lp[row]; q < p->Lp[row + 1]; ++q) w[p->Li[q]] -= p->Lx[q] * xr;
            correct_and_predict(u, v, a, ut, vt, row, xr, dt, c1, c2, c3, c4);
        }
        correct_and_predict(u, v, a, ut, vt, nA, xb0, dt, c1, c2, c3, c4);
        correct_and_predict(u, v, a, ut, vt, nA + 1, xb1, dt, c1, c2, c3, c4);
        double *Ui = p->U + i * p->nrec, *Vi = p->V + i * p->nrec, *Ai = p->A + i * p->nrec;
        for (long j = 0; j < p->nrec; ++j) { long q = p->rec[j]; Ui[j] = u[q]; Vi[j] = v[q]; Ai[j] = a[q]; }
        /* a switching instant: the acceleration jumps with the load (recorded above: the limit from the left) */
        if (jn < p->njump && p->jump_at[jn] == i) {
            const double *da = p->jump_da + jn * n;
            for (long j = 0; j < n; ++j) { a[j] += da[j]; ut[j] += c1 * da[j]; vt[j] += c2 * da[j]; }
            ++jn;
        }
    }
    for (long j = 0; j < n; ++j) { p->work[j] = u[j]; p->work[n + j] = v[j]; p->work[2 * n + j] = a[j]; }
    free(buf);
    return 0;
}
