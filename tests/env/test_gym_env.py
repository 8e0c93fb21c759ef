"""The Gymnasium environment: the API contract, and physics that could fail."""

from __future__ import annotations

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402

from evdiff.env import OBS_NAMES, TorqueVectoringEnv  # noqa: E402
from evdiff.scenarios import step  # noqa: E402


def test_passes_gymnasiums_checker():
    env = TorqueVectoringEnv(scenario=step(0.05, duration_s=2.0))
    check_env(env, skip_render_check=True)


def _rollout(env, policy):
    obs, _ = env.reset(seed=0)
    total, steps = 0.0, 0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        total += reward
        steps += 1
        if terminated or truncated:
            return obs, total, steps, terminated, info


NAMES = TorqueVectoringEnv().action_names  # the paper's car: one motor per rear wheel


def _action(rr, rl):
    a = np.zeros(len(NAMES), dtype=np.float32)
    a[NAMES.index("torque_rr_Nm")], a[NAMES.index("torque_rl_Nm")] = rr, rl
    return a


def test_right_rear_torque_yaws_left_and_episode_length():
    env = TorqueVectoringEnv(scenario=step(0.0, duration_s=1.0))
    obs, _, steps, terminated, _ = _rollout(env, lambda o: _action(rr=0.2, rl=0.0))
    assert steps == 100 and not terminated  # 1 s at 100 Hz
    assert obs[OBS_NAMES.index("yaw_rate_radps")] > 0.05


def test_policy_that_brakes_the_inner_wheel_lowers_side_slip_cost():
    """In a left turn at rig grip the passive car keeps beta > 0; braking the inner (left)
    wheel a little against the outer one cuts the side-slip part of the cost."""
    env = TorqueVectoringEnv(scenario=step(0.05, onset_s=0.2, duration_s=3.0), yaw_rate_weight=0.0)
    i_beta = OBS_NAMES.index("side_slip_rad")
    _, r_open, _, _, _ = _rollout(env, lambda o: _action(rr=0.06, rl=0.06))
    obs, r_tv, _, term, _ = _rollout(env, lambda o: _action(rr=0.16, rl=-0.04))
    assert not term and r_tv > r_open
    assert abs(obs[i_beta]) < 0.01


def test_loss_of_stability_terminates_with_its_cause():
    env = TorqueVectoringEnv(scenario=step(0.0, duration_s=2.0))
    _, _, _, terminated, info = _rollout(env, lambda o: _action(rr=1.0, rl=-1.0))
    assert terminated and info["cause"] in ("wheel lock", "wheel flare", "spin", "side slip beyond limit")


def test_policy_rate_must_divide_the_plant_rate():
    with pytest.raises(ValueError, match="must divide"):
        TorqueVectoringEnv(policy_frequency_Hz=300.0)
