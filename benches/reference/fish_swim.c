/* An independent implementation of docs/model.md in C, for swimming hidden fish fast.
 *
 * It is benches/reference/fish_model.py (written from docs/model.md, not from robofish's code)
 * carried to C line by line and extended from the page: the water's two scales C_a and C_L
 * (section 4 and 5), a gait whose frequency, tail amplitude and steering command change tick by
 * tick (section 2: the phase integrated, the bias through its filter, the amplitude set each
 * tick), and the midline the camera sees. NumPy takes 1.7 s per simulated second with the
 * torque-limited servo; identify's recovery test swims about 3 000 s, which this does in
 * seconds.
 *
 * The servo is section 3's torque-limited one with its dead time (the gait's command at phase
 * theta - theta' T_d, bias b - T_d b', first order in T_d); the step is RK4, retaken as 8 steps
 * when its stages disagree on the joints held (section 6).
 *
 * Input (stdin), one item a line, in this order:
 *   fish CN CT CA CL TAU_S W_MAX TAU_STALL T_DEAD
 *   limit TAU_MAX           (optional: the driver's torque limit either way, N m; without
 *                            it, none: the bare speed-torque line)
 *   gait LAMBDA R
 *   start X Y PSI           (the head's centre and heading, at rest)
 *   step DT FRAME_EVERY     (the step, s; a frame every so many steps from t = 0)
 *   tick T F A_T B_CMD      (one a control tick, in time order: the gait swum from the
 *                            previous tick's T, or from rest at 0, up to this T)
 * Output (stdout):
 *   c T Q1C Q2C             at each tick's T, the gait's command (undelayed), rad
 *   f T NX NY J1X J1Y J2X J2Y TX TY   at each frame, the nose, joints and tail tip, m
 *
 *   cc -O2 -o fish_swim benches/reference/fish_swim.c -lm
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* docs/model.md section 7: the prototype's body. */
static const double L[3] = {0.27, 0.22, 0.25};
static const double M[3] = {2.2, 1.6, 0.7};
static const double D[3] = {0.14, 0.12, 0.10};
static const double FIN_SPAN = 0.20, RHO = 1000.0, TAU_B = 0.5;
static const double SEGMENT_OFFSETS[4] = {3.0 / 8.0, 1.0 / 8.0, -1.0 / 8.0, -3.0 / 8.0};

/* The fish being swum (the water's and the servo's coefficients). */
static double CN = 1.5, CT = 0.03, CA = 1.0, CL = 1.0;
static double TAU_S = 0.02, W_MAX = 5.24, TAU_STALL = 1.11, T_DEAD = 0.0115;
static double TAU_MAX = -1.0; /* < 0: no limit */
static double Q_MAX;
static double LAMBDA = 1.0, R_ENV = 0.0868;
static double BL, MU[3], JA[3], M_LH, X_TAIL;

/* The gait in force over the current tick. */
static double F_HZ = 0.0, A_T = 0.0, B_CMD = 0.0;

static double cross2(const double *a, const double *b) { return a[0] * b[1] - a[1] * b[0]; }

static double soft_start(double theta) {
    double u = theta / (4.0 * M_PI);
    if (u < 0.0) u = 0.0;
    if (u > 1.0) u = 1.0;
    return 10 * u * u * u - 15 * u * u * u * u + 6 * u * u * u * u * u;
}

/* Section 2: h(s) = BL A(s / BL) sin(k s - theta), A(x) = c1 x + c2 x^2, A(X_TAIL) = a_T. */
typedef struct {
    double c1, c2, k, scale;
} Wave;

static Wave wave_at(double theta) {
    Wave w;
    w.c1 = A_T / (X_TAIL + R_ENV * X_TAIL * X_TAIL);
    w.c2 = R_ENV * w.c1;
    w.k = 2.0 * M_PI / LAMBDA;
    w.scale = soft_start(theta);
    return w;
}

static double h(const Wave *w, double s, double theta) {
    double x = s / BL;
    return w->scale * BL * (w->c1 * x + w->c2 * x * x) * sin(w->k * s - theta);
}

