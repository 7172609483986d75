/* Radau IIA collocation steps of the reduced equation (taperarm.transient.reduced_engine), the whole motion
 * phase in one call.
 *
 * At every collocation point the matrices of the reduced equation are assembled from its Fourier
 * coefficients (taperarm.model.reduced): per group (mass, velocity, position, load) a list of features, each
 * a monomial m of the link rates times a trigonometric basis function B_b(phi) with its coefficient row,
 *     X(phi, rates) = sum_f m_f(rates) B_f(phi) X_f.
 * One step of length h from (eta0, etad0): the unknowns are eta at the d collocation points, the rates and
 * accelerations there follow from the collocation derivative (A1[j][i] = l_i'(tau_j) over the points,
 * c0[j] = l_0'(tau_j) for the step's start), and the reduced equation
 *     M_j etadd_j + D_j etad_j + S_j eta_j = F_j
 * holds at every point j: one dense linear system of d*r unknowns, solved by Gaussian elimination with
 * partial pivoting.  The last point is the step's end (tau = 1). */
#include <math.h>
#include <string.h>

/* x86-64 with GCC: an AVX2 and a baseline copy of the loops, chosen at load time by the CPU (the same
 * arithmetic in both: no FMA contraction, -ffp-contract=off, and no reordered sums) */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define CLONES __attribute__((target_clones("avx2", "default")))
#define INLINE static inline __attribute__((always_inline))
#else
#define CLONES
#define INLINE static inline
#endif

#define HARMONICS 4
#define NTRIG (2 * HARMONICS + 1)
#define NMONO 8

static inline int solve(int n, double *A, double *b)
{
    for (int k = 0; k < n; k++) {
        int p = k;
        double best = fabs(A[k * n + k]);
        for (int i = k + 1; i < n; i++) {
            double v = fabs(A[i * n + k]);
            if (v > best) { best = v; p = i; }
        }
        if (!(best > 0.0)) return 1;
        if (p != k) {
            for (int j = 0; j < n; j++) { double t = A[k * n + j]; A[k * n + j] = A[p * n + j]; A[p * n + j] = t; }
            double t = b[k]; b[k] = b[p]; b[p] = t;
        }
        const double *rk = A + (size_t)k * n;
        const double inv = 1.0 / rk[k];
        for (int i = k + 1; i < n; i++) {
            double *ri = A + (size_t)i * n;
            const double f = ri[k] * inv;
            if (f == 0.0) continue;
            for (int j = k + 1; j < n; j++) ri[j] -= f * rk[j];
            b[i] -= f * b[k];
        }
    }
    for (int k = n - 1; k >= 0; k--) {
        double s = b[k];
        for (int j = k + 1; j < n; j++) s -= A[k * n + j] * b[j];
        b[k] = s / A[k * n + k];
    }
    return 0;
}

/* out (size) = sum over the group's features f of mono[m_f] * trig[b_f] * coef_f */
static inline void combine(int count, const int *feature, const double *coef, int size, const double *mono,
                    const double *trig, double *out)
{
    memset(out, 0, (size_t)size * sizeof(double));
    for (int f = 0; f < count; f++) {
        const double w = mono[feature[2 * f]] * trig[feature[2 * f + 1]];
        const double *c = coef + (size_t)f * size;
        for (int i = 0; i < size; i++) out[i] += w * c[i];
    }
}

/* the matrices and the load at kinematics column p of kin (5, npts) */
static inline void assemble(size_t p, size_t npts, const double *kin, int r, const int *count, const int *fm,
                     const double *cm, const int *fd, const double *cd, const int *fs, const double *cs,
                     const int *ff, const double *cf, double *M, double *D, double *S, double *F)
{
    const double phi = kin[p], w2 = kin[npts + p], a2 = kin[2 * npts + p], w3 = kin[3 * npts + p],
                 a3 = kin[4 * npts + p];
    double trig[NTRIG];
    const double mono[NMONO] = {1.0, w2, w3, a2, a3, w2 * w2, w3 * w3, w2 * w3};
    trig[0] = 1.0;
    for (int k = 1; k <= HARMONICS; k++) {
        trig[2 * k - 1] = cos(k * phi);
        trig[2 * k] = sin(k * phi);
    }
    combine(count[0], fm, cm, r * r, mono, trig, M);
    if (D) combine(count[1], fd, cd, r * r, mono, trig, D);
    if (S) combine(count[2], fs, cs, r * r, mono, trig, S);
    combine(count[3], ff, cf, r, mono, trig, F);
}

/* Kinematics kin (5, 1 + nsteps*d): phi, w2, a2, w3, a3 at t = 0 (the start, at rest: x's initial
 * acceleration is Mr^-1 F there), then at the collocation points, step after step.  Groups g =
 * mass, velocity, position, load: count[g] features, feature_g (count, 2) = (monomial, trig index) in the
 * orders of taperarm.model.reduced.monomials and .trig, coef_g (count, r*r) or (count, r).  A1 (d, d),
 * A2 = A1 A1, c0 (d), Ac0 = A1 c0; x (nsteps+1, 3r): eta, etad, etadd at the step ends, row 0 holds the
 * initial (eta, etad) on entry; work: (d r)^2 + 2 d r + d (3 r^2 + r) doubles.  Returns 0, -1 when Mr is
 * singular at the start, or 1 + the step whose system is singular. */
/* One step of length hs from x_in = (eta0, etad0, .) to out = (eta, etad, etadd) at its end, the matrices at
 * its d points in mats (per point j: M, D, S (r*r each) and F (r)). */
