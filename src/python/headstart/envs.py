"""The farm's worlds behind the Gymnasium API, stepped by the farm's own task code (tasks::Env).

    env = headstart.make("dribble", config="configs/dribble_imitation.ini", robot="robosapien")
    obs, info = env.reset(seed=11)                 # run seed 11, seed index 0, episode 0
    mask = info["action_mask"].astype(np.int8)       # bools; gymnasium's sample() takes int8
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample(mask))

An episode is named as in the farm by (run seed, seed index, episode): `reset(seed=S)` sets the run
seed and restarts at episode 0; every later `reset()` takes the next episode; `options` may name
`seed_index` and `episode` directly. The same key gives the same episode as the farm's job of that
seed index (the starts and the world's noise derive from the key alone; exploration is the
learner's). `job=` picks a farm job of the config, whose protocol (training starts, then greedy
test starts) the episode numbers follow.
"""

import numpy as np

from . import _headstart
from . import spaces
from .config import _files, _pairs, _text

TASKS = ("head", "dribble")
_INT64_MAX = 2**63 - 1
MAX_THREADS = _headstart.MAX_THREADS  # run.threads' bound, as the CLI's --threads


def _whole(name, value, most, note=""):
    """value as an int in 0 .. most, else ValueError naming it (checked before any state
    changes, so a bad reset leaves the env as it was). `note` follows the range."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} = {value!r}: allowed an integer 0 .. {most}{note}")
    if not 0 <= int(value) <= most:
        raise ValueError(f"{name} = {int(value)}: allowed an integer 0 .. {most}{note}")
    return int(value)


def _overrides(task, overrides, robot):
    pairs = _pairs(overrides)
    pairs.insert(0, (f"{task}.enabled", "true"))
    if robot is not None:
        if task != "dribble":
            raise ValueError(f"robot={robot!r}: only the dribble task has a choice of robot "
                             "(the head task is the humanoid's)")
        pairs.append(("dribble.robot", _text(robot)))
    return pairs


def _check_task(task):
    if task not in TASKS:
        raise KeyError(f"unknown task {task!r}: allowed {', '.join(TASKS)}")


def _spaces(core):
    action_space = spaces.discrete(len(core.actions))
    if core.states > 0:
        observation_space = spaces.discrete(core.states)
    else:
        low, high = core.state_bounds
        observation_space = spaces.box(low, high)
    return action_space, observation_space


class Env:
    """One world of a farm task, Gymnasium style. Use headstart.make()."""

    metadata = {"render_modes": ["replay"]}

    def __init__(self, task, config=None, overrides=None, robot=None, job=None, render_mode=None):
        _check_task(task)
        if render_mode not in (None, "replay"):
            raise ValueError(f"render_mode={render_mode!r}: allowed None or 'replay'")
        self.render_mode = render_mode
        self._core = _headstart.TaskEnv(task, _files(config), _overrides(task, overrides, robot),
                                        job or "")
        self.task = task
        self.job = self._core.job
        self.actions = list(self._core.actions)
        self.raw_names = list(self._core.raw_names)
        self.action_space, self.observation_space = _spaces(self._core)
        self.run_seed = self._core.run_seed
        self.seed_index = self._core.seed_index
        self._next_episode = 0
        self._started = False

    @property
    def unwrapped(self):
        return self

    @property
    def episode(self):
        """The current episode's index in its job."""
        return self._core.episode

    def _obs(self):
        return self._core.state_index if self._core.states > 0 else self._core.state.copy()

    def _info(self):
        info = {"action_mask": self._core.allowed.copy(), "raw": self._core.raw.copy(),
                # the key of the episode being played (the core's are the config's defaults)
                "run_seed": self.run_seed, "seed_index": self.seed_index,
                "episode": self._core.episode,
                # the last step's physics went non-finite: terminal, and not a transition to learn
                "diverged": self._core.diverged}
        if self._core.done:
            info["record"] = self._core.record()
            info["measurements"] = dict(info["record"]["measurements"])
        return info

    def reset(self, seed=None, options=None):
        options = dict(options or {})
        unknown = set(options) - {"seed_index", "episode"}
        if unknown:
            raise KeyError(f"reset options: unknown {', '.join(sorted(unknown))} "
                           "(allowed: seed_index, episode)")
        run_seed, seed_index, episode = self.run_seed, self.seed_index, self._next_episode
        if seed is not None:
            run_seed, episode = _whole("seed", seed, _headstart.MAX_RUN_SEED), 0
        if "seed_index" in options:
            seed_index = _whole("seed_index", options["seed_index"], _INT64_MAX)
        if "episode" in options:
            # One less than int64's top: the next reset() takes episode + 1.
            episode = _whole("episode", options["episode"], _INT64_MAX - 1)
        self._core.reset(run_seed, seed_index, episode)
        self.run_seed, self.seed_index, self._next_episode = run_seed, seed_index, episode + 1
        self._started = True
        return self._obs(), self._info()

    def step(self, action):
        if not self._started:
            raise ValueError("step() before reset(): call reset() first")
        reward, terminated, truncated = self._core.step(_action_index(action))
        return self._obs(), reward, terminated, truncated, self._info()

    def render(self):
        """The replay frame data of the current decision: robots, ball, head, detections, filter
        means and covariances (a dict of numbers and numpy arrays)."""
        return self._core.snapshot()

    def close(self):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self):
        return (f"<headstart.Env {self.task} job={self.job!r} actions={len(self.actions)} "
                f"observation_space={self.observation_space}>")


