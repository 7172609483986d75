/* Radau IIA collocation steps of the reduced equation (taperarm.transient.reduced_engine).
 *
 * One step of length h from (eta0, etad0): the unknowns are eta at the d collocation points, the rates and
 * accelerations there follow from the collocation derivative (A1[j][i] = l_i'(tau_j) over the points,
 * c0[j] = l_0'(tau_j) for the step's start), and the reduced equation
 *     M_j etadd_j + D_j etad_j + S_j eta_j = F_j
 * holds at every point j: one dense linear system of d*r unknowns, solved by Gaussian elimination with
 * partial pivoting.  The last point is the step's end (tau = 1). */
#include <math.h>
#include <string.h>

static int solve(int n, double *A, double *b)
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
        for (int i = k + 1; i < n; i++) {
            double f = A[i * n + k] / A[k * n + k];
            if (f == 0.0) continue;
            for (int j = k + 1; j < n; j++) A[i * n + j] -= f * A[k * n + j];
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

/* nsteps steps; M, D, S (nsteps*d, r, r), F (nsteps*d, r) at the collocation points, step after step;
 * A1 (d, d), A2 = A1 A1, c0 (d), Ac0 = A1 c0; x (nsteps+1, 3r): eta, etad, etadd at the step ends, row 0
 * holds the initial (eta, etad) on entry; work: (d r)^2 + 2 d r doubles.  Returns 0, or 1 + the step whose
 * system is singular. */
int reduced_radau(int r, int d, int nsteps, const double *h, const double *M, const double *D, const double *S,
                  const double *F, const double *A1, const double *A2, const double *c0, const double *Ac0,
                  double *x, double *work)
{
    const int n = d * r, rr = r * r;
    double *L = work, *b = work + n * n, *rate = b + n;
    for (int s = 0; s < nsteps; s++) {
        const double hs = h[s], h1 = 1.0 / hs, h2 = h1 * h1;
        const double *eta0 = x + (size_t)s * 3 * r, *etad0 = eta0 + r;
        double *out = x + (size_t)(s + 1) * 3 * r;
        for (int j = 0; j < d; j++) {
            const size_t p = (size_t)s * d + j;
            const double *Mj = M + p * rr, *Dj = D + p * rr, *Sj = S + p * rr, *Fj = F + p * r;
            for (int i = 0; i < d; i++) {
                const double m = A2[j * d + i] * h2, c = A1[j * d + i] * h1;
                for (int a = 0; a < r; a++) {
                    double *row = L + (size_t)(j * r + a) * n + i * r;
                    for (int q = 0; q < r; q++) row[q] = Mj[a * r + q] * m + Dj[a * r + q] * c;
                    if (i == j)
                        for (int q = 0; q < r; q++) row[q] += Sj[a * r + q];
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
        if (solve(n, L, b)) return 1 + s;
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
    }
    return 0;
}