INLINE int radau_step(int r, int d, double hs, const double *mats, const double *A1, const double *A2,
                             const double *c0, const double *Ac0, const double *x_in, double *out, double *L,
                             double *b, double *rate)
{
    const int n = d * r, rr = r * r;
    const double h1 = 1.0 / hs, h2 = h1 * h1;
    const double *eta0 = x_in, *etad0 = x_in + r;
    for (int j = 0; j < d; j++) {
        const double *Mj = mats + (size_t)j * (3 * rr + r), *Dj = Mj + rr, *Sj = Dj + rr, *Fj = Sj + rr;
        for (int i = 0; i < d; i++) {
            const double m = A2[j * d + i] * h2, c = A1[j * d + i] * h1;
            for (int a = 0; a < r; a++) {
                double *row = L + (size_t)(j * r + a) * n + i * r;
                const double *ma = Mj + a * r, *da = Dj + a * r;
                for (int q = 0; q < r; q++) row[q] = ma[q] * m + da[q] * c;
                if (i == j) {
                    const double *sa = Sj + a * r;
                    for (int q = 0; q < r; q++) row[q] += sa[q];
                }
            }
        }
        const double me = c0[j] * h1, mq = Ac0[j] * h2, de = c0[j] * h1;
        for (int a = 0; a < r; a++) {
            double acc = Fj[a];
            for (int q = 0; q < r; q++)
                acc -= Mj[a * r + q] * (me * etad0[q] + mq * eta0[q]) + Dj[a * r + q] * de * eta0[q];
            b[j * r + a] = acc;
        }
    }
    if (solve(n, L, b)) return 1;
    for (int j = 0; j < d; j++)
        for (int a = 0; a < r; a++) {
            double v = c0[j] * eta0[a];
            for (int i = 0; i < d; i++) v += A1[j * d + i] * b[i * r + a];
            rate[j * r + a] = v * h1;
        }
    for (int a = 0; a < r; a++) {
        double acc = c0[d - 1] * etad0[a];
        for (int i = 0; i < d; i++) acc += A1[(d - 1) * d + i] * rate[i * r + a];
        out[a] = b[(d - 1) * r + a];
        out[r + a] = rate[(d - 1) * r + a];
        out[2 * r + a] = acc * h1;
    }
    return 0;
}

CLONES int reduced_run(int r, int d, int nsteps, const double *h, const double *kin, const int *count,
                const int *fm, const double *cm, const int *fd, const double *cd, const int *fs,
                const double *cs, const int *ff, const double *cf, const double *A1, const double *A2,
                const double *c0, const double *Ac0, double *x, double *work)
{
    const int n = d * r, rr = r * r;
    const size_t npts = 1 + (size_t)nsteps * d;
    double *L = work, *b = work + (size_t)n * n, *rate = b + n, *mats = rate + n;
    assemble(0, npts, kin, r, count, fm, cm, fd, cd, fs, cs, ff, cf, L, NULL, NULL, x + 2 * r);
    if (solve(r, L, x + 2 * r)) return -1;
    for (int s = 0; s < nsteps; s++) {
        for (int j = 0; j < d; j++) {
            double *Mj = mats + (size_t)j * (3 * rr + r), *Dj = Mj + rr, *Sj = Dj + rr, *Fj = Sj + rr;
            assemble(1 + (size_t)s * d + j, npts, kin, r, count, fm, cm, fd, cd, fs, cs, ff, cf, Mj, Dj, Sj, Fj);
        }
        if (radau_step(r, d, h[s], mats, A1, A2, c0, Ac0, x + (size_t)s * 3 * r, x + (size_t)(s + 1) * 3 * r, L, b,
                       rate))
            return 1 + s;
    }
    return 0;
}

/* The same steps with the matrices given at every point (any number of links: the N-link reduced model is
 * evaluated in numpy, taperarm.model.reduced.terms_at_joints): M, D, S (npts, r, r) and F (npts, r), point 0
 * the start (t = 0), then the collocation points step after step; the rest as reduced_run. */
CLONES int reduced_steps(int r, int d, int nsteps, const double *h, const double *M, const double *D,
                         const double *S, const double *F, const double *A1, const double *A2, const double *c0,
                         const double *Ac0, double *x, double *work)
{
    const int n = d * r, rr = r * r;
    double *L = work, *b = work + (size_t)n * n, *rate = b + n, *mats = rate + n;
    memcpy(L, M, (size_t)rr * sizeof(double));
    memcpy(x + 2 * r, F, (size_t)r * sizeof(double));
    if (solve(r, L, x + 2 * r)) return -1;
    for (int s = 0; s < nsteps; s++) {
        for (int j = 0; j < d; j++) {
            const size_t p = 1 + (size_t)s * d + j;
            double *Mj = mats + (size_t)j * (3 * rr + r), *Dj = Mj + rr, *Sj = Dj + rr, *Fj = Sj + rr;
            memcpy(Mj, M + p * rr, (size_t)rr * sizeof(double));
            memcpy(Dj, D + p * rr, (size_t)rr * sizeof(double));
            memcpy(Sj, S + p * rr, (size_t)rr * sizeof(double));
            memcpy(Fj, F + p * r, (size_t)r * sizeof(double));
        }
        if (radau_step(r, d, h[s], mats, A1, A2, c0, Ac0, x + (size_t)s * 3 * r, x + (size_t)(s + 1) * 3 * r, L, b,
                       rate))
            return 1 + s;
    }
    return 0;
}
