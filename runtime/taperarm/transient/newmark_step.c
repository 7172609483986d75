/* Newmark step loop in link axes with a bordered LDL^T factorisation (see taperarm/transient/newmark_fast.py).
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
 *
 * With the geometric stiffening (p->stiff != NULL; transient/stiffening.py) the stiffness of step i is
 * K + K_G(t_i) where stiff->row[i] >= 0 (K_G = sum_k n_k G_k per element, n = stiff->coef[row[i]]), and the
 * step solves (S + alpha dt^2 K_G) a = r - K_G u~ by the fixed-point iteration
 *   a_(k+1) = S^-1 (r - K_G (u~ + alpha dt^2 a_k)),   a_0 = the previous acceleration,
 * with the constant factorisation of S, until max|a_(k+1) - a_k| <= tol max|a_(k+1)| (at most maxit solves;
 * else status 3, the step in stats[3]).  K_G is ~1e-3 of K, so it contracts by that factor or better per
 * solve.  At a jump the acceleration also jumps by M^-1 (-dK_G u) (dK_G of stiff->jump_coef[k], M from the
 * mass plan's factorisation).  Steps with row[i] < 0 (at rest) and every step without stiffening run the
 * plain path, unchanged.
 */
#include <math.h>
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
    const struct Stiff *stiff;  /* NULL: no geometric stiffening */
} Args;

/* The geometric stiffening of a run (see the header) and the mass plan's factorisation for its jumps. */
typedef struct Stiff {
    const long *bdofs;       /* (ne, 4) permuted link-axes positions of every element's bending DOFs
                                (v1, theta1, v2, theta2), -1: fixed; K_G has no axial entries */
    const double *G;         /* (ne, nc, 4, 4) components G_k on them (element axes) */
    const long *row;         /* (nt) row of coef for step i, -1: K_G = 0 */
    const double *coef;      /* (rows, ne, nc) n0..n3 of every element (n0..n4: links tapering in width) */
    const double *jump_coef; /* (njump, ne, nc) right - left limit at jump k, or NULL */
    const long *mLp, *mLi; const double *mLx, *mD;       /* the mass plan (S = M) */
    const long *msupport; const double *mY0, *mY1, *mDe0, *mse;
    long *stats;             /* out: total solves, most solves in a step, stiffened steps, failing step */
    double *kg;              /* work: (ne, 16) */
    long ne, rotated, rot_u, rot_v, msupport_n, maxit;  /* element "rotated": its v1 is -s x[rot_u] + c x[rot_v] */
    long nc;                 /* coefficients per element: 4 (a cubic axial force) or 5 (a quartic) */
    double tol;
} Stiff;

/* A bordered factorisation (a plan of taperarm/transient/newmark_fast.py). */
typedef struct {
    const long *Lp, *Li; const double *Lx, *D;
    const long *support; const double *Y0, *Y1, *De0, *se;
    long ns;
} Factor;

/* x = S(phi)^-1 rs by the bordered factorisation q, for every solve of the step loop (the step matrix, the mass
 * plan of the acceleration jumps); rs (n) is overwritten, w (n) is work.  The border: Y = Y0 + Y1 R, Schur
 * complement Sb = De0 + R^T se_ee R - Y^T D^-1 Y with R = [[c, s], [-s, c]]; forward z = L^-1 r_A (in place in
 * rs), w = D^-1 z; backward L^T x = w, using the rows of L (each row is final when reached). */