static double dh(const Wave *w, double s, double theta) {
    double x = s / BL;
    double env = BL * (w->c1 * x + w->c2 * x * x);
    double denv = w->c1 + 2.0 * w->c2 * x;
    return w->scale * (denv * sin(w->k * s - theta) + env * w->k * cos(w->k * s - theta));
}

/* The root of (s - s_from)^2 + (h(s) - h_from)^2 = length^2 in (s_from, s_from + length]. */
static double chord(const Wave *w, double s_from, double h_from, double length, double theta) {
    double lo = s_from, hi = s_from + length, s = hi;
    for (int i = 0; i < 100; i++) {
        double hs = h(w, s, theta);
        double g = (s - s_from) * (s - s_from) + (hs - h_from) * (hs - h_from) - length * length;
        if (g < 0.0)
            lo = s;
        else
            hi = s;
        double dg = 2.0 * ((s - s_from) + (hs - h_from) * dh(w, s, theta));
        double nxt = dg != 0.0 ? s - g / dg : 0.5 * (lo + hi);
        if (!(lo < nxt && nxt < hi)) nxt = 0.5 * (lo + hi);
        if (fabs(nxt - s) < 1e-13 || hi - lo < 1e-13) return nxt;
        s = nxt;
    }
    return s;
}

/* The chord fit's joint angles (no bias) at phase theta, with the soft start. */
static void fit(double theta, double q[2]) {
    Wave w = wave_at(theta);
    double s1 = chord(&w, 0.0, 0.0, L[1], theta);
    double h1 = h(&w, s1, theta);
    double s2 = chord(&w, s1, h1, L[2], theta);
    double h2 = h(&w, s2, theta);
    double b1 = atan2(h1, s1);
    double b2 = atan2(h2 - h1, s2 - s1);
    q[0] = -b1;
    q[1] = -(b2 - b1);
}

/* q_c, q_c' and q_c'' from central differences in the phase (theta'' = 0), with the bias, and
 * clamped to the joint limit. */
static void commands(double theta, double bias, double bias_rate, double bias_acc, double q[2],
                     double rate[2], double acc[2]) {
    const double eps = 1e-4;
    double omega = 2.0 * M_PI * F_HZ;
    double q0[2], qp[2], qm[2];
    fit(theta, q0);
    fit(theta + eps, qp);
    fit(theta - eps, qm);
    for (int j = 0; j < 2; j++) {
        q[j] = q0[j] - bias;
        rate[j] = (qp[j] - qm[j]) / (2 * eps) * omega - bias_rate;
        acc[j] = (qp[j] - 2 * q0[j] + qm[j]) / (eps * eps) * omega * omega - bias_acc;
        if (fabs(q[j]) > Q_MAX) {
            q[j] = copysign(Q_MAX, q[j]);
            rate[j] = 0.0;
            acc[j] = 0.0;
        }
    }
}

/* The chain (section 1) and its motion, for given head accelerations. */
typedef struct {
    double e[3][2], n[3][2], c[3][2], v[3][2], a[3][2], w[3], wd[3];
    double tip[2], tip_v[2], joint[2][2];
} Chain;

static void behind(const double p[2], const double pv[2], const double pa[2], double d,
                   const Chain *ch, int i, double out_p[2], double out_v[2], double out_a[2]) {
    for (int k = 0; k < 2; k++) {
        out_p[k] = p[k] - d * ch->e[i][k];
        out_v[k] = pv[k] - d * ch->w[i] * ch->n[i][k];
        out_a[k] = pa[k] - d * (ch->wd[i] * ch->n[i][k] - ch->w[i] * ch->w[i] * ch->e[i][k]);
    }
}

