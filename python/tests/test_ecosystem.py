"""The ecosystem around the env: a Minari dataset recorded and reloaded, and the stubs of the
extension checked against it by mypy's stubtest."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import imitgym


def test_minari_records_three_episodes_and_the_dataset_reloads(tmp_path, monkeypatch, short_task):
    minari = pytest.importorskip("minari")
    from minari import DataCollector

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    env = DataCollector(imitgym.make_from_file(short_task))
    for k in range(3):
        env.reset(seed=k)
        while True:
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            if terminated or truncated:
                break
    dataset = env.create_dataset(
        dataset_id="imitgym/short/test-v0",
        algorithm_name="random",
        author="imitgym tests",
        author_email="tests@imitgym.invalid",
        code_permalink="https://github.com/imitgym/imitgym",
        description="three random episodes of a ten-step box-goal task",
    )
    env.close()
    loaded = minari.load_dataset("imitgym/short/test-v0")
    assert loaded.total_episodes == 3 and loaded.total_steps == 30
    episode = next(iter(loaded.iterate_episodes()))
    assert episode.observations["joint_pos"].shape == (11, 30)
    assert np.all(np.isfinite(episode.actions)) and episode.actions.shape == (10, 30)
    assert dataset.total_episodes == 3


def test_the_stubs_match_the_extension(tmp_path):
    pytest.importorskip("mypy")
    out = subprocess.run([sys.executable, "-m", "mypy.stubtest", "imitgym._core"],
                         capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode == 0, out.stdout + out.stderr
