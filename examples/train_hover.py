"""Train a hover policy with the cross-entropy method, NumPy only, on the vector environment.

A linear policy ``a = clip(W obs + c, -1, 1)`` (4 x 13 weights and 4 offsets) flies
``quadtrack/Hover-v0``. Each generation draws ``--population`` parameter vectors from a
Gaussian, flies each on ``--episodes`` environments of one vector environment (all of them in
one batch: population x episodes environments), scores each by its mean return (rewards up to
its first end), and refits the Gaussian to the best ``--elite`` fraction. The start is the zero
policy (hover thrust, no rates), which falls over from most starts.

At the end the best mean is flown from 1,000 held-out starts (another seed): success is an
episode that lasts its 5 s and ends within 0.1 m of the target. Prints one line per generation
(the learning curve) and the success rate; ``--curve FILE`` also writes the curve as CSV.

Run: ``python examples/train_hover.py [--generations 80] [--population 64] [--episodes 16]``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import quadtrack.gym  # noqa: F401  (registers the environments)

N_OBS, N_ACT = 13, 4
N_PARAMS = N_ACT * N_OBS + N_ACT


def act(params: np.ndarray, obs: np.ndarray) -> np.ndarray:
    """Actions of each environment's own linear policy: ``params`` (n, N_PARAMS), ``obs``
    (n, 13)."""
    weights = params[:, : N_ACT * N_OBS].reshape(-1, N_ACT, N_OBS)
    actions = np.einsum("nij,nj->ni", weights, obs) + params[:, N_ACT * N_OBS :]
    return np.clip(actions, -1.0, 1.0).astype(np.float32)


def fly(env: gym.vector.VectorEnv, params: np.ndarray, seed: int) -> tuple[np.ndarray, ...]:
    """One episode of every environment, each with its row of ``params``: the return up to
    its first end, whether it lasted, and its final distance to the target."""
    obs, _ = env.reset(seed=seed)
    n = env.num_envs
    total, alive = np.zeros(n), np.ones(n, dtype=bool)
    distance = np.zeros(n)
    for _ in range(env.max_steps):
        obs, reward, terminated, _, _ = env.step(act(params, obs))
        total += np.where(alive, reward, 0.0)
        distance = np.where(alive, np.linalg.norm(obs[:, 0:3], axis=1), distance)
        alive &= ~terminated
    return total, alive, distance


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--generations", type=int, default=80)
    parser.add_argument("--population", type=int, default=64)
    parser.add_argument("--episodes", type=int, default=16, help="environments per candidate")
    parser.add_argument("--elite", type=float, default=0.125, help="fraction refitted to")
    parser.add_argument("--held-out", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--curve", type=Path, help="write the learning curve here (CSV)")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    mean, std = np.zeros(N_PARAMS), np.full(N_PARAMS, 0.5)
    n_elite = max(2, round(args.elite * args.population))
    env = gym.make_vec("quadtrack/Hover-v0", num_envs=args.population * args.episodes,
                       vectorization_mode="vector_entry_point")  # fmt: skip
    curve = []
    start = time.perf_counter()
    for generation in range(args.generations):
        candidates = mean + std * rng.standard_normal((args.population, N_PARAMS))
        per_env = np.repeat(candidates, args.episodes, axis=0)
        returns, lasted, _ = fly(env, per_env, seed=args.seed + 1 + generation)
        score = returns.reshape(args.population, args.episodes).mean(axis=1)
        elite = candidates[np.argsort(score)[-n_elite:]]
        mean, std = elite.mean(axis=0), elite.std(axis=0) + 0.01
        curve.append((generation, float(score.mean()), float(score.max()), float(lasted.mean())))
        print(f"generation {generation:3d}: mean return {score.mean():8.1f}, best "
              f"{score.max():8.1f}, episodes lasting {lasted.mean():6.1%} "
              f"({time.perf_counter() - start:5.1f} s)", flush=True)  # fmt: skip
    env.close()
    held_out = gym.make_vec("quadtrack/Hover-v0", num_envs=args.held_out,
                            vectorization_mode="vector_entry_point")  # fmt: skip
    _, lasted, distance = fly(held_out, np.repeat(mean[None], args.held_out, 0), 10_000 + args.seed)
    success = lasted & (distance < 0.1)
    print(f"held-out starts: {success.mean():.1%} success ({lasted.mean():.1%} lasted 5 s; "
          f"median final distance {np.median(distance):.3f} m)")  # fmt: skip
    if args.curve:
        rows = ["generation,mean_return,best_return,lasted"]
        rows += [f"{g},{m:.3f},{b:.3f},{a:.4f}" for g, m, b, a in curve]
        args.curve.write_text("\n".join(rows) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
