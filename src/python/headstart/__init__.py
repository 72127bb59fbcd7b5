"""headstart from Python: results as pandas DataFrames, policy files, and the farm's worlds.

    import headstart
    run = headstart.open("runs/NAME/results.h5")      # .jobs, .episodes(), .curves(), .summary()
    config = headstart.load_config("configs/smoke.ini", {"run.seeds": 3})   # as `headstart run`
    policy = headstart.load_policy("expert.policy")   # .q_values(obs), .greedy(obs, mask)
    env = headstart.make("dribble", config="configs/dribble_imitation.ini")   # Gymnasium API
    envs = headstart.VectorEnv("dribble", num_envs=8, threads=2)            # batched, C++ threads

See README.md, section "Python".
"""

import os as _os

from ._headstart import MAX_RUN_SEED, MAX_THREADS, Policy, PolicyError, __version__
from .config import Config, config_keys, load_config
from .envs import Env, VectorEnv, make
from .results import Results, open  # noqa: A001 (headstart.open is the documented name)

__all__ = ["open", "Results", "load_policy", "Policy", "PolicyError", "load_config", "Config",
           "config_keys", "make", "Env", "VectorEnv", "MAX_RUN_SEED", "MAX_THREADS",
           "__version__"]


def load_policy(path):
    """Loads a .policy file written by `headstart export` (the robot-side reader,
    include/headstart/policy.hpp). Raises FileNotFoundError for a missing file and PolicyError
    (a ValueError) for a damaged or foreign one."""
    path = _os.fspath(path)
    if not _os.path.exists(path):
        raise FileNotFoundError(f"{path}: no such policy file")
    return Policy.load(path)
