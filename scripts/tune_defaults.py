"""How the default gains were found: a random search on the paper's Scenario I.

Each sample draws channel poles for one controller, simulates Scenario I (angles -1 rad,
x = y = z = 1 m -> 0; preset "paper"; coupled model; RK4, 1 ms; continuous control) and scores it
by the largest ratio of its 2 % settling time to the paper's Table 2 SMC-BS value, adding 10 when
x, y or z overshoot. It prints the best samples; the defaults are the best one, rounded.

Run: ``python scripts/tune_defaults.py smc-bs --samples 250 --seed 1``.

Six controllers' defaults came from this search; LQR's weights (Bryson's rule) and PD's poles
were set by a design rule that saw no scenario. ``quadtrack.controllers.DEFAULTS_TUNED_ON``
records which, and every leaderboard says so: its Scenario I tables are in-sample for the six.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

import quadtrack as qt
from quadtrack.controllers import make
from quadtrack.metrics import step_info

PAPER_SMC_BS = {"roll": 3.7, "pitch": 3.8, "yaw": 4.5, "x": 4.2, "y": 3.0, "z": 3.5}
INDEX = {"roll": 0, "pitch": 2, "yaw": 4, "x": 8, "y": 10, "z": 6}


SEARCHED = ("smc-bs", "backstepping", "pid", "sta-smc", "ntsmc", "geometric")


def sample(name: str, rng: np.random.Generator) -> dict[str, float]:
    """Gains of one random sample (poles drawn per channel)."""
    u = rng.uniform
    if name == "smc-bs":
        aa, la, ay, ly, az, lz = u(2, 12), u(4, 30), u(1.5, 6), u(2, 15), u(1, 5), u(1, 10)
        ap, lp, ks = u(0.5, 3), u(0.5, 6), u(0.1, 2)
        return dict(alpha_phi=aa, alpha_theta=aa, k1=ks, k2=la, k3=ks, k4=la, alpha_psi=ay, k5=ks,
                    k6=ly, alpha_z=az, k7=ks / 2, k8=lz, alpha_x=ap, alpha_y=ap, k9=0.3 * ks,
                    k10=lp, k11=0.3 * ks, k12=lp)  # fmt: skip
    if name == "backstepping":
        aa, ab, ya, yb, za, zb, pa, pb = (*u(2, 14, 2), *u(1, 8, 2), *u(1, 6, 2), *u(0.3, 4, 2))
        return dict(a1=aa, a2=ab, a3=aa, a4=ab, a5=ya, a6=yb, a7=za, a8=zb, a9=pa, a10=pb,
                    a11=pa, a12=pb)  # fmt: skip
    if name == "pid":
        wa, za_, wy, wz, wp, zp = u(3, 15), u(0.6, 1.2), u(2, 8), u(1, 5), u(0.4, 2.5), u(0.7, 1.3)
        return dict(kp_att=wa**2, kd_att=2 * za_ * wa, ki_att=u(0, 0.3) * wa**2, kp_yaw=wy**2,
                    kd_yaw=2 * wy, kp_z=wz**2, kd_z=2 * wz, ki_z=u(0, 0.3) * wz**2, kp_xy=wp**2,
                    kd_xy=2 * zp * wp, ki_xy=u(0, 0.2) * wp**2, max_tilt_deg=u(20, 50))  # fmt: skip
    if name == "sta-smc":
        # Super-twisting: alpha per loop, k1 and k2 drawn as k2 = L-multiple, k1 from k2.
        k2a, k2y, k2z, k2p = u(5, 80), u(2, 30), u(1, 20), u(0.05, 2)
        return dict(alpha_att=u(4, 14), alpha_yaw=u(2, 6), alpha_z=u(2, 6), alpha_xy=u(0.8, 3),
                    k2_att=k2a, k1_att=u(1, 3) * k2a**0.5, k2_yaw=k2y, k1_yaw=u(1, 3) * k2y**0.5,
                    k2_z=k2z, k1_z=u(1, 3) * k2z**0.5, k2_xy=k2p,
                    k1_xy=u(1, 4) * k2p**0.5)  # fmt: skip
    if name == "ntsmc":
        # Terminal surface: beta log-uniform per loop, switching and proportional reaching gains.
        lg = lambda lo, hi: float(np.exp(u(np.log(lo), np.log(hi))))  # noqa: E731
        return dict(beta_att=lg(0.03, 0.5), beta_yaw=lg(0.1, 2), beta_z=lg(0.1, 2),
                    beta_xy=lg(0.2, 3), k_att=lg(1, 20), k_yaw=lg(0.5, 5), k_z=lg(0.5, 5),
                    k_xy=lg(0.1, 2), lam_att=lg(10, 200), lam_yaw=lg(2, 30), lam_z=lg(2, 30),
                    lam_xy=lg(0.5, 10), power=u(1.2, 1.8))  # fmt: skip
    if name == "geometric":
        # PD poles per loop: natural frequency and damping ratio.
        wa, za_, wy, zy = u(6, 20), u(0.7, 1.3), u(2, 8), u(0.7, 1.3)
        wz, zz, wp, zp = u(1.5, 6), u(0.7, 1.3), u(0.8, 3), u(0.8, 1.4)
        return dict(kr_att=wa**2, komega_att=2 * za_ * wa, kr_yaw=wy**2, komega_yaw=2 * zy * wy,
                    kx_z=wz**2, kv_z=2 * zz * wz, kx_xy=wp**2, kv_xy=2 * zp * wp)  # fmt: skip
    raise SystemExit(f"no search space for {name!r}; choose one of {', '.join(SEARCHED)}")


def score(name: str, gains: dict[str, Any]) -> tuple[float, dict[str, tuple[float | None, float]]]:
    """Objective of one gain set on Scenario I, and its per-signal (settling, overshoot)."""
    x0 = np.zeros(12)
    x0[[0, 2, 4]] = -1.0
    x0[[6, 8, 10]] = 1.0
    r = qt.simulate(make(name, gains), params=qt.QuadrotorParams.preset("paper"),
                    initial_state=x0, duration=15.0, record_every=10)  # fmt: skip
    if r.statuses() != [qt.Status.COMPLETED]:
        return float("inf"), {}
    table = {}
    for signal, i in INDEX.items():
        info = step_info(r.t, r.state[:, i], y_initial=x0[i], y_final=0.0)
        table[signal] = (info.settling_time_s, info.overshoot_pct)
    ratio = max((table[s][0] or 99.0) / PAPER_SMC_BS[s] for s in PAPER_SMC_BS)
    overshoot = any(table[s][1] > 0.0 for s in ("x", "y", "z"))
    return ratio + (10.0 if overshoot else 0.0), table


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("controller", choices=SEARCHED)
    parser.add_argument("--samples", type=int, default=250)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    results = []
    for _ in range(args.samples):
        gains = sample(args.controller, rng)
        value, table = score(args.controller, gains)
        results.append((value, gains, table))
    results.sort(key=lambda item: item[0])
    for value, gains, table in results[:3]:
        print(f"{value:.3f}", {k: round(float(v), 3) for k, v in gains.items()})
        print("   ", table)


if __name__ == "__main__":
    main()