static void chain(const double *state, const double q[2], const double qd[2],
                  const double qdd[2], const double u3[3], Chain *ch) {
    double psi = state[2], wpsi = state[5];
    double phi[3] = {psi, psi + q[0], psi + q[0] + q[1]};
    ch->w[0] = wpsi;
    ch->w[1] = wpsi + qd[0];
    ch->w[2] = wpsi + qd[0] + qd[1];
    ch->wd[0] = u3[2];
    ch->wd[1] = u3[2] + qdd[0];
    ch->wd[2] = u3[2] + qdd[0] + qdd[1];
    for (int i = 0; i < 3; i++) {
        ch->e[i][0] = cos(phi[i]);
        ch->e[i][1] = sin(phi[i]);
        ch->n[i][0] = -ch->e[i][1];
        ch->n[i][1] = ch->e[i][0];
    }
    ch->c[0][0] = state[0];
    ch->c[0][1] = state[1];
    ch->v[0][0] = state[3];
    ch->v[0][1] = state[4];
    ch->a[0][0] = u3[0];
    ch->a[0][1] = u3[1];
    double j1[2], j1v[2], j1a[2], j2[2], j2v[2], j2a[2], tip_a[2];
    behind(ch->c[0], ch->v[0], ch->a[0], L[0] / 2, ch, 0, j1, j1v, j1a);
    behind(j1, j1v, j1a, L[1] / 2, ch, 1, ch->c[1], ch->v[1], ch->a[1]);
    behind(j1, j1v, j1a, L[1], ch, 1, j2, j2v, j2a);
    behind(j2, j2v, j2a, L[2] / 2, ch, 2, ch->c[2], ch->v[2], ch->a[2]);
    behind(j2, j2v, j2a, L[2], ch, 2, ch->tip, ch->tip_v, tip_a);
    memcpy(ch->joint[0], j1, sizeof j1);
    memcpy(ch->joint[1], j2, sizeof j2);
}

/* Drag on four segments of each link and Lighthill's force at the tail tip (section 5). */
typedef struct {
    double force[2], moment;      /* about the origin */
    double p[3][4][2], f[3][4][2]; /* each segment's point and force */
    double flh[2];
} Loads;

static void loads(const Chain *ch, Loads *out) {
    out->force[0] = out->force[1] = out->moment = 0.0;
    for (int i = 0; i < 3; i++) {
        for (int s = 0; s < 4; s++) {
            double *p = out->p[i][s], *f = out->f[i][s];
            double r[2];
            for (int k = 0; k < 2; k++) {
                p[k] = ch->c[i][k] + SEGMENT_OFFSETS[s] * L[i] * ch->e[i][k];
                r[k] = p[k] - ch->c[i][k];
            }
            double vp[2] = {ch->v[i][0] - ch->w[i] * r[1], ch->v[i][1] + ch->w[i] * r[0]};
            double u = vp[0] * ch->e[i][0] + vp[1] * ch->e[i][1];
            double wn = vp[0] * ch->n[i][0] + vp[1] * ch->n[i][1];
            double ft = -0.5 * RHO * CT * (2 * D[i] * L[i] / 4) * fabs(u) * u;
            double fn = -0.5 * RHO * CN * (D[i] * L[i] / 4) * fabs(wn) * wn;
            for (int k = 0; k < 2; k++) f[k] = ft * ch->e[i][k] + fn * ch->n[i][k];
            out->force[0] += f[0];
            out->force[1] += f[1];
            out->moment += cross2(p, f);
        }
    }
    double uu = ch->tip_v[0] * ch->e[2][0] + ch->tip_v[1] * ch->e[2][1];
    double ww = ch->tip_v[0] * ch->n[2][0] + ch->tip_v[1] * ch->n[2][1];
    for (int k = 0; k < 2; k++)
        out->flh[k] = CL * M_LH * (ww * ww / 2.0 * ch->e[2][k] - uu * ww * ch->n[2][k]);
    out->force[0] += out->flh[0];
    out->force[1] += out->flh[1];
    out->moment += cross2(ch->tip, out->flh);
}

/* Each link's P_i, P_i' and H_i' (section 4). */
typedef struct {
    double P[3][2], Pd[3][2], Hd[3];
} Momenta;

