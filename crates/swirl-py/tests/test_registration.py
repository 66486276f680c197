"""Every domain is registered with Gymnasium as swirl/NAME-v0."""
from __future__ import annotations

import os
import subprocess
import sys
import warnings

import gymnasium as gym
import pytest
from gymnasium.utils.env_checker import check_env

import swirl
import swirl.envs

DOMAINS = swirl.envs.names()


@pytest.mark.parametrize("name", DOMAINS)
def test_check_env_on_the_registered_env(name):
    """check_env with every warning an error, the render check included
    (it remakes the env from its spec for each declared render mode)."""
    env = gym.make(f"swirl/{name}-v0")
    assert env.spec is not None and env.spec.max_episode_steps == env.unwrapped.max_steps
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # The one warning for a wrapped env: gym.make's TimeLimit is not `env.unwrapped`.
        warnings.filterwarnings("ignore", message=".*different from the unwrapped version")
        check_env(env)


@pytest.mark.parametrize("name", DOMAINS)
def test_ansi_render(name):
    env = gym.make(f"swirl/{name}-v0", render_mode="ansi")
    env.reset(seed=0)
    env.step(0)
    text = env.render()
    assert isinstance(text, str) and text.startswith(f"{name} t=1: ") and "reward=" in text
    with pytest.raises(ValueError, match="render_mode"):
        swirl.envs.make(name, render_mode="human")


def test_time_limit_is_the_domains_step_limit():
    env = gym.make("swirl/gridworld-v0")
    env.reset(seed=0)
    steps = 0
    while True:
        steps += 1
        _, _, term, trunc, _ = env.step(0)  # into a wall: never reaches a goal
        if term or trunc:
            break
    assert trunc and not term and steps == env.spec.max_episode_steps


def test_domain_parameters_through_make():
    env = gym.make("swirl/pp-fo-v0", noise=0)
    assert env.unwrapped.params == {"noise": 0}
    with pytest.raises(ValueError, match="valid keys"):
        gym.make("swirl/pp-po-v0", speed=1)


def _fresh_python(code: str) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env.pop("SWIRL_NO_GYM_HOOK", None)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)


def test_make_needs_no_import_of_swirl():
    """A fresh interpreter: `import gymnasium` alone makes swirl/NAME-v0 available
    (the installed start-up hook)."""
    out = _fresh_python(
        "import sys, gymnasium as gym\n"
        "env = gym.make('swirl/pp-po-v0')\n"
        "obs, info = env.reset(seed=0)\n"
        "print(type(env.unwrapped).__module__, obs.shape, info['is_success'])\n"
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["swirl.envs", "(3,)", "False"]


def test_module_prefix_form_imports_the_package():
    """Gymnasium's own `module:id` form works without the hook too."""
    env = dict(os.environ, SWIRL_NO_GYM_HOOK="1")
    out = subprocess.run(
        [sys.executable, "-c",
         "import gymnasium as gym\n"
         "from gymnasium.envs.registration import registry\n"
         "assert 'swirl/gridworld-v0' not in registry\n"
         "env = gym.make('swirl:swirl/gridworld-v0'); print(env.spec.id)"],
        capture_output=True, text=True, env=env,
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "swirl/gridworld-v0"
