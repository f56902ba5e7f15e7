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

With `--servo torque` it implements section 3's torque-limited servo instead of the lag: the
joint rates as states, the dead time, the demand, the motor's speed-torque band, and the joint
torques of section 4 (from their formula, link by link) with the joints held at the band's edge.

    python3 benches/reference/fish_model.py [--duration S] [--dt S] [--frequency HZ]
        [--amplitude BL] [--servo lag|torque] [--stall-torque NM] [--max-torque NM]
        [--dead-time S] [--json]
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
TAU_STALL, T_DEAD = 1.11, 0.0115
TAU_MAX = None  # the driver's limit either way; None: none (the bare speed-torque line)
Q_MAX = math.radians(60.0)
TAU_B = 0.5
F_HZ, A_T, LAMBDA, R_ENV = 1.0, 0.10, 1.0, 0.0868
BL = L.sum()
MU = math.pi / 4.0 * RHO * D**2 * L  # added mass, sideways only
JA = J + MU * L**2 / 12.0  # augmented yaw inertia
M_LH = math.pi / 4.0 * RHO * FIN_SPAN**2
SEGMENT_OFFSETS = np.array([3.0, 1.0, -1.0, -3.0]) / 8.0  # segment midpoints along e_i, in l_i
SERVO = "lag"  # or "torque", from the command line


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
    return e, n, c, v, a, w, wd, tip, tip_v, (j1[0], j2[0])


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
    return force + flh, moment + cross(tip, flh), flh, (p, f)


def momenta(state, q, qd, qdd, u3):
    """The chain at head accelerations u3, with each link's P_i, P_i' and H_i' (section 4)."""
    x, y, psi, vx, vy, wpsi = state[:6]
    e, n, c, v, a, w, wd, tip, tip_v, joints = chain(
        np.array([x, y]), psi, q, np.array([vx, vy]), wpsi, qd, u3[:2], u3[2], qdd
    )
    vn = np.sum(v * n, axis=1)
    an = np.sum(a * n, axis=1)
    ndot = -w[:, None] * e
    vndot = np.sum(v * ndot, axis=1)
    P = M[:, None] * v + (MU * vn)[:, None] * n
    Pd = M[:, None] * a + MU[:, None] * ((an + vndot)[:, None] * n + vn[:, None] * ndot)
    Hd = JA * wd
    return (e, n, c, v, w, tip, tip_v, joints), (P, Pd, Hd)


def residual(state, q, qd, qdd, u3):
    """The momentum and angular momentum equations (section 4) at head accelerations u3."""
    (e, n, c, v, w, tip, tip_v, _), (P, Pd, Hd) = momenta(state, q, qd, qdd, u3)
    force, moment, _, _ = loads(e, n, c, v, w, tip, tip_v)
    r_force = Pd.sum(axis=0) - force
    r_moment = np.sum(cross(c, Pd) + cross(v, P) + Hd) - moment
    return np.array([r_force[0], r_force[1], r_moment])


def joint_torques(state, q, qd, qdd, u3):
    """tau_j = sum_{i >= j} [(c_i - j_j) x P_i' + v_i x P_i + H_i'] - the external moments about
    j_j on the links i >= j (section 4)."""
    (e, n, c, v, w, tip, tip_v, joints), (P, Pd, Hd) = momenta(state, q, qd, qdd, u3)
    _, _, flh, (p, f) = loads(e, n, c, v, w, tip, tip_v)
    out = np.zeros(2)
    for j, about in enumerate(joints):
        links = range(j + 1, 3)
        inertial = sum(cross(c[i] - about, Pd[i]) + cross(v[i], P[i]) + Hd[i] for i in links)
        external = sum(cross(p[i] - about, f[i]).sum() for i in links) + cross(tip - about, flh)
        out[j] = inertial - external
    return out


def head_accelerations(state, q, qd, qdd):
    """Affine in the head's accelerations: solve A u = -r0."""
    r0 = residual(state, q, qd, qdd, np.zeros(3))
    A = np.column_stack([residual(state, q, qd, qdd, col) - r0 for col in np.eye(3)])
    return np.linalg.solve(A, -r0)


def torque_limited(state, q, qd, demand):
    """Section 3, step 5: the accelerations nearest the demand (in the metric of B) whose torques
    lie in the motor's bands, by trying each joint free, at its top or at its bottom."""
    w = qd / W_MAX
    lo, hi = -TAU_STALL * (1.0 + w), TAU_STALL * (1.0 - w)
    if TAU_MAX is not None:
        lo, hi = np.clip(lo, -TAU_MAX, TAU_MAX), np.clip(hi, -TAU_MAX, TAU_MAX)
    tau_d = joint_torques(state, q, qd, demand, head_accelerations(state, q, qd, demand))
    if np.all((tau_d >= lo) & (tau_d <= hi)):
        return demand, (False, False)
    B = np.zeros((2, 2))
    for j in range(2):
        dj = demand + np.eye(2)[j]
        B[:, j] = joint_torques(state, q, qd, dj, head_accelerations(state, q, qd, dj)) - tau_d
    best = None
    for case in [(a, b) for a in ("free", "top", "bottom") for b in ("free", "top", "bottom")]:
        if case == ("free", "free"):
            continue
        held = [j for j in range(2) if case[j] != "free"]
        edge = np.array([hi[j] if case[j] == "top" else lo[j] for j in held])
        delta = np.zeros(2)
        delta[held] = np.linalg.solve(B[np.ix_(held, held)], edge - tau_d[held])
        tau = tau_d + B @ delta
        miss = 0.0
        for j in range(2):
            if case[j] == "free":
                miss = max(miss, lo[j] - tau[j], tau[j] - hi[j])
            elif case[j] == "top":
                miss = max(miss, delta[j])
            else:
                miss = max(miss, -delta[j])
        if best is None or miss < best[0]:
            best = (miss, demand + delta, (case[0] != "free", case[1] != "free"))
        if miss <= 1e-12 * (1.0 + np.abs(tau_d).sum()):
            break
    return best[1], best[2]


