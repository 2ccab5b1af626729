"""Train a hover policy with the cross-entropy method, NumPy only, on the vector environment.

A linear policy ``a = clip(W obs + c, -1, 1)`` (4 x 13 weights and 4 offsets) flies
``quadtrack/Hover-v0``. Each generation draws ``--population`` parameter vectors from a
Gaussian, flies each on ``--episodes`` environments of one vector environment (all of them in
one batch: population x episodes environments), scores each by its mean return (rewards up to
its first end), and refits the Gaussian to the best ``--elite`` fraction. The start is the zero
policy (hover thrust, no rates), which falls over from most starts.

At the end the best mean is flown from 1,000 held-out starts (another seed): success is an
episode that lasts its 5 s and ends within 0.1 m of the target. Prints one line per generation
(the learning curve) and the success rate, and draws the curve in ``--figure`` (PNG; default
``gym-hover-learning.png`` here); ``--curve FILE`` also writes it as CSV. ``--randomize
montecarlo`` (or a scenario's name or file) trains and tests on vehicles drawn from the Monte
Carlo spreads (``docs/gym.md``, domain randomisation). ``--baseline mpc`` (the default where
OSQP is installed, the ``mpc`` extra; ``none`` to skip) flies the same held-out starts with a
Python controller through rotor-speed actions (:class:`quadtrack.gym.ControllerPolicy`) and
prints its success beside the learned policy's.

Run: ``python examples/train_hover.py [--generations 80] [--population 64] [--episodes 16]``.
"""

from __future__ import annotations

import argparse
import importlib.util
import time
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np

import quadtrack.gym  # registers the environments
from quadtrack.report import style

N_OBS, N_ACT = 13, 4
N_PARAMS = N_ACT * N_OBS + N_ACT


def act(params: np.ndarray, obs: np.ndarray) -> np.ndarray:
    """Actions of each environment's own linear policy: ``params`` (n, N_PARAMS), ``obs``
    (n, 13)."""
    weights = params[:, : N_ACT * N_OBS].reshape(-1, N_ACT, N_OBS)
    actions = np.einsum("nij,nj->ni", weights, obs) + params[:, N_ACT * N_OBS :]
    return np.clip(actions, -1.0, 1.0).astype(np.float32)


def fly(
    env: gym.vector.VectorEnv, policy: Callable[[np.ndarray], np.ndarray], seed: int
) -> tuple[np.ndarray, ...]:
    """One episode of every environment, its actions ``policy(obs)``: the return up to its
    first end, whether it lasted, and its final distance to the target."""
    obs, _ = env.reset(seed=seed)
    n = env.num_envs
    total, alive = np.zeros(n), np.ones(n, dtype=bool)
    distance = np.zeros(n)
    for _ in range(env.max_steps):
        obs, reward, terminated, _, _ = env.step(policy(obs))
        total += np.where(alive, reward, 0.0)
        distance = np.where(alive, np.linalg.norm(obs[:, 0:3], axis=1), distance)
        alive &= ~terminated
    return total, alive, distance


def score_held_out(
    label: str, returns: np.ndarray, lasted: np.ndarray, distance: np.ndarray
) -> float:
    """Print the held-out episodes' success (lasted 5 s, ended within 0.1 m), return and final
    distance after ``label``; return the success rate."""
    success = float((lasted & (distance < 0.1)).mean())
    print(f"{label}: {success:.1%} success ({lasted.mean():.1%} lasted 5 s; mean return "
          f"{returns.mean():.1f}; median final distance {np.median(distance):.3f} m)")  # fmt: skip
    return success


