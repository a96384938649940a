"""fist's environments as Gymnasium environments.

`import fist.gymnasium` registers every task's variants with Gymnasium, as
`fist/<Task>-<Variant>-v0` (fist/PointMaze-Left-v0, fist/AntMaze-Bottom-v0, fist/Kitchen-Task1-v0,
...), capped at the task's episode length by Gymnasium's TimeLimit:

    import gymnasium, fist.gymnasium
    env = gymnasium.make("fist/PointMaze-Left-v0", render_mode="rgb_array")

FistEnv is a gymnasium.Env over fist.make_env's environment: the same episodes, seeds and metrics,
with gymnasium.spaces.Box spaces. Keyword arguments of gymnasium.make reach make_env (scene settings
such as target=(6, 6), render_mode, width, height).
"""
try:
    import gymnasium
    from gymnasium import spaces
except ImportError as error:  # the rest of fist works without it
    raise ImportError(
        "fist.gymnasium needs the gymnasium package (`pip install gymnasium`; it is not a Debian "
        "package). Without it, fist.make_env gives the same environments with Gymnasium's reset/step."
    ) from error

import numpy as np

import fist

# A cap the environment itself never reaches: Gymnasium's TimeLimit truncates instead.
_NO_CAP = 2**31 - 1


def env_id(task, variant):
    """The Gymnasium id of a task's variant: fist/PointMaze-Left-v0."""
    names = {"pointmaze": "PointMaze", "antmaze": "AntMaze", "kitchen": "Kitchen"}
    return f"fist/{names.get(task, task.capitalize())}-{variant.capitalize()}-v0"


class FistEnv(gymnasium.Env):
    """A task's environment as a gymnasium.Env (see fist.make_env for the episodes it runs)."""

    metadata = {"render_modes": ["rgb_array"]}  # gymnasium.make reads it before an instance exists; render_fps per task

    def __init__(self, task, variant=None, render_mode=None, width=480, height=480, max_episode_steps=None, **scene):
        self._env = fist.make_env(task, variant, max_episode_steps=max_episode_steps or _NO_CAP,
                                  render_mode=render_mode, width=width, height=height, **scene)
        self.metadata = self._env.metadata
        self.render_mode = render_mode
        low, high = self._env.action_space.low, self._env.action_space.high
        self.action_space = spaces.Box(low=low, high=high, dtype=np.float64)
        n = self._env.observation_size
        self.observation_space = spaces.Box(low=-np.inf, high=np.inf, shape=(n,), dtype=np.float64)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return self._env.reset(seed=seed, options=options)

    def step(self, action):
        return self._env.step(np.asarray(action, dtype=np.float64))

    def render(self):
        return self._env.render()

    def close(self):
        self._env.close()

    @property
    def fist_env(self):
        """The fist.Env underneath (state(), set_state(), metrics)."""
        return self._env


def register_all():
    """Registers every task's variants (done at import); returns their ids."""
    ids = []
    for task in fist.tasks():
        for variant in fist.variants(task):
            name = env_id(task, variant)
            if name not in gymnasium.registry:
                gymnasium.register(id=name, entry_point=FistEnv, max_episode_steps=fist.episode_steps(task),
                                   kwargs={"task": task, "variant": variant})
            ids.append(name)
    return ids


ids = register_all()
