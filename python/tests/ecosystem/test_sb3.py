"""Stable-Baselines3's env checker and its SubprocVecEnv over two worker processes (run by
``make test-ecosystem``: SB3 needs torch, too large for CI; skipped without it)."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import imitgym  # noqa: F401  (registers the ids)

sb3 = pytest.importorskip("stable_baselines3")


def test_sb3_check_env_passes():
    from stable_baselines3.common.env_checker import check_env

    check_env(gymnasium.make("imitgym/BoxGoal-v0").unwrapped, warn=True)


def _make():
    return gymnasium.make("imitgym/BoxGoal-v0")


def test_sb3_subproc_vec_env_with_two_workers_runs_whole_episodes():
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = SubprocVecEnv([_make, _make], start_method="spawn")
    venv.seed(3)
    obs = venv.reset()
    assert obs["joint_pos"].shape == (2, 30)
    ended = 0
    for _ in range(705):
        obs, rewards, dones, infos = venv.step(np.zeros((2, 30)))
        ended += int(dones.sum())
    venv.close()
    assert ended == 2 and all("terminal_observation" in i for i in infos if i.get("score"))