def draw(curve: list[tuple[int, float, float, float]], path: Path, title: str) -> None:
    """The learning curve: the population's mean return per generation (the learner's colour,
    :mod:`quadtrack.report.style`) and its best candidate's (lighter, thinner) above, the
    fraction of episodes lasting their 5 s below; written as the PNG ``path``."""
    import matplotlib.pyplot as plt

    generation, mean, best, lasted = (np.array(column) for column in zip(*curve, strict=True))
    colour = style.colour("cross-entropy")
    main_line = {"color": colour, "lw": 1.6, "zorder": 3}
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.0, 4.8), sharex=True,
                                      gridspec_kw={"height_ratios": (2, 1)})  # fmt: skip
    top.plot(generation, mean, label="population mean", **main_line)
    top.plot(generation, best, label="best candidate", color=style.shade(colour, 1.45), lw=1.0)
    top.set_ylabel("mean return per candidate")
    bottom.plot(generation, 100.0 * lasted, **main_line)
    bottom.set_ylabel("lasting 5 s [%]")
    bottom.set_ylim(-5.0, 105.0)
    bottom.set_xlabel("generation")
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
    style.finish(fig, title=title)
    style.save(fig, path, (".png",))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--generations", type=int, default=80)
    parser.add_argument("--population", type=int, default=64)
    parser.add_argument("--episodes", type=int, default=16, help="environments per candidate")
    parser.add_argument("--elite", type=float, default=0.125, help="fraction refitted to")
    parser.add_argument("--held-out", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--curve", type=Path, help="write the learning curve here (CSV)")
    parser.add_argument("--figure", type=Path, default=Path("gym-hover-learning.png"),
                        help="draw the learning curve here (PNG)")  # fmt: skip
    parser.add_argument("--randomize", help="vehicle spread: montecarlo or a scenario")
    has_osqp = importlib.util.find_spec("osqp") is not None
    parser.add_argument("--baseline", default="mpc" if has_osqp else "none",
                        help="a Python controller on the held-out starts, or none")  # fmt: skip
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    mean, std = np.zeros(N_PARAMS), np.full(N_PARAMS, 0.5)
    n_elite = max(2, round(args.elite * args.population))
    options = {"vectorization_mode": "vector_entry_point", "randomize": args.randomize}
    env = gym.make_vec("quadtrack/Hover-v0", num_envs=args.population * args.episodes, **options)
    curve = []
    start = time.perf_counter()
    for generation in range(args.generations):
        candidates = mean + std * rng.standard_normal((args.population, N_PARAMS))
        per_env = np.repeat(candidates, args.episodes, axis=0)
        policy = lambda obs, p=per_env: act(p, obs)  # noqa: E731
        returns, lasted, _ = fly(env, policy, seed=args.seed + 1 + generation)
        score = returns.reshape(args.population, args.episodes).mean(axis=1)
        elite = candidates[np.argsort(score)[-n_elite:]]
        mean, std = elite.mean(axis=0), elite.std(axis=0) + 0.01
        curve.append((generation, float(score.mean()), float(score.max()), float(lasted.mean())))
        print(f"generation {generation:3d}: mean return {score.mean():8.1f}, best "
              f"{score.max():8.1f}, episodes lasting {lasted.mean():6.1%} "
              f"({time.perf_counter() - start:5.1f} s)", flush=True)  # fmt: skip
    env.close()
    test_seed = 10_000 + args.seed
    held_out = gym.make_vec("quadtrack/Hover-v0", num_envs=args.held_out, **options)
    final = np.repeat(mean[None], args.held_out, 0)
    success = score_held_out("held-out starts", *fly(held_out, lambda o: act(final, o), test_seed))
    if args.baseline != "none":
        options["action"] = "rotor-speeds"
        flown = gym.make_vec("quadtrack/Hover-v0", num_envs=args.held_out, **options)
        controller = quadtrack.gym.ControllerPolicy(flown, args.baseline)
        baseline = fly(flown, lambda o: controller(), test_seed)
        score_held_out(f"{args.baseline} on the same starts", *baseline)
    vehicles = f"\nvehicles drawn from the spread {args.randomize!r}" if args.randomize else ""
    draw(curve, args.figure, f"Hover-v0, cross-entropy, linear policy: {success:.1%} "
         f"success on {args.held_out} held-out starts{vehicles}")  # fmt: skip
    print(f"learning curve: {args.figure}")
    if args.curve:
        rows = ["generation,mean_return,best_return,lasted"]
        rows += [f"{g},{m:.3f},{b:.3f},{a:.4f}" for g, m, b, a in curve]
        args.curve.write_text("\n".join(rows) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
