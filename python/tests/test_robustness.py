"""1 000 random calls against the env and the vector env: any dtype, shape, NaN, infinity, huge
values, seeds of every kind, calls out of order, close twice, step after close. Each call
succeeds or raises a clear exception (an ``imitgym`` error, or the ``ValueError``/``TypeError``
Python users expect); never a ``PanicException`` (a ``BaseException``), never imitgym's
``InternalError`` (a caught panic), never a dead interpreter."""

from __future__ import annotations

from pathlib import Path

import gymnasium
import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import imitgym  # noqa: E402
from imitgym.vector import ImitgymVectorEnv  # noqa: E402

# Ten-step episodes, so that random calls reach the end of episodes and the resets after them.
SHORT = str(Path(__file__).parent / "data" / "short.toml")
#: Seeds the calls draw from: two whose demonstrations are computed once and then cached (an
#: unseeded reset would compute new ones every time), and malformed ones.
SEEDS = st.one_of(
    st.sampled_from([0, 1]),
    st.sampled_from([-1, 2**64, 2**70, 1.5, "7", float("nan"), True, [1]]),
)
CLEAR = (imitgym.ImitgymError, ValueError, TypeError, gymnasium.error.Error)
CALLS = 100  # examples per env kind ...
LENGTH = 5  # ... of this many calls each: 2 x 100 x 5 = 1 000 calls


def arrays(shape_of_action):
    """Arrays of any dtype and of the right, a wrong or no shape, with extreme values."""
    values = st.one_of(
        st.floats(allow_nan=True, allow_infinity=True, width=64),
        st.sampled_from([0.0, 1.0, -1.0, 1e300, -1e300, 1e-300]),
    )
    dtype = st.sampled_from([np.float64, np.float32, np.float16, np.int64, np.int8, np.uint8,
                             np.bool_, np.complex128, object])

    @st.composite
    def build(draw):
        shape = draw(st.one_of(
            st.just(shape_of_action),
            st.lists(st.integers(0, 40), min_size=0, max_size=3).map(tuple),
        ))
        # A few values, repeated over the shape (the right shape gets all of them in turn).
        some = draw(st.lists(values, min_size=1, max_size=8))
        flat = np.resize(np.array(some, dtype=np.float64), shape)
        with np.errstate(all="ignore"):
            try:
                return flat.astype(draw(dtype))
            except (ValueError, OverflowError, TypeError):
                return flat

    return st.one_of(build(), st.sampled_from([None, "left", [1, 2], {"a": 1}, 3.0]))


def call(env, name, arg):
    """One call; returns only when it succeeded or raised a clear exception."""
    try:
        if name == "reset":
            env.reset(seed=arg)
        elif name == "reset_options":
            env.reset(seed=0, options=arg)
        elif name == "step":
            env.step(arg)
        elif name == "close":
            env.close()
        elif name == "render":
            env.render()
    except imitgym.InternalError as e:  # a panic caught at the boundary: a bug
        pytest.fail(f"{name}({arg!r}) -> InternalError {e}")
    except CLEAR:
        pass


def operations(action_shape):
    return st.lists(
        st.one_of(
            st.tuples(st.just("reset"), SEEDS),
            st.tuples(st.just("reset_options"), st.sampled_from(
                [None, {}, {"layout": "shuffled"}, {"layout": "nowhere"}, {"bogus": 1}, 3])),
            st.tuples(st.just("step"), arrays(action_shape)),
            st.tuples(st.just("step"), arrays(action_shape)),
            st.tuples(st.just("close"), st.none()),
            st.tuples(st.just("render"), st.none()),
        ),
        min_size=LENGTH,
        max_size=LENGTH,
    )


PROFILE = settings(max_examples=CALLS, deadline=None, derandomize=True, database=None,
                   suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@PROFILE
@given(ops=operations((30,)))
def test_random_calls_to_the_env_fail_clearly(ops):
    env = imitgym.ImitgymEnv(SHORT, render_mode="rgb_array", width=32, height=24)
    for name, arg in ops:
        call(env, name, arg)
    # Whatever came before, a fresh env still works.
    env.close()
    fresh = imitgym.ImitgymEnv(SHORT)
    fresh.reset(seed=0)
    fresh.step(np.zeros(30))


@PROFILE
@given(ops=operations((2, 30)))
def test_random_calls_to_the_vector_env_fail_clearly(ops):
    env = ImitgymVectorEnv(SHORT, num_envs=2)
    for name, arg in ops:
        if name == "render":
            continue
        call(env, name, arg)
    env.close()
