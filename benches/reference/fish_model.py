#!/usr/bin/env python3
"""An independent implementation of docs/model.md in NumPy, for two checks of robofish:

* correctness: the same equations written again from the page (not from robofish's code) give
  the same speed `U` at the same step;
* speed: how many simulated seconds a second each gives, measured in the same run
  (`benches/reference/compare.sh`).

It implements the straight run of the Lighthill gait from rest (sections 1 to 6): the chord
fit by safeguarded Newton, the soft start, the saturating servo lag, the fluid-augmented chain
dynamics (a 3x3 solve), resistive drag on four segments a link and Lighthill's tail force, RK4
at a fixed step, and the report window's speed. The command's time derivatives are taken by
central differences in the phase (not in jet arithmetic as robofish does): an independent route
to the same numbers.

    python3 benches/reference/fish_model.py [--duration S] [--dt S] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

# docs/model.md section 7: the prototype.
L = np.array([0.27, 0.22, 0.25])
M = np.array([2.2, 1.6, 0.7])
D = np.array([0.14, 0.12, 0.10])
J = M * L**2 / 12.0
FIN_SPAN = 0.20
RHO, CT, CN = 1000.0, 0.03, 1.5
TAU_S, W_MAX = 0.02, 5.24
Q_MAX = math.radians(60.0)
TAU_B = 0.5
F_HZ, A_T, LAMBDA, R_ENV = 1.0, 0.10, 1.0, 0.0868
BL = L.sum()
MU = math.pi / 4.0 * RHO * D**2 * L  # added mass, sideways only
JA = J + MU * L**2 / 12.0  # augmented yaw inertia
M_LH = math.pi / 4.0 * RHO * FIN_SPAN**2
SEGMENT_OFFSETS = np.array([3.0, 1.0, -1.0, -3.0]) / 8.0  # segment midpoints along e_i, in l_i


def soft_start(theta: float) -> float:
    u = min(max(theta / (4.0 * math.pi), 0.0), 1.0)
    return 10 * u**3 - 15 * u**4 + 6 * u**5


# Section 2: the wave h(s) = BL A(s / BL) sin(k s - theta), A(x) = c1 x + c2 x^2.
X_TAIL = (L[1] + L[2]) / BL
C1 = A_T / (X_TAIL + R_ENV * X_TAIL**2)
C2 = R_ENV * C1
K = 2.0 * math.pi / LAMBDA


def h(s: float, theta: float, scale: float) -> float:
    x = s / BL
    return scale * BL * (C1 * x + C2 * x * x) * math.sin(K * s - theta)


def dh(s: float, theta: float, scale: float) -> float:
    x = s / BL
    env = BL * (C1 * x + C2 * x * x)
    denv = C1 + 2.0 * C2 * x
    return scale * (denv * math.sin(K * s - theta) + env * K * math.cos(K * s - theta))


def chord(s_from: float, h_from: float, length: float, theta: float, scale: float) -> float:
    """The root of (s - s_from)^2 + (h(s) - h_from)^2 = length^2 in (s_from, s_from + length]."""
    lo, hi = s_from, s_from + length
    s = hi
    for _ in range(100):
        g = (s - s_from) ** 2 + (h(s, theta, scale) - h_from) ** 2 - length**2
        if g < 0.0:
            lo = s
        else:
            hi = s
        dg = 2.0 * ((s - s_from) + (h(s, theta, scale) - h_from) * dh(s, theta, scale))
        nxt = s - g / dg if dg != 0.0 else 0.5 * (lo + hi)
        if not (lo < nxt < hi):
            nxt = 0.5 * (lo + hi)
        if abs(nxt - s) < 1e-13 or hi - lo < 1e-13:
            return nxt
        s = nxt
    return s


def fit(theta: float) -> tuple[float, float]:
    """The chord fit's joint angles (no bias) at phase theta, with the soft start."""
    scale = soft_start(theta)
    s1 = chord(0.0, 0.0, L[1], theta, scale)
    h1 = h(s1, theta, scale)
    s2 = chord(s1, h1, L[2], theta, scale)
    h2 = h(s2, theta, scale)
    b1 = math.atan2(h1, s1)
    b2 = math.atan2(h2 - h1, s2 - s1)
    return -b1, -(b2 - b1)