def derivative(state):
    """d/dt of (x, y, psi, x', y', psi', q1, q2, q1', q2', theta, b)."""
    return derivative_and_held(state)[0]


def derivative_and_held(state):
    """The derivative, and which joints the torque-limited servo holds at an edge."""
    q = state[6:8]
    theta, bias = state[10], state[11]
    bias_rate = (0.0 - bias) / TAU_B
    bias_acc = -bias_rate / TAU_B
    out = np.zeros(12)
    held = (False, False)
    if SERVO == "lag":
        qc, qc_rate, _ = commands(theta, bias, bias_rate, bias_acc)
        z = (qc - q) / (TAU_S * W_MAX)
        t = np.tanh(z)
        qd = W_MAX * t
        qdd = (1.0 - t * t) * (qc_rate - qd) / TAU_S
    else:
        # The command of the dead time ago (section 3, step 2).
        omega = 2.0 * math.pi * F_HZ
        qc, qc_rate, _ = commands(
            theta - omega * T_DEAD,
            bias - T_DEAD * bias_rate,
            bias_rate * (1.0 + T_DEAD / TAU_B),
            bias_acc,
        )
        qd = state[8:10]
        t = np.tanh((qc - q) / (TAU_S * W_MAX))
        demand = ((1.0 - t * t) * (qc_rate - qd) + (W_MAX * t - qd)) / TAU_S
        qdd, held = torque_limited(state, q, qd, demand)
    u3 = head_accelerations(state, q, qd, qdd)
    out[0:3] = state[3:6]
    out[3:6] = u3
    out[6:8] = qd
    out[8:10] = qdd
    out[10] = 2.0 * math.pi * F_HZ
    out[11] = bias_rate
    return out, held


def rk4(state, dt_s):
    """One RK4 step, and whether its stages disagree on the joints held."""
    k1, h1 = derivative_and_held(state)
    k2, h2 = derivative_and_held(state + 0.5 * dt_s * k1)
    k3, h3 = derivative_and_held(state + 0.5 * dt_s * k2)
    k4, h4 = derivative_and_held(state + dt_s * k3)
    changed = h2 != h1 or h3 != h1 or h4 != h1
    return state + dt_s / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4), changed


def step(state, dt_s):
    """Section 6: a step whose stages disagree on the joints held is taken again as 8 steps."""
    nxt, changed = rk4(state, dt_s)
    if not changed:
        return nxt
    for _ in range(8):
        state, _ = rk4(state, dt_s / 8)
    return state


def centre_of_mass(state):
    x, y, psi, vx, vy, wpsi = state[:6]
    _, _, c, _, _, _, _, _, _, _ = chain(
        np.array([x, y]), psi, state[6:8], np.zeros(2), 0.0, np.zeros(2), np.zeros(2), 0.0,
        np.zeros(2),
    )
    return (M[:, None] * c).sum(axis=0) / M.sum()


def run(duration_s: float, dt_s: float):
    """From rest to `duration_s`: the speed over the last 5 full periods (the report window)."""
    state = np.zeros(12)
    steps = int(round(duration_s / dt_s))
    period = 1.0 / F_HZ
    crossings = {}
    prev_t, prev_c = 0.0, centre_of_mass(state)
    for i in range(steps):
        state = step(state, dt_s)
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
    global SERVO, F_HZ, TAU_STALL, T_DEAD, TAU_MAX, A_T, C1, C2
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=40.0)
    ap.add_argument("--dt", type=float, default=0.01)
    ap.add_argument("--frequency", type=float, default=F_HZ)
    ap.add_argument("--amplitude", type=float, default=A_T, help="tail amplitude, BL")
    ap.add_argument("--servo", choices=["lag", "torque"], default="lag")
    ap.add_argument("--stall-torque", type=float, default=TAU_STALL)
    ap.add_argument("--dead-time", type=float, default=T_DEAD)
    ap.add_argument("--max-torque", type=float, default=None,
                    help="the driver's torque limit either way, N m (default: none)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    SERVO, F_HZ = args.servo, args.frequency
    TAU_STALL, T_DEAD, TAU_MAX = args.stall_torque, args.dead_time, args.max_torque
    A_T = args.amplitude
    C1 = A_T / (X_TAIL + R_ENV * X_TAIL**2)
    C2 = R_ENV * C1
    started = time.perf_counter()
    out = run(args.duration, args.dt)
    out["wall_s"] = time.perf_counter() - started
    out["simulated_s"] = args.duration
    out["dt_s"] = args.dt
    out["servo"] = args.servo
    out["frequency_hz"] = args.frequency
    if args.json:
        print(json.dumps(out))
    else:
        print(
            f"NumPy reference: U {out['speed_m_s']:.6f} m/s over {out['window_s']} s; "
            f"{args.duration} s at dt {args.dt} s in {out['wall_s']:.1f} s"
        )


if __name__ == "__main__":
    main()