static void bordered_solve(const Factor *q, long n, double cp, double sp, double *rs, double *w, double *x) {
    const long nA = n - 2, ns = q->ns;
    double Y[2 * 64];
    double s00, s01, s11;
    {
        const double *se = q->se;
        double e00 = se[0], e01 = se[1], e10 = se[6], e11 = se[7];
        double t00 = cp * e00 - sp * e10, t01 = cp * e01 - sp * e11;
        double t10 = sp * e00 + cp * e10, t11 = sp * e01 + cp * e11;
        s00 = q->De0[0] + t00 * cp - t01 * sp;
        s01 = q->De0[1] + t00 * sp + t01 * cp;
        s11 = q->De0[3] + t10 * sp + t11 * cp;
    }
    for (long k = 0; k < ns; ++k) {
        double y0 = q->Y1[2 * k], y1 = q->Y1[2 * k + 1];
        double q0 = q->Y0[2 * k] + y0 * cp - y1 * sp;
        double q1 = q->Y0[2 * k + 1] + y0 * sp + y1 * cp;
        double dinv = 1.0 / q->D[q->support[k]];
        Y[2 * k] = q0; Y[2 * k + 1] = q1;
        s00 -= q0 * q0 * dinv; s01 -= q0 * q1 * dinv; s11 -= q1 * q1 * dinv;
    }
    for (long row = 0; row < nA; ++row) {
        double acc = rs[row];
        for (long k = q->Lp[row]; k < q->Lp[row + 1]; ++k) acc -= q->Lx[k] * rs[q->Li[k]];
        rs[row] = acc;
        w[row] = acc / q->D[row];
    }
    double zb0 = rs[nA], zb1 = rs[nA + 1];
    for (long k = 0; k < ns; ++k) {
        double wk = w[q->support[k]];
        zb0 -= Y[2 * k] * wk; zb1 -= Y[2 * k + 1] * wk;
    }
    double det = s00 * s11 - s01 * s01;
    double xb0 = (s11 * zb0 - s01 * zb1) / det, xb1 = (s00 * zb1 - s01 * zb0) / det;
    for (long k = 0; k < ns; ++k) {
        long row = q->support[k];
        w[row] -= (Y[2 * k] * xb0 + Y[2 * k + 1] * xb1) / q->D[row];
    }
    for (long row = nA - 1; row >= 0; --row) {
        double xr = w[row];
        for (long k = q->Lp[row]; k < q->Lp[row + 1]; ++k) w[q->Li[k]] -= q->Lx[k] * xr;
        x[row] = xr;
    }
    x[nA] = xb0; x[nA + 1] = xb1;
}

/* kg[e] = sum_k coef[e, k] G[e, k] (4 x 4 on the bending DOFs) */
static void form_kg(const Stiff *g, const double *coef) {
    const long nc = g->nc;
    for (long e = 0; e < g->ne; ++e) {
        const double *c = coef + nc * e, *G = g->G + 16 * nc * e;
        double *k = g->kg + 16 * e;
        for (int ij = 0; ij < 16; ++ij) {
            k[ij] = c[0] * G[ij] + c[1] * G[16 + ij] + c[2] * G[32 + ij] + c[3] * G[48 + ij];
            for (long q = 4; q < nc; ++q) k[ij] += c[q] * G[16 * q + ij];
        }
    }
}

/* r -= K_G x in link axes.  The element products are in double (K_G is ~1e-3 of K: their round-off is far
 * below that of K x), accumulated into r in REAL.  Element g->rotated (link 2's first) has its node 1's
 * (u, v) in link 1's axes: its transverse v1 = -s u + c v, and its force on v1 goes back as (-s, c). */