static void momenta(const Chain *ch, Momenta *m) {
    for (int i = 0; i < 3; i++) {
        double vn = ch->v[i][0] * ch->n[i][0] + ch->v[i][1] * ch->n[i][1];
        double an = ch->a[i][0] * ch->n[i][0] + ch->a[i][1] * ch->n[i][1];
        double ndot[2] = {-ch->w[i] * ch->e[i][0], -ch->w[i] * ch->e[i][1]};
        double vndot = ch->v[i][0] * ndot[0] + ch->v[i][1] * ndot[1];
        for (int k = 0; k < 2; k++) {
            m->P[i][k] = M[i] * ch->v[i][k] + MU[i] * vn * ch->n[i][k];
            m->Pd[i][k] = M[i] * ch->a[i][k] + MU[i] * ((an + vndot) * ch->n[i][k] + vn * ndot[k]);
        }
        m->Hd[i] = JA[i] * ch->wd[i];
    }
}

/* The chain, its momenta and its loads at joint accelerations qdd and head accelerations u3. */
static void evaluate(const double *state, const double q[2], const double qd[2],
                     const double qdd[2], const double u3[3], Chain *ch, Momenta *m, Loads *ld) {
    chain(state, q, qd, qdd, u3, ch);
    momenta(ch, m);
    loads(ch, ld);
}

/* The momentum and angular momentum equations at head accelerations u3. */
static void residual(const double *state, const double q[2], const double qd[2],
                     const double qdd[2], const double u3[3], double r[3]) {
    Chain ch;
    Momenta m;
    Loads ld;
    evaluate(state, q, qd, qdd, u3, &ch, &m, &ld);
    r[0] = m.Pd[0][0] + m.Pd[1][0] + m.Pd[2][0] - ld.force[0];
    r[1] = m.Pd[0][1] + m.Pd[1][1] + m.Pd[2][1] - ld.force[1];
    double moment = 0.0;
    for (int i = 0; i < 3; i++)
        moment += cross2(ch.c[i], m.Pd[i]) + cross2(ch.v[i], m.P[i]) + m.Hd[i];
    r[2] = moment - ld.moment;
}

/* Solve the 3x3 system a x = b by Gaussian elimination with partial pivoting. */
static void solve3(double a[3][3], double b[3], double x[3]) {
    int p[3] = {0, 1, 2};
    for (int c = 0; c < 3; c++) {
        int best = c;
        for (int r = c + 1; r < 3; r++)
            if (fabs(a[p[r]][c]) > fabs(a[p[best]][c])) best = r;
        int t = p[c];
        p[c] = p[best];
        p[best] = t;
        for (int r = c + 1; r < 3; r++) {
            double f = a[p[r]][c] / a[p[c]][c];
            for (int k = c; k < 3; k++) a[p[r]][k] -= f * a[p[c]][k];
            b[p[r]] -= f * b[p[c]];
        }
    }
    for (int c = 2; c >= 0; c--) {
        double s = b[p[c]];
        for (int k = c + 1; k < 3; k++) s -= a[p[c]][k] * x[k];
        x[c] = s / a[p[c]][c];
    }
}

/* Affine in the head's accelerations: solve A u = -r0. */
static void head_accelerations(const double *state, const double q[2], const double qd[2],
                               const double qdd[2], double u3[3]) {
    double zero[3] = {0, 0, 0}, r0[3], a[3][3], b[3];
    residual(state, q, qd, qdd, zero, r0);
    for (int col = 0; col < 3; col++) {
        double unit[3] = {0, 0, 0}, rc[3];
        unit[col] = 1.0;
        residual(state, q, qd, qdd, unit, rc);
        for (int r = 0; r < 3; r++) a[r][col] = rc[r] - r0[r];
    }
    for (int r = 0; r < 3; r++) b[r] = -r0[r];
    solve3(a, b, u3);
}

/* tau_j = sum_{i >= j} [(c_i - j_j) x P_i' + v_i x P_i + H_i'] - the external moments about
 * j_j on the links i >= j (section 4), at joint accelerations qdd. */
