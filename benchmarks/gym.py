"""Gymnasium throughput: the Hover vector environment against the stepper alone.

``quadtrack/Hover-v0`` through ``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``
with random actions (uniform in [-1, 1], drawn before the clock starts: the benchmark times the
environment, not the sampler), CTBR at 100 Hz, RK4 at dt = 1 ms, N environments, on each
plant; beside it the stepper alone doing the same work (the same CTBR commands held for 10
steps, N vehicles, over the environment's ground and envelope), in the same process.
Reported as environment steps per second and their ratio (1.0: the environment costs nothing
over the stepper), plus the single environment's steps per second (``gymnasium.make``, its
checker wrappers included). Best of ``--repeat`` after a warm-up, the environment and the
stepper timed in turn.

Run: ``python benchmarks/gym.py [--envs 4096] [--steps 200] [--threads 2]``.
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym
import numpy as np

import quadtrack.gym  # noqa: F401  (registers the environments)
from quadtrack import Stepper


def _timed(run) -> float:  # type: ignore[no-untyped-def]
    start = time.perf_counter()
    run()
    return time.perf_counter() - start


def _plant(plant: str, args: argparse.Namespace) -> dict[str, float]:
    env = gym.make_vec("quadtrack/Hover-v0", num_envs=args.envs, plant=plant,
                       threads=args.threads, vectorization_mode="vector_entry_point")  # fmt: skip
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.0, 1.0, (args.steps, args.envs, 4)).astype(np.float32)
    env.reset(seed=0)

    def episode() -> None:
        for a in actions:
            env.step(a)

    # The same work: the environment's ground and envelope checked on every step.
    task = env.task
    stepper = Stepper(args.envs, plant=plant, command="ctbr", threads=args.threads,
                      ground=task.ground, envelope_deg=task.envelope_deg)  # fmt: skip
    commands = stepper.hover_command()

    def stepped() -> None:
        for _ in range(args.steps):
            stepper.step(commands, 10)

    # Interleaved, so that both see the same load on a shared machine; the best of each.
    episode(), stepped()
    env_times, stepper_times = [], []
    for _ in range(args.repeat):
        env_times.append(_timed(episode))
        stepper_times.append(_timed(stepped))
    work = args.envs * args.steps
    env_rate, stepper_rate = work / min(env_times), work / min(stepper_times)
    env.close()
    stepper.close()
    return {"env_steps_per_s": round(env_rate), "stepper_steps_per_s": round(stepper_rate),
            "env_over_stepper": round(env_rate / stepper_rate, 3)}  # fmt: skip


def _single(steps: int) -> float:
    env = gym.make("quadtrack/Hover-v0")
    env.reset(seed=0)
    actions = np.random.default_rng(1).uniform(-1.0, 1.0, (steps, 4)).astype(np.float32)

    def run() -> None:
        for a in actions:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()

    run()
    return steps / min(_timed(run) for _ in range(3))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", type=int, default=4096)
    parser.add_argument("--steps", type=int, default=200, help="environment steps timed")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    report: dict[str, object] = {"envs": args.envs, "threads": args.threads}
    for plant in ("rigid-body", "euler"):
        report[plant] = _plant(plant, args)
    report["single_env_steps_per_s"] = round(_single(2000))
    print(json.dumps(report))


if __name__ == "__main__":
    main()
