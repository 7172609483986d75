/* Newmark step loop in link axes with a bordered LDL^T factorisation, for an arm of N links
 * (see taperarm/transient/newmark_fast.py).
 *
 * The border: the (u, v) of the J = N - 1 joints (joint 2 first), nb = 2 J DOFs, last in the permuted order.
 * Joint j's (u, v) are in the axes of the link ending there; the first element of the link starting there sees
 * them through R(phi_j) (thesis Eq. 2.12, R = [[c, s], [-s, c]], phi_j that link's angle relative to the
 * previous one): that element ("joint element" j) is the only phi-dependent part of S.
 *
 * From the state (u_init, v_init, a_init) at step 0, per step i = 1 .. nt-1 (all vectors in the permuted link-axes order):
 *   u~ = u + dt v + (1/2 - alpha) dt^2 a,   v~ = v + (1 - delta) dt a      (Newmark predictors)
 *   rotate the (u, v) pairs of every link by the increment of its absolute angle, inc[i, link]
 *   r  = f[i] (gathered through perm) - K(phi) (u~ + rb v~) - ra M(phi) v~   (K = constant CSR + the joint elements)
 *   S(phi) a = r, S = [A B(phi); B^T D_e(phi)], A = L D L^T constant, L^-1 B = Y0 + Y1 R(phi) (per joint column pair)
 *   u = u~ + alpha dt^2 a,  v = v~ + delta dt a   (then the next step's u~, v~)
 * After step jump_at[k] the acceleration jumps by jump_da[k] (a switching instant of the motion).
 * The final state is left in work[0 .. 3n) as (u, v, a), rounded to double.
 *
 * With the geometric stiffening (p->stiff != NULL; transient/stiffening.py) the stiffness of step i is
 * K + K_G(t_i) where stiff->row[i] >= 0 (K_G = sum_k n_k G_k per element, n = stiff->coef[row[i]]), and the
 * step solves (S + alpha dt^2 K_G) a = r - K_G u~ by the fixed-point iteration
 *   a_(k+1) = S^-1 (r - K_G (u~ + alpha dt^2 a_k)),   a_0 = the previous acceleration,
 * with the constant factorisation of S, until max|a_(k+1) - a_k| <= tol max|a_(k+1)| (at most maxit solves;
 * else status 3, the step in stats[3]).  K_G is ~1e-3 of K, so it contracts by that factor or better per
 * solve.  After the first solve the iteration runs on the increments, in double (they are ~1e-4 of a and
 * shrink):  a_(k+1) - a_k = -alpha dt^2 S^-1 K_G (a_k - a_(k-1)), the same iterates.  At a jump the acceleration also jumps by M^-1 (-dK_G u) (dK_G of stiff->jump_coef[k], M from the
 * mass plan's factorisation).  Steps with row[i] < 0 (at rest) and every step without stiffening run the
 * plain path, unchanged. *
 * With the strain-rate damping (stiff->kd_rate != NULL; transient/strain_rate.py) the added stiffness is
 * K_G + K_D, K_D = -sum_l (beta omega_l) K_l J (non-symmetric, on all six DOFs of every element; continuous in
 * time, so nothing at the jumps), beta omega_l = kd_rate[row[i], l]; stiff->coef == NULL: K_D alone.
 */
#include <math.h>
#include <stddef.h>
#include <stdlib.h>

/* The displacements and velocities (u, v and their predictors) and the elastic forces r = f - K x are carried in
 * REAL (long double: 80-bit extended precision on x86-64): the residual of a move is what is left after large
 * responses cancel, K x is a small difference of large terms, and in double precision the round-off of
 * thousands of steps reaches 1e-9 of the residual (measured: a +-1e-12 s shift of the switching times then moves
 * the RMS by up to 4.5e-9 on Table 5.10).  The solve S a = r works in double on r once the cancellation is done
 * (its error is relative to r, hence to the acceleration), so the acceleration is kept in double; the matrices
 * and the inputs are double. */
typedef long double REAL;

