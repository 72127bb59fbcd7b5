"""The farm's config from Python, resolved by the farm's own code (src/io/config.cpp)."""

import os
from collections.abc import Mapping

import pandas as pd

from . import _headstart


def _text(value):
    """A Python value as the INI text the farm parses."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return ", ".join(_text(v) for v in value)
    return str(value)


def _pairs(overrides):
    """(key, INI text) pairs from a {"section.key": value} mapping or None; anything else is a
    TypeError saying what to give (a list of "key=value" strings looks like --set but is not)."""
    if overrides is None:
        return []
    if not isinstance(overrides, Mapping):
        raise TypeError(f"overrides: give a dict {{'section.key': value}}, got "
                        f"{type(overrides).__name__} {overrides!r:.80}")
    for key in overrides:
        if not isinstance(key, str):
            raise TypeError(f"overrides: keys are 'section.key' strings, got {type(key).__name__} "
                            f"{key!r:.80}")
    return [(k, _text(v)) for k, v in overrides.items()]


def _files(config):
    """INI paths from a path, a list of paths or None. A missing file is a FileNotFoundError
    (Python's kind for it, as headstart.open and load_policy raise) with the CLI's message; the
    farm's reader reports every other unreadable file as a ValueError."""
    if config is None:
        return []
    paths = [os.fspath(config)] if isinstance(config, (str, bytes, os.PathLike)) else \
        [os.fspath(c) for c in config]
    for path in paths:
        try:
            os.stat(path)
        except FileNotFoundError:  # only a missing file: the farm's reader names every other problem
            raise FileNotFoundError(f"{os.fsdecode(path)}: cannot open config file (no such file)") \
                from None
        except OSError:
            pass
    return paths


class Config:
    """A resolved config: `values` ({"section.key": INI text}, every key), `ini` (the text that
    reproduces it) and `jobs` (a DataFrame of the jobs `headstart run` would make from it)."""

    def __init__(self, resolved):
        self.values = dict(resolved["values"])
        self.ini = resolved["ini"]
        self.jobs = pd.DataFrame(resolved["jobs"]).set_index("job") if resolved["jobs"] else \
            pd.DataFrame(columns=["task", "robot", "agent", "seed_index", "episodes"])

    def __getitem__(self, key):
        return self.values[key]

    def __repr__(self):
        return f"<headstart.Config {len(self.values)} keys, {len(self.jobs)} jobs>"


def load_config(config=None, overrides=None):
    """Resolves INI files (a path or a list, later ones override earlier ones; None: the defaults
    alone, which enable no task, so overrides must enable one, e.g. {"dribble.enabled": True}) and
    overrides ({"section.key": value}, like --set) exactly as `headstart run` does. Raises
    FileNotFoundError for a missing file, KeyError for an override naming an unknown key (with
    the CLI's "did you mean") and ValueError for any other bad value, with the CLI's message."""
    return Config(_headstart.resolve_config(_files(config), _pairs(overrides)))


def config_keys():
    """Every key: type, default, unit, help, min, max, choices (as `headstart run --help`)."""
    return pd.DataFrame(_headstart.config_keys()).set_index("key")