static void kg_sub(REAL *r, const Stiff *g, const REAL *x, double c, double s) {
    for (long e = 0; e < g->ne; ++e) {
        const long *bd = g->bdofs + 4 * e;
        const double *k = g->kg + 16 * e;
        double xe[4], ye[4];
        for (int j = 0; j < 4; ++j) xe[j] = bd[j] >= 0 ? (double)x[bd[j]] : 0.0;
        if (e == g->rotated) xe[0] = (double)(-s * x[g->rot_u] + c * x[g->rot_v]);
        for (int i = 0; i < 4; ++i)
            ye[i] = k[4 * i] * xe[0] + k[4 * i + 1] * xe[1] + k[4 * i + 2] * xe[2] + k[4 * i + 3] * xe[3];
        if (e == g->rotated) {
            r[g->rot_u] += s * (REAL)ye[0];
            r[g->rot_v] -= c * (REAL)ye[0];
        } else if (bd[0] >= 0) {
            r[bd[0]] -= ye[0];
        }
        for (int j = 1; j < 4; ++j) if (bd[j] >= 0) r[bd[j]] -= ye[j];
    }
}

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
    const long n = p->n, ns = p->nsupport;
    const Stiff *g = p->stiff;
    REAL *buf = malloc((g != NULL ? 9 : 7) * (size_t)n * sizeof(REAL));
    if (buf == NULL) return 2;
    REAL *u = buf, *v = u + n, *a = v + n, *ut = a + n, *vt = ut + n, *xk = vt + n, *r = xk + n;
    double *rs = p->work + 3 * n, *w = rs + n;  /* the solve, in double */
    /* with the stiffening: r - K_G u~, the iterate, the solve's result */
    REAL *r0 = r + n, *xi = r0 + n;
    double *xs = w + n;
    Factor step = {p->Lp, p->Li, p->Lx, p->D, p->support, p->Y0, p->Y1, p->De0, p->se, ns};
    Factor mass = {0};
    if (g != NULL) {
        Factor m = {g->mLp, g->mLi, g->mLx, g->mD, g->msupport, g->mY0, g->mY1, g->mDe0, g->mse, g->msupport_n};
        mass = m;
        if (g->msupport_n > 64) { free(buf); return 1; }
        for (int k = 0; k < 4; ++k) g->stats[k] = 0;
    }
    const REAL dt = p->dt, al = p->alpha, de = p->delta;
    const REAL c1 = (0.5L - al) * dt * dt, c2 = (1.0L - de) * dt, c3 = al * dt * dt, c4 = de * dt;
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
        const long krow = g != NULL ? g->row[i] : -1;
        if (krow >= 0) {
            /* the geometric stiffening: the fixed-point iteration of the header */
            form_kg(g, g->coef + krow * g->nc * g->ne);
            for (long j = 0; j < n; ++j) { r0[j] = r[j]; xi[j] = a[j]; }
            long it = 0;
            int done = 0;
            while (!done && it < g->maxit) {
                /* r = r0 - K_G (u~ + alpha dt^2 a_k): the step's u(n+1) for the iterate */
                for (long j = 0; j < n; ++j) { r[j] = r0[j]; xk[j] = ut[j] + c3 * xi[j]; }
                kg_sub(r, g, xk, cp, sp);
                for (long j = 0; j < n; ++j) rs[j] = (double)r[j];
                bordered_solve(&step, n, cp, sp, rs, w, xs);
                ++it;
                double dmax = 0.0, xmax = 0.0;
                for (long j = 0; j < n; ++j) {
                    double d = fabs(xs[j] - (double)xi[j]), x = fabs(xs[j]);
                    if (d > dmax) dmax = d;
                    if (x > xmax) xmax = x;
                    xi[j] = xs[j];
                }
                done = dmax <= g->tol * xmax;
            }
            if (!done) { g->stats[3] = i; free(buf); return 3; }
            g->stats[0] += it; if (it > g->stats[1]) g->stats[1] = it; g->stats[2] += 1;
            for (long j = 0; j < n; ++j) correct_and_predict(u, v, a, ut, vt, j, xi[j], dt, c1, c2, c3, c4);
        } else {
            for (long j = 0; j < n; ++j) rs[j] = (double)r[j];
            bordered_solve(&step, n, cp, sp, rs, w, xs);
            for (long j = 0; j < n; ++j) correct_and_predict(u, v, a, ut, vt, j, xs[j], dt, c1, c2, c3, c4);
        }
        double *Ui = p->U + i * p->nrec, *Vi = p->V + i * p->nrec, *Ai = p->A + i * p->nrec;
        for (long j = 0; j < p->nrec; ++j) { long q = p->rec[j]; Ui[j] = u[q]; Vi[j] = v[q]; Ai[j] = a[q]; }
        /* a switching instant: the acceleration jumps with the load (recorded above: the limit from the left) */
        if (jn < p->njump && p->jump_at[jn] == i) {
            const double *da = p->jump_da + jn * n;
            for (long j = 0; j < n; ++j) { a[j] += da[j]; ut[j] += c1 * da[j]; vt[j] += c2 * da[j]; }
            if (g != NULL && g->jump_coef != NULL) {  /* and with the stiffness: M^-1 (-dK_G u) */
                form_kg(g, g->jump_coef + jn * g->nc * g->ne);
                for (long j = 0; j < n; ++j) r[j] = 0.0;
                kg_sub(r, g, u, cp, sp);
                for (long j = 0; j < n; ++j) rs[j] = (double)r[j];
                bordered_solve(&mass, n, cp, sp, rs, w, xs);
                for (long j = 0; j < n; ++j) { a[j] += xs[j]; ut[j] += c1 * xs[j]; vt[j] += c2 * xs[j]; }
            }
            ++jn;
        }
    }
    for (long j = 0; j < n; ++j) { p->work[j] = u[j]; p->work[n + j] = v[j]; p->work[2 * n + j] = a[j]; }
    free(buf);
    return 0;
}