typedef struct {
    const long *Kp, *Ki; const double *Kx;
    const long *Mp, *Mi; const double *Mx;
    const long *Lp, *Li; const double *Lx; const double *D;
    const long *edofs; const double *ke, *me, *se, *De0;  /* joint elements: (J, 6), (J, 6, 6) x 3; De0 (nb, nb) */
    const long *next;                                     /* (J) border pair of joint element j's node 2, or -1 */
    const long *support; const double *Y0, *Y1;           /* (ns, nb) */
    const long *pairs, *pair_start, *perm;                /* (u, v) pairs of all links, link l's from pair_start[l] */
    const double *F, *cphi, *sphi, *inc, *a_init, *u_init, *v_init;  /* cphi, sphi (nt, J); inc (nt, N, 2) */
    const long *rec;
    double *U, *V, *A, *work;
    const long *jump_at; const double *jump_da;
    long n, nsupport, njoints, nlinks, nload, nt, nrec, has_mass, njump;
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
    const long *rot;         /* (ne) joint j of a joint element (its v1 is -s_j x[u] + c_j x[v]), else -1 */
    const long *rot_uv;      /* (ne, 2) the permuted positions of that (u, v) */
    long ne, msupport_n, maxit;
    long nc;                 /* coefficients per element: 4 (a cubic axial force) or 5 (a quartic) */
    double tol;
    /* the strain-rate damping's K_D, or kd_rate == NULL */
    const double *kd_rate;   /* (rows, nlinks) beta omega_l of every link */
    const double *kd_k;      /* (ne, 6, 6) k_e J_e (element axes) */
    const long *kd_dofs;     /* (ne, 6) permuted link-axes positions of every element's DOFs, -1: fixed */
    const long *kd_link;     /* (ne) the element's link, 0-based */
} Stiff;

/* A bordered factorisation (a plan of taperarm/transient/newmark_fast.py). */
typedef struct {
    const long *Lp, *Li; const double *Lx, *D;
    const long *support; const double *Y0, *Y1, *De0, *se;
    long ns;
} Factor;

/* The border's layout, shared by every factorisation of a run, and the solve's scratch. */
typedef struct {
    long J;              /* joints; the border has nb = 2 J DOFs */
    const long *next;    /* (J) see Args */
    double *Y, *Sb, *zb; /* scratch: (ns, nb), (nb, nb), (nb) */
} Border;

/* Sb x = z for the symmetric positive definite Schur complement Sb (nb x nb, upper triangle used; overwritten).
 * A 2 x 2 border (two links) by Cramer's rule, a larger one by an LDL^T factorisation. */
static void border_solve(long nb, double *Sb, double *z, double *x) {
    if (nb == 2) {
        double s00 = Sb[0], s01 = Sb[1], s11 = Sb[3];
        double det = s00 * s11 - s01 * s01;
        x[0] = (s11 * z[0] - s01 * z[1]) / det;
        x[1] = (s00 * z[1] - s01 * z[0]) / det;
        return;
    }
    /* LDL^T in place: column k of L below the diagonal in Sb[i * nb + k] (i > k), D on the diagonal */
    for (long k = 0; k < nb; ++k) {
        double d = Sb[k * nb + k];
        for (long m = 0; m < k; ++m) d -= Sb[k * nb + m] * Sb[k * nb + m] * Sb[m * nb + m];
        Sb[k * nb + k] = d;
        for (long i = k + 1; i < nb; ++i) {
            double acc = Sb[k * nb + i];  /* the upper triangle holds the matrix */
            for (long m = 0; m < k; ++m) acc -= Sb[i * nb + m] * Sb[k * nb + m] * Sb[m * nb + m];
            Sb[i * nb + k] = acc / d;
        }
    }
    for (long i = 0; i < nb; ++i) {
        double acc = z[i];
        for (long m = 0; m < i; ++m) acc -= Sb[i * nb + m] * x[m];
        x[i] = acc;
    }
    for (long i = 0; i < nb; ++i) x[i] /= Sb[i * nb + i];
    for (long i = nb - 1; i >= 0; --i) {
        double acc = x[i];
        for (long m = i + 1; m < nb; ++m) acc -= Sb[m * nb + i] * x[m];
        x[i] = acc;
    }
}