static void joint_torques(const double *state, const double q[2], const double qd[2],
                          const double qdd[2], double tau[2]) {
    double u3[3];
    head_accelerations(state, q, qd, qdd, u3);
    Chain ch;
    Momenta m;
    Loads ld;
    evaluate(state, q, qd, qdd, u3, &ch, &m, &ld);
    for (int j = 0; j < 2; j++) {
        const double *about = ch.joint[j];
        double inertial = 0.0, external = 0.0;
        for (int i = j + 1; i < 3; i++) {
            double rel[2] = {ch.c[i][0] - about[0], ch.c[i][1] - about[1]};
            inertial += cross2(rel, m.Pd[i]) + cross2(ch.v[i], m.P[i]) + m.Hd[i];
            for (int s = 0; s < 4; s++) {
                double rp[2] = {ld.p[i][s][0] - about[0], ld.p[i][s][1] - about[1]};
                external += cross2(rp, ld.f[i][s]);
            }
        }
        double rt[2] = {ch.tip[0] - about[0], ch.tip[1] - about[1]};
        external += cross2(rt, ld.flh);
        tau[j] = inertial - external;
    }
}

/* Section 3, step 5: the accelerations nearest the demand (in the metric of B) whose torques
 * lie in the motor's bands, by trying each joint free, at its top or at its bottom. Returns
 * which joints are held (bit j). */
static int torque_limited(const double *state, const double q[2], const double qd[2],
                          const double demand[2], double qdd[2]) {
    double lo[2], hi[2], tau_d[2];
    for (int j = 0; j < 2; j++) {
        double w = qd[j] / W_MAX;
        lo[j] = -TAU_STALL * (1.0 + w);
        hi[j] = TAU_STALL * (1.0 - w);
        if (TAU_MAX > 0.0) {
            lo[j] = fmin(fmax(lo[j], -TAU_MAX), TAU_MAX);
            hi[j] = fmin(fmax(hi[j], -TAU_MAX), TAU_MAX);
        }
    }
    joint_torques(state, q, qd, demand, tau_d);
    if (tau_d[0] >= lo[0] && tau_d[0] <= hi[0] && tau_d[1] >= lo[1] && tau_d[1] <= hi[1]) {
        qdd[0] = demand[0];
        qdd[1] = demand[1];
        return 0;
    }
    double B[2][2];
    for (int j = 0; j < 2; j++) {
        double dj[2] = {demand[0], demand[1]}, tj[2];
        dj[j] += 1.0;
        joint_torques(state, q, qd, dj, tj);
        B[0][j] = tj[0] - tau_d[0];
        B[1][j] = tj[1] - tau_d[1];
    }
    /* case[j]: 0 free, 1 top, 2 bottom. */
    double best_miss = INFINITY;
    int best_held = 0;
    double scale = 1.0 + fabs(tau_d[0]) + fabs(tau_d[1]);
    for (int a = 0; a < 3; a++) {
        for (int b = 0; b < 3; b++) {
            if (a == 0 && b == 0) continue;
            int cs[2] = {a, b};
            double delta[2] = {0, 0};
            double edge[2];
            for (int j = 0; j < 2; j++) edge[j] = cs[j] == 1 ? hi[j] : lo[j];
            if (a != 0 && b != 0) {
                double det = B[0][0] * B[1][1] - B[0][1] * B[1][0];
                double r0 = edge[0] - tau_d[0], r1 = edge[1] - tau_d[1];
                delta[0] = (B[1][1] * r0 - B[0][1] * r1) / det;
                delta[1] = (B[0][0] * r1 - B[1][0] * r0) / det;
            } else {
                int j = a != 0 ? 0 : 1;
                delta[j] = (edge[j] - tau_d[j]) / B[j][j];
            }
            double tau[2] = {tau_d[0] + B[0][0] * delta[0] + B[0][1] * delta[1],
                             tau_d[1] + B[1][0] * delta[0] + B[1][1] * delta[1]};
            double miss = 0.0;
            for (int j = 0; j < 2; j++) {
                double m;
                if (cs[j] == 0) {
                    m = fmax(lo[j] - tau[j], tau[j] - hi[j]);
                } else if (cs[j] == 1) {
                    m = delta[j];
                } else {
                    m = -delta[j];
                }
                if (m > miss) miss = m;
            }
            if (miss < best_miss) {
                best_miss = miss;
                qdd[0] = demand[0] + delta[0];
                qdd[1] = demand[1] + delta[1];
                best_held = (a != 0 ? 1 : 0) | (b != 0 ? 2 : 0);
            }
            if (miss <= 1e-12 * scale) return best_held;
        }
    }
    return best_held;
}