def _action_index(action):
    if isinstance(action, (bool, np.bool_)):
        raise ValueError(f"action {action!r}: give an action index (int)")
    if isinstance(action, np.ndarray) and action.shape == ():
        action = action.item()
    if isinstance(action, (int, np.integer)):
        # The C++ side takes an int64: a larger one is out of range, not a type error.
        if not -2**63 <= int(action) <= _INT64_MAX:
            raise ValueError(f"action {int(action)} is out of range: give an action index (int)")
        return int(action)
    raise ValueError(f"action {action!r}: give an action index (int)")


def make(task, config=None, overrides=None, robot=None, job=None, render_mode=None):
    """An Env of the farm's task "head" or "dribble". `config`: INI files (a path or a list, as
    `headstart run`), `overrides`: {"section.key": value} (as --set), `robot`: the dribbling robot
    (robosapien | humanoid), `job`: a job id of that config whose protocol to follow (default:
    dribbling's first learner job, e.g. dribble-scratch-s00, its first expert job only when the
    config has no dribble learner; the head task's first job, e.g. head-uniform-s00, whose
    protocol every head agent of the config shares). Bad keys and values raise the CLI's messages (KeyError for an
    unknown key, ValueError for a bad value)."""
    return Env(task, config, overrides, robot, job, render_mode)


class VectorEnv:
    """num_envs worlds stepped together in C++ on `threads` threads with the GIL released;
    batched numpy arrays in and out; Gymnasium's next-step autoreset: the step after an episode
    ended resets that world (its reward 0, terminated and truncated False) and returns the new
    episode's first observation. World i of a job's seed index runs episodes i, i + N, i + 2N, ...;
    where the job has no more (a head job's schedule ends) the world is exhausted
    (info["exhausted"]): it stays as its last episode ended, its action is ignored, its reward is 0
    and neither flag is set, while the others go on; once every world is, step() raises ValueError.
    Results do not depend on `threads` (0 .. MAX_THREADS as the CLI's --threads, 0 = all cores; the
    count used is `.threads`). Spaces follow Gymnasium's VectorEnv: single_action_space and
    single_observation_space are one world's, action_space and observation_space the batch's
    (a Box of shape (num_envs,) + the world's shape; int64 where the world's is Discrete)."""

    metadata = {"autoreset_mode": "next_step"}

    def __init__(self, task, num_envs, threads=1, config=None, overrides=None, robot=None,
                 job=None):
        _check_task(task)
        # the C++ side counts worlds in an int
        if isinstance(num_envs, (bool, np.bool_)) or not isinstance(num_envs, (int, np.integer)) \
                or not 1 <= int(num_envs) <= 2**31 - 1:
            raise ValueError(f"num_envs = {num_envs!r}: allowed an integer 1 .. {2**31 - 1}")
        # Checked here: the C++ pool would start every thread asked for, and takes 0 as 1.
        threads = _headstart.resolve_threads(_whole("threads", threads, MAX_THREADS, " (0 = all cores)"))
        self._core = _headstart.VectorTaskEnv(task, _files(config),
                                              _overrides(task, overrides, robot), job or "",
                                              int(num_envs), int(threads))
        self.task = task
        self.num_envs = int(num_envs)
        self.threads = int(threads)
        self.job = self._core.job
        self.actions = list(self._core.actions)
        self.single_action_space, self.single_observation_space = _spaces(self._core)
        self.action_space = spaces.batch(self.single_action_space, self.num_envs)
        self.observation_space = spaces.batch(self.single_observation_space, self.num_envs)
        self.run_seed = self._core.run_seed
        self.seed_index = self._core.seed_index

    def reset(self, seed=None, options=None):
        options = dict(options or {})
        unknown = set(options) - {"seed_index"}
        if unknown:
            raise KeyError(f"reset options: unknown {', '.join(sorted(unknown))} (allowed: seed_index)")
        run_seed = self.run_seed if seed is None else _whole("seed", seed, _headstart.MAX_RUN_SEED)
        seed_index = _whole("seed_index", options.get("seed_index", self.seed_index), _INT64_MAX)
        self._core.reset(run_seed, seed_index)
        self.run_seed, self.seed_index = run_seed, seed_index
        return self._core.observations(), self._info()

    def step(self, actions):
        actions = np.asarray(actions)
        if actions.shape != (self.num_envs,) or actions.dtype.kind not in "iu":
            raise ValueError(f"actions: give {self.num_envs} action indices (an int array of "
                             f"shape ({self.num_envs},)), got shape {actions.shape} of {actions.dtype}")
        if actions.dtype.kind == "u" and actions.size and int(actions.max()) > _INT64_MAX:
            world = int(np.argmax(actions))  # as int64 it would wrap to a negative index
            raise ValueError(f"world {world}: action {int(actions[world])} is out of range")
        rewards, terminated, truncated = self._core.step(actions.astype(np.int64, copy=False))
        return self._core.observations(), rewards, terminated, truncated, self._info()

    def _info(self):
        return {"action_mask": self._core.allowed(), "raw": self._core.raw(),
                "episode": self._core.episodes(), "exhausted": self._core.exhausted()}

    def records(self):
        """Records of the episodes finished so far (one dict per episode, in order of finishing),
        and forgets them."""
        return self._core.take_records()

    def close(self):
        self._core.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