def commands(theta: float, bias: float, bias_rate: float, bias_acc: float):
    """q_c, q_c' and q_c'' from central differences in the phase (theta'' = 0)."""
    eps = 1e-4
    omega = 2.0 * math.pi * F_HZ
    q0 = np.array(fit(theta))
    qp = np.array(fit(theta + eps))
    qm = np.array(fit(theta - eps))
    dq = (qp - qm) / (2 * eps)
    ddq = (qp - 2 * q0 + qm) / eps**2
    q = q0 - bias
    rate = dq * omega - bias_rate
    acc = ddq * omega**2 - bias_acc
    clamped = np.abs(q) > Q_MAX
    q = np.where(clamped, np.copysign(Q_MAX, q), q)
    rate = np.where(clamped, 0.0, rate)
    acc = np.where(clamped, 0.0, acc)
    return q, rate, acc


def cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def perp(v):
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


def chain(pos, psi, q, vel, w_psi, qd, acc, w_psi_dot, qdd):
    """Positions, velocities and accelerations of the link centres (section 1)."""
    phi = psi + np.array([0.0, q[0], q[0] + q[1]])
    w = w_psi + np.array([0.0, qd[0], qd[0] + qd[1]])
    wd = w_psi_dot + np.array([0.0, qdd[0], qdd[0] + qdd[1]])
    e = np.stack([np.cos(phi), np.sin(phi)], axis=-1)
    n = perp(e)
    c = np.zeros((3, 2))
    v = np.zeros((3, 2))
    a = np.zeros((3, 2))
    c[0], v[0], a[0] = pos, vel, acc

    def behind(p, pv, pa, d, i):
        return (p - d * e[i], pv - d * w[i] * n[i], pa - d * (wd[i] * n[i] - w[i] ** 2 * e[i]))

    j1 = behind(c[0], v[0], a[0], L[0] / 2, 0)
    c[1], v[1], a[1] = behind(*j1, L[1] / 2, 1)
    j2 = behind(*j1, L[1], 1)
    c[2], v[2], a[2] = behind(*j2, L[2] / 2, 2)
    tip, tip_v, _ = behind(*j2, L[2], 2)
    return e, n, c, v, a, w, wd, tip, tip_v


def loads(e, n, c, v, w, tip, tip_v):
    """Drag on four segments of each link and Lighthill's force at the tail tip (section 5)."""
    p = c[:, None, :] + (SEGMENT_OFFSETS[None, :, None] * L[:, None, None]) * e[:, None, :]
    vp = v[:, None, :] + w[:, None, None] * perp(p - c[:, None, :])
    u = np.sum(vp * e[:, None, :], axis=-1)
    wn = np.sum(vp * n[:, None, :], axis=-1)
    ft = -0.5 * RHO * CT * (2 * D * L / 4)[:, None] * np.abs(u) * u
    fn = -0.5 * RHO * CN * (D * L / 4)[:, None] * np.abs(wn) * wn
    f = ft[..., None] * e[:, None, :] + fn[..., None] * n[:, None, :]
    force = f.sum(axis=(0, 1))
    moment = cross(p, f).sum()
    uu = tip_v @ e[2]
    ww = tip_v @ n[2]
    flh = M_LH * (ww * ww / 2.0 * e[2] - uu * ww * n[2])
    return force + flh, moment + cross(tip, flh), flh