/* d/dt of (x, y, psi, x', y', psi', q1, q2, q1', q2', theta, b); returns the joints held. */
static int derivative(const double *state, double *out) {
    const double *q = state + 6, *qd = state + 8;
    double theta = state[10], bias = state[11];
    double bias_rate = (B_CMD - bias) / TAU_B;
    double bias_acc = -bias_rate / TAU_B;
    double omega = 2.0 * M_PI * F_HZ;
    /* The command of the dead time ago (section 3, step 2). */
    double qc[2], qc_rate[2], qc_acc[2], demand[2], qdd[2], u3[3];
    commands(theta - omega * T_DEAD, bias - T_DEAD * bias_rate,
             bias_rate * (1.0 + T_DEAD / TAU_B), bias_acc, qc, qc_rate, qc_acc);
    for (int j = 0; j < 2; j++) {
        double t = tanh((qc[j] - q[j]) / (TAU_S * W_MAX));
        demand[j] = ((1.0 - t * t) * (qc_rate[j] - qd[j]) + (W_MAX * t - qd[j])) / TAU_S;
    }
    int held = torque_limited(state, q, qd, demand, qdd);
    head_accelerations(state, q, qd, qdd, u3);
    for (int k = 0; k < 3; k++) {
        out[k] = state[3 + k];
        out[3 + k] = u3[k];
    }
    out[6] = qd[0];
    out[7] = qd[1];
    out[8] = qdd[0];
    out[9] = qdd[1];
    out[10] = omega;
    out[11] = bias_rate;
    return held;
}

/* One RK4 step; returns whether its stages disagree on the joints held. */
static int rk4(double *state, double dt) {
    double k1[12], k2[12], k3[12], k4[12], s[12];
    int h1 = derivative(state, k1);
    for (int i = 0; i < 12; i++) s[i] = state[i] + 0.5 * dt * k1[i];
    int h2 = derivative(s, k2);
    for (int i = 0; i < 12; i++) s[i] = state[i] + 0.5 * dt * k2[i];
    int h3 = derivative(s, k3);
    for (int i = 0; i < 12; i++) s[i] = state[i] + dt * k3[i];
    int h4 = derivative(s, k4);
    for (int i = 0; i < 12; i++) state[i] += dt / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    return h2 != h1 || h3 != h1 || h4 != h1;
}

/* Section 6: a step whose stages disagree on the joints held is taken again as 8 steps. */
static void step(double *state, double dt) {
    double saved[12];
    memcpy(saved, state, sizeof saved);
    if (!rk4(state, dt)) return;
    memcpy(state, saved, sizeof saved);
    for (int i = 0; i < 8; i++) rk4(state, dt / 8);
}

static void frame(double t, const double *state) {
    double zero2[2] = {0, 0}, zero3[3] = {0, 0, 0};
    Chain ch;
    chain(state, state + 6, zero2, zero2, zero3, &ch);
    double nose[2] = {ch.c[0][0] + L[0] / 2 * ch.e[0][0], ch.c[0][1] + L[0] / 2 * ch.e[0][1]};
    printf("f %.9f %.9f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", t, nose[0], nose[1],
           ch.joint[0][0], ch.joint[0][1], ch.joint[1][0], ch.joint[1][1], ch.tip[0], ch.tip[1]);
}