/* x = S(phi)^-1 rs by the bordered factorisation q, for every solve of the step loop (the step matrix, the mass
 * plan of the acceleration jumps); rs (n) is overwritten, w (n) is work; (cp, sp) the joints' (cos, sin) (J).
 * The border: Y = Y0 + Y1 R per joint column pair, Schur complement
 * Sb = De0 + sum_j (R_j^T se_j R_j on joint j's block, R_j^T se_j[0:2, 3:5] between joint j and next[j])
 *      - Y^T D^-1 Y;
 * forward z = L^-1 r_A (in place in rs), w = D^-1 z; backward L^T x = w, using the rows of L (each row is final
 * when reached). */
static void bordered_solve(const Factor *q, const Border *b, long n, const double *cp, const double *sp,
                           double *rs, double *w, double *x) {
    const long nb = 2 * b->J, nA = n - nb, ns = q->ns;
    double *Y = b->Y, *Sb = b->Sb, *zb = b->zb;
    for (long ij = 0; ij < nb * nb; ++ij) Sb[ij] = q->De0[ij];
    for (long j = 0; j < b->J; ++j) {
        const double *se = q->se + 36 * j;
        const double c = cp[j], s = sp[j];
        const long p = 2 * j;
        double e00 = se[0], e01 = se[1], e10 = se[6], e11 = se[7];
        double t00 = c * e00 - s * e10, t01 = c * e01 - s * e11;
        double t10 = s * e00 + c * e10, t11 = s * e01 + c * e11;
        Sb[p * nb + p] = Sb[p * nb + p] + t00 * c - t01 * s;
        Sb[p * nb + p + 1] = Sb[p * nb + p + 1] + t00 * s + t01 * c;
        Sb[(p + 1) * nb + p + 1] = Sb[(p + 1) * nb + p + 1] + t10 * s + t11 * c;
        const long o = b->next[j];
        if (o >= 0) {  /* a link of one element: its node 2 is the next joint; R_j^T se[0:2, 3:5] couples them */
            for (int a = 0; a < 2; ++a)
                for (int m = 0; m < 2; ++m) {
                    double v = a == 0 ? c * se[3 + m] - s * se[9 + m] : s * se[3 + m] + c * se[9 + m];
                    long lo = p + a < 2 * o + m ? p + a : 2 * o + m, hi = p + a < 2 * o + m ? 2 * o + m : p + a;
                    Sb[lo * nb + hi] += v;
                }
        }
    }
    for (long k = 0; k < ns; ++k) {
        double *Yk = Y + nb * k;
        const double *y0 = q->Y0 + nb * k, *y1 = q->Y1 + nb * k;
        for (long j = 0; j < b->J; ++j) {
            const long p = 2 * j;
            Yk[p] = y0[p] + y1[p] * cp[j] - y1[p + 1] * sp[j];
            Yk[p + 1] = y0[p + 1] + y1[p] * sp[j] + y1[p + 1] * cp[j];
        }
        double dinv = 1.0 / q->D[q->support[k]];
        for (long r = 0; r < nb; ++r)
            for (long m = r; m < nb; ++m) Sb[r * nb + m] -= Yk[r] * Yk[m] * dinv;
    }
    for (long row = 0; row < nA; ++row) {
        double acc = rs[row];
        for (long k = q->Lp[row]; k < q->Lp[row + 1]; ++k) acc -= q->Lx[k] * rs[q->Li[k]];
        rs[row] = acc;
        w[row] = acc / q->D[row];
    }
    if (nb > 0) {
        for (long r = 0; r < nb; ++r) zb[r] = rs[nA + r];
        for (long k = 0; k < ns; ++k) {
            double wk = w[q->support[k]];
            for (long r = 0; r < nb; ++r) zb[r] -= Y[nb * k + r] * wk;
        }
        border_solve(nb, Sb, zb, x + nA);
        for (long k = 0; k < ns; ++k) {
            long row = q->support[k];
            double acc = Y[nb * k] * x[nA];
            for (long r = 1; r < nb; ++r) acc += Y[nb * k + r] * x[nA + r];
            w[row] -= acc / q->D[row];
        }
    }
    for (long row = nA - 1; row >= 0; --row) {
        double xr = w[row];
        for (long k = q->Lp[row]; k < q->Lp[row + 1]; ++k) w[q->Li[k]] -= q->Lx[k] * xr;
        x[row] = xr;
    }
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

/* ye = kg_e xe on element e's bending DOFs (v1, theta1, v2, theta2) */
static void kg_element(const Stiff *g, long e, const double *xe, double *ye) {
    const double *k = g->kg + 16 * e;
    for (int i = 0; i < 4; ++i)
        ye[i] = k[4 * i] * xe[0] + k[4 * i + 1] * xe[1] + k[4 * i + 2] * xe[2] + k[4 * i + 3] * xe[3];
}

/* r -= K_G x in link axes.  The element products are in double (K_G is ~1e-3 of K: their round-off is far
 * below that of K x), accumulated into r in REAL.  A joint element (rot[e] = j >= 0) has its node 1's (u, v)
 * in the previous link's axes: its transverse v1 = -s_j u + c_j v, and its force on v1 goes back as
 * (-s_j, c_j). */
static void kg_sub(REAL *r, const Stiff *g, const REAL *x, const double *cp, const double *sp) {
    for (long e = 0; e < g->ne; ++e) {
        const long *bd = g->bdofs + 4 * e;
        const long j = g->rot[e];
        double xe[4], ye[4];
        for (int m = 0; m < 4; ++m) xe[m] = bd[m] >= 0 ? (double)x[bd[m]] : 0.0;
        if (j >= 0) xe[0] = (double)(-sp[j] * x[g->rot_uv[2 * e]] + cp[j] * x[g->rot_uv[2 * e + 1]]);
        kg_element(g, e, xe, ye);
        if (j >= 0) {
            r[g->rot_uv[2 * e]] += sp[j] * (REAL)ye[0];
            r[g->rot_uv[2 * e + 1]] -= cp[j] * (REAL)ye[0];
        } else if (bd[0] >= 0) {
            r[bd[0]] -= ye[0];
        }
        for (int m = 1; m < 4; ++m) if (bd[m] >= 0) r[bd[m]] -= ye[m];
    }
}

/* y = scale K_G x in link axes, all in double (the iteration's increments): kg_sub's product */
static void kg_mul(double *y, const Stiff *g, const double *x, const double *cp, const double *sp, double scale,
                   long n) {
    for (long i = 0; i < n; ++i) y[i] = 0.0;
    for (long e = 0; e < g->ne; ++e) {
        const long *bd = g->bdofs + 4 * e;
        const long j = g->rot[e];
        double xe[4], ye[4];
        for (int m = 0; m < 4; ++m) xe[m] = bd[m] >= 0 ? x[bd[m]] : 0.0;
        if (j >= 0) xe[0] = -sp[j] * x[g->rot_uv[2 * e]] + cp[j] * x[g->rot_uv[2 * e + 1]];
        kg_element(g, e, xe, ye);
        if (j >= 0) {
            y[g->rot_uv[2 * e]] -= scale * sp[j] * ye[0];
            y[g->rot_uv[2 * e + 1]] += scale * cp[j] * ye[0];
        } else if (bd[0] >= 0) {
            y[bd[0]] += scale * ye[0];
        }
        for (int m = 1; m < 4; ++m) if (bd[m] >= 0) y[bd[m]] += scale * ye[m];
    }
}

/* out += sigma sum_e (beta omega_l(e)) (k_e J_e) x_e in link axes (rate = kd_rate's row of the step), so
 * sigma = 1 is "out -= K_D x" and sigma = -scale is "out += scale K_D x".  A joint element (rot[e] = j >= 0)
 * sees its root (u, v), in the previous link's axes, through R(phi_j) (as element_sub); J commutes with that
 * rotation.  One body in two precisions: REAL for the first solve's right-hand side — k_e J_e carries the axial
 * stiffness (its axial rows are EA/L times differences of transverse displacements), and with these products
 * in double the iteration was measured to stall at round-off a little above its tolerance on arm3 — and double
 * for the iteration's increments after it, which are small. */
#define KD_ACCUMULATE(NAME, T)                                                                                 \
    static void NAME(T *out, const Stiff *g, const double *rate, const T *x, const double *cp,              \
                     const double *sp, double sigma) {                                                       \
        for (long e = 0; e < g->ne; ++e) {                                                                   \
            const double w = rate[g->kd_link[e]];                                                            \
            if (w == 0.0) continue;                                                                          \
            const long *ed = g->kd_dofs + 6 * e;                                                             \
            const double *k = g->kd_k + 36 * e;                                                              \
            const long j = g->rot[e];                                                                        \
            T xe[6], ye[6];                                                                                  \
            for (int m = 0; m < 6; ++m) xe[m] = ed[m] >= 0 ? x[ed[m]] : (T)0;                               \
            if (j >= 0) {                                                                                    \
                T x0 = xe[0], x1 = xe[1];                                                                    \
                xe[0] = cp[j] * x0 + sp[j] * x1;                                                             \
                xe[1] = -sp[j] * x0 + cp[j] * x1;                                                            \
            }                                                                                                \
            for (int i = 0; i < 6; ++i) { /* J has no rotation columns: k_e J_e's columns 2 and 5 are zero */ \
                const double *ki = k + 6 * i;                                                                \
                ye[i] = (sigma * w) * (ki[0] * xe[0] + ki[1] * xe[1] + ki[3] * xe[3] + ki[4] * xe[4]);        \
            }                                                                                                \
            if (j >= 0) {                                                                                    \
                out[ed[0]] += cp[j] * ye[0] - sp[j] * ye[1];                                                 \
                out[ed[1]] += sp[j] * ye[0] + cp[j] * ye[1];                                                 \
            } else {                                                                                         \
                for (int m = 0; m < 2; ++m) if (ed[m] >= 0) out[ed[m]] += ye[m];                             \
            }                                                                                                \
            for (int m = 2; m < 6; ++m) if (ed[m] >= 0) out[ed[m]] += ye[m];                                 \
        }                                                                                                    \
    }
KD_ACCUMULATE(kd_accumulate, REAL)
KD_ACCUMULATE(kd_accumulate_double, double)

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

/* r -= G^T k G vec for a joint element, G = blockdiag(R(phi), I4) on its six DOFs */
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

/* The corrector and the next step's predictors in one: with u = u~ + alpha dt^2 a and v = v~ + delta dt a,
 *   u~' = u + dt v + (1/2 - alpha) dt^2 a = u~ + dt v~ + (1/2 + delta) dt^2 a,   v~' = v + (1 - delta) dt a = v~ + dt a,
 * so the loop carries only the predictors and a (k1 = (1/2 + delta) dt^2, k2 = dt); u and v are formed where
 * they are read (the recorded DOFs, a jump's K_G u, the final state). */
static void advance(double *a, REAL *ut, REAL *vt, long j, double x, REAL dt, REAL k1, REAL k2) {
    a[j] = x;
    ut[j] = ut[j] + dt * vt[j] + k1 * x;
    vt[j] = vt[j] + k2 * x;
}

/* r = f - scale K x row by row, f gathered from the step's load in global DOF order (F == NULL: no load) */
static void load_minus_csr(REAL *r, const double *F, const long *perm, const long *p, const long *ix,
                           const double *x, const REAL *vec, long n) {
    for (long i = 0; i < n; ++i) {
        REAL acc = 0.0;
        for (long q = p[i]; q < p[i + 1]; ++q) acc += x[q] * vec[ix[q]];
        r[i] = (F != NULL ? (REAL)F[perm[i]] : (REAL)0.0) - acc;
    }
}

int newmark_link_axes(Args *p) {
    const long n = p->n, ns = p->nsupport, J = p->njoints, nb = 2 * J;
    const Stiff *g = p->stiff;
    const long ns_max = g != NULL && g->msupport_n > ns ? g->msupport_n : ns;
    REAL *buf = malloc(6 * (size_t)n * sizeof(REAL));
    double *scratch = malloc(((size_t)(ns_max * nb + nb * nb + nb + n) + 1) * sizeof(double));
    if (buf == NULL || scratch == NULL) { free(buf); free(scratch); return 2; }
    Border border = {J, p->next, scratch, scratch + ns_max * nb, scratch + ns_max * nb + nb * nb};
    REAL *u = buf, *v = u + n, *ut = v + n, *vt = ut + n, *xk = vt + n, *r = xk + n;
    double *a = scratch + ns_max * nb + nb * nb + nb;  /* the acceleration: a solve's result, in double */
    double *rs = p->work + 3 * n, *w = rs + n;  /* the solve, in double */
    /* the step's acceleration; with the stiffening the first solve's result plus the iteration's increments (their
     * sum in sum) */
    double *xs = w + n, *incr = xs + n, *sum = incr + n;
    Factor step = {p->Lp, p->Li, p->Lx, p->D, p->support, p->Y0, p->Y1, p->De0, p->se, ns};
    Factor mass = {0};
    if (g != NULL) {
        Factor m = {g->mLp, g->mLi, g->mLx, g->mD, g->msupport, g->mY0, g->mY1, g->mDe0, g->mse, g->msupport_n};
        mass = m;
        for (int k = 0; k < 4; ++k) g->stats[k] = 0;
    }
    const REAL dt = p->dt, al = p->alpha, de = p->delta;
    const REAL c1 = (0.5L - al) * dt * dt, c2 = (1.0L - de) * dt, c3 = al * dt * dt, c4 = de * dt;
    const REAL k1 = (0.5L + de) * dt * dt, k2 = dt;
    long jn = 0;
    for (long j = 0; j < n; ++j) {
        u[j] = p->u_init[j]; v[j] = p->v_init[j]; a[j] = p->a_init[j];
        ut[j] = u[j] + dt * v[j] + c1 * a[j];
        vt[j] = v[j] + c2 * a[j];
    }
    for (long j = 0; j < p->nrec; ++j) { p->U[j] = u[p->rec[j]]; p->V[j] = v[p->rec[j]]; p->A[j] = a[p->rec[j]]; }
    for (long i = 1; i < p->nt; ++i) {
        const double *cp = p->cphi + i * J, *sp = p->sphi + i * J;
        for (long l = 0; l < p->nlinks; ++l) {
            double c = p->inc[2 * (i * p->nlinks + l)], s = p->inc[2 * (i * p->nlinks + l) + 1];
            const long *pairs = p->pairs + 2 * p->pair_start[l];
            const long m = p->pair_start[l + 1] - p->pair_start[l];
            if (s != 0.0 || c != 1.0) { rotate_pairs(ut, pairs, m, c, s); rotate_pairs(vt, pairs, m, c, s); }
        }
        for (long j = 0; j < n; ++j) xk[j] = ut[j] + p->rb * vt[j];
        load_minus_csr(r, i < p->nload ? p->F + i * n : NULL, p->perm, p->Kp, p->Ki, p->Kx, xk, n);
        for (long j = 0; j < J; ++j) element_sub(r, p->edofs + 6 * j, p->ke + 36 * j, xk, cp[j], sp[j], 1.0);
        if (p->has_mass) {
            csr_sub(r, p->Mp, p->Mi, p->Mx, vt, p->ra, n);
            for (long j = 0; j < J; ++j) element_sub(r, p->edofs + 6 * j, p->me + 36 * j, vt, cp[j], sp[j], p->ra);
        }
        const long krow = g != NULL ? g->row[i] : -1;
        if (krow >= 0) {
            /* the geometric stiffening (and K_D): the fixed-point iteration of the header; first
             * a_1 = S^-1 (r - (K_G + K_D) (u~ + alpha dt^2 a_0)) */
            const double *kd_rate = g->kd_rate != NULL ? g->kd_rate + krow * p->nlinks : NULL;
            if (g->coef != NULL) form_kg(g, g->coef + krow * g->nc * g->ne);
            for (long j = 0; j < n; ++j) xk[j] = ut[j] + c3 * a[j];
            if (g->coef != NULL) kg_sub(r, g, xk, cp, sp);
            if (kd_rate != NULL) kd_accumulate(r, g, kd_rate, xk, cp, sp, 1.0);
            for (long j = 0; j < n; ++j) rs[j] = (double)r[j];
            bordered_solve(&step, &border, n, cp, sp, rs, w, xs);
            long it = 1;
            double dmax = 0.0, xmax = 0.0;
            for (long j = 0; j < n; ++j) {
                double d = (double)(xs[j] - a[j]), x = fabs(xs[j]);
                incr[j] = d;
                sum[j] = 0.0;
                if (fabs(d) > dmax) dmax = fabs(d);
                if (x > xmax) xmax = x;
            }
            /* max|a_k| >= max|a_1| - (the increments' max norms since): a lower bound, so the test is never looser */
            double xlow = xmax;
            int done = dmax <= g->tol * xmax;
            while (!done && it < g->maxit) {
                /* the next increment, S^-1 (-alpha dt^2 (K_G + K_D) (a_k - a_(k-1))) */
                if (g->coef != NULL) kg_mul(rs, g, incr, cp, sp, -(double)c3, n);
                else for (long j = 0; j < n; ++j) rs[j] = 0.0;
                if (kd_rate != NULL) kd_accumulate_double(rs, g, kd_rate, incr, cp, sp, (double)c3);
                bordered_solve(&step, &border, n, cp, sp, rs, w, incr);
                ++it;
                dmax = 0.0;
                for (long j = 0; j < n; ++j) {
                    sum[j] += incr[j];
                    double d = fabs(incr[j]);
                    if (d > dmax) dmax = d;
                }
                xlow -= dmax;
                done = dmax <= g->tol * xlow;
            }
            for (long j = 0; j < n; ++j) xs[j] += sum[j];
            if (!done) { g->stats[3] = i; free(buf); free(scratch); return 3; }
            g->stats[0] += it; if (it > g->stats[1]) g->stats[1] = it; g->stats[2] += 1;
        } else {
            for (long j = 0; j < n; ++j) rs[j] = (double)r[j];
            bordered_solve(&step, &border, n, cp, sp, rs, w, xs);
        }
        /* the state of step i where it is read: the recorded DOFs, and all of it at the last step and at a jump
         * whose K_G jump needs u */
        const int full = i == p->nt - 1 || (g != NULL && g->jump_coef != NULL && jn < p->njump && p->jump_at[jn] == i);
        if (full)
            for (long j = 0; j < n; ++j) { u[j] = ut[j] + c3 * xs[j]; v[j] = vt[j] + c4 * xs[j]; }
        double *Ui = p->U + i * p->nrec, *Vi = p->V + i * p->nrec, *Ai = p->A + i * p->nrec;
        for (long j = 0; j < p->nrec; ++j) {
            long q = p->rec[j];
            Ui[j] = ut[q] + c3 * xs[q]; Vi[j] = vt[q] + c4 * xs[q]; Ai[j] = xs[q];
        }
        for (long j = 0; j < n; ++j) advance(a, ut, vt, j, xs[j], dt, k1, k2);
        /* a switching instant: the acceleration jumps with the load (recorded above: the limit from the left) */
        if (jn < p->njump && p->jump_at[jn] == i) {
            const double *da = p->jump_da + jn * n;
            for (long j = 0; j < n; ++j) { a[j] += da[j]; ut[j] += c1 * da[j]; vt[j] += c2 * da[j]; }
            if (g != NULL && g->jump_coef != NULL) {  /* and with the stiffness: M^-1 (-dK_G u) */
                form_kg(g, g->jump_coef + jn * g->nc * g->ne);
                for (long j = 0; j < n; ++j) r[j] = 0.0;
                kg_sub(r, g, u, cp, sp);
                for (long j = 0; j < n; ++j) rs[j] = (double)r[j];
                bordered_solve(&mass, &border, n, cp, sp, rs, w, xs);
                for (long j = 0; j < n; ++j) { a[j] += xs[j]; ut[j] += c1 * xs[j]; vt[j] += c2 * xs[j]; }
            }
            ++jn;
        }
    }
    if (p->nt == 1) for (long j = 0; j < n; ++j) { u[j] = p->u_init[j]; v[j] = p->v_init[j]; }
    for (long j = 0; j < n; ++j) { p->work[j] = u[j]; p->work[n + j] = v[j]; p->work[2 * n + j] = a[j]; }
    free(buf);
    free(scratch);
    return 0;
}