def residual(state, q, qd, qdd, u3):
    """The momentum and angular momentum equations (section 4) at head accelerations u3."""
    x, y, psi, vx, vy, wpsi = state[:6]
    e, n, c, v, a, w, wd, tip, tip_v = chain(
        np.array([x, y]), psi, q, np.array([vx, vy]), wpsi, qd, u3[:2], u3[2], qdd
    )
    vn = np.sum(v * n, axis=1)
    an = np.sum(a * n, axis=1)
    ndot = -w[:, None] * e
    vndot = np.sum(v * ndot, axis=1)
    P = M[:, None] * v + (MU * vn)[:, None] * n
    Pd = M[:, None] * a + MU[:, None] * ((an + vndot)[:, None] * n + vn[:, None] * ndot)
    Hd = JA * wd
    force, moment, _ = loads(e, n, c, v, w, tip, tip_v)
    r_force = Pd.sum(axis=0) - force
    r_moment = np.sum(cross(c, Pd) + cross(v, P) + Hd) - moment
    return np.array([r_force[0], r_force[1], r_moment])


def derivative(state):
    """d/dt of (x, y, psi, x', y', psi', q1, q2, theta, b)."""
    q = state[6:8]
    theta, bias = state[8], state[9]
    bias_rate = (0.0 - bias) / TAU_B
    bias_acc = -bias_rate / TAU_B
    qc, qc_rate, _ = commands(theta, bias, bias_rate, bias_acc)
    z = (qc - q) / (TAU_S * W_MAX)
    t = np.tanh(z)
    qd = W_MAX * t
    qdd = (1.0 - t * t) * (qc_rate - qd) / TAU_S
    # Affine in the head's accelerations: solve A u = -r0.
    r0 = residual(state, q, qd, qdd, np.zeros(3))
    A = np.column_stack([residual(state, q, qd, qdd, col) - r0 for col in np.eye(3)])
    u3 = np.linalg.solve(A, -r0)
    out = np.zeros(10)
    out[0:3] = state[3:6]
    out[3:6] = u3
    out[6:8] = qd
    out[8] = 2.0 * math.pi * F_HZ
    out[9] = bias_rate
    return out


def centre_of_mass(state):
    x, y, psi, vx, vy, wpsi = state[:6]
    _, _, c, _, _, _, _, _, _ = chain(
        np.array([x, y]), psi, state[6:8], np.zeros(2), 0.0, np.zeros(2), np.zeros(2), 0.0,
        np.zeros(2),
    )
    return (M[:, None] * c).sum(axis=0) / M.sum()


def run(duration_s: float, dt_s: float):
    """From rest to `duration_s`: the speed over the last 5 full periods (the report window)."""
    state = np.zeros(10)
    steps = int(round(duration_s / dt_s))
    period = 1.0 / F_HZ
    crossings = {}
    prev_t, prev_c = 0.0, centre_of_mass(state)
    for i in range(steps):
        k1 = derivative(state)
        k2 = derivative(state + 0.5 * dt_s * k1)
        k3 = derivative(state + 0.5 * dt_s * k2)
        k4 = derivative(state + dt_s * k3)
        state = state + dt_s / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        t = (i + 1) * dt_s
        cm = centre_of_mass(state)
        # Period boundaries: theta through multiples of 2 pi (theta = 2 pi f t here).
        n = int(math.floor(t / period + 1e-9))
        if n >= 1 and n not in crossings and n * period > prev_t - 1e-12:
            u = (n * period - prev_t) / (t - prev_t)
            crossings[n] = prev_c + u * (cm - prev_c)
        prev_t, prev_c = t, cm
    last = max(crossings)
    first = last - 5
    speed = float(np.linalg.norm(crossings[last] - crossings[first]) / (5 * period))
    return {"speed_m_s": speed, "window_s": [first * period, last * period], "steps": steps}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=40.0)
    ap.add_argument("--dt", type=float, default=0.01)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    started = time.perf_counter()
    out = run(args.duration, args.dt)
    out["wall_s"] = time.perf_counter() - started
    out["simulated_s"] = args.duration
    out["dt_s"] = args.dt
    if args.json:
        print(json.dumps(out))
    else:
        print(
            f"NumPy reference: U {out['speed_m_s']:.6f} m/s over {out['window_s']} s; "
            f"{args.duration} s at dt {args.dt} s in {out['wall_s']:.1f} s"
        )


if __name__ == "__main__":
    main()