static void fail(const char *what, int line) {
    fprintf(stderr, "fish_swim: input line %d: %s\n", line, what);
    exit(2);
}

int main(void) {
    double state[12] = {0};
    double dt = 1e-3;
    int frame_every = 1;
    char word[16];
    int line = 0;
    /* The ticks, read whole first. */
    size_t n = 0, cap = 1024;
    double(*ticks)[4] = malloc(cap * sizeof *ticks);
    while (scanf("%15s", word) == 1) {
        line++;
        if (!strcmp(word, "fish")) {
            if (scanf("%lf %lf %lf %lf %lf %lf %lf %lf", &CN, &CT, &CA, &CL, &TAU_S, &W_MAX,
                      &TAU_STALL, &T_DEAD) != 8)
                fail("fish needs CN CT CA CL TAU_S W_MAX TAU_STALL T_DEAD", line);
        } else if (!strcmp(word, "limit")) {
            if (scanf("%lf", &TAU_MAX) != 1 || TAU_MAX <= 0) fail("limit needs TAU_MAX > 0", line);
        } else if (!strcmp(word, "gait")) {
            if (scanf("%lf %lf", &LAMBDA, &R_ENV) != 2) fail("gait needs LAMBDA R", line);
        } else if (!strcmp(word, "start")) {
            if (scanf("%lf %lf %lf", &state[0], &state[1], &state[2]) != 3)
                fail("start needs X Y PSI", line);
        } else if (!strcmp(word, "step")) {
            if (scanf("%lf %d", &dt, &frame_every) != 2 || dt <= 0 || frame_every < 1)
                fail("step needs DT > 0 and FRAME_EVERY >= 1", line);
        } else if (!strcmp(word, "tick")) {
            if (n == cap) ticks = realloc(ticks, (cap *= 2) * sizeof *ticks);
            if (scanf("%lf %lf %lf %lf", &ticks[n][0], &ticks[n][1], &ticks[n][2],
                      &ticks[n][3]) != 4)
                fail("tick needs T F A_T B_CMD", line);
            n++;
        } else {
            fail("unknown item (fish, gait, start, step, tick)", line);
        }
    }
    if (n < 2) fail("at least two ticks are needed", line);
    for (size_t i = 0; i < n; i++)
        if (ticks[i][0] <= (i ? ticks[i - 1][0] : 0.0)) fail("the ticks' times must rise from 0", line);
    Q_MAX = 60.0 * M_PI / 180.0;
    BL = L[0] + L[1] + L[2];
    X_TAIL = (L[1] + L[2]) / BL;
    M_LH = M_PI / 4.0 * RHO * FIN_SPAN * FIN_SPAN;
    for (int i = 0; i < 3; i++) {
        MU[i] = CA * M_PI / 4.0 * RHO * D[i] * D[i] * L[i];
        JA[i] = M[i] * L[i] * L[i] / 12.0 + MU[i] * L[i] * L[i] / 12.0;
    }
    /* From rest at t = 0: each tick's gait is swum up to its time, where the tick is reported
     * (as a run's recording logs the tick that ends a control period). */
    long k = 0;
    frame(0.0, state);
    for (size_t i = 0; i < n; i++) {
        F_HZ = ticks[i][1];
        A_T = ticks[i][2];
        B_CMD = ticks[i][3];
        long until = lround(ticks[i][0] / dt);
        for (; k < until; k++) {
            step(state, dt);
            for (int j = 0; j < 12; j++)
                if (!isfinite(state[j])) {
                    fprintf(stderr, "fish_swim: the state stopped being finite at t = %.4f s\n",
                            k * dt);
                    return 1;
                }
            if ((k + 1) % frame_every == 0) frame((k + 1) * dt, state);
        }
        double qc[2], rate[2], acc[2];
        commands(state[10], state[11], 0.0, 0.0, qc, rate, acc);
        printf("c %.9f %.12f %.12f\n", ticks[i][0], qc[0], qc[1]);
    }
    free(ticks);
    return 0;
}
