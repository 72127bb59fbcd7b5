"""headstart.load_config: the farm's resolution and the CLI's messages."""

import pathlib

import pytest

import headstart

CONFIGS = pathlib.Path(__file__).resolve().parents[2] / "configs"


def test_defaults_files_and_overrides():
    with pytest.raises(ValueError, match="the config enables no task"):
        headstart.load_config()  # as `headstart run` with no file
    defaults = headstart.load_config(overrides={"scripted.enabled": "true"})
    assert defaults["run.seed"] == "1" and len(defaults.values) == len(headstart.config_keys())
    smoke = headstart.load_config(CONFIGS / "smoke.ini", {"run.seeds": 3, "scripted.episodes": 2})
    assert smoke["run.name"] == "smoke" and smoke["run.seeds"] == "3"
    assert len(smoke.jobs) == 2 * 3  # chase, wander x 3 seeds
    assert set(smoke.jobs["episodes"]) == {2}
    assert "[scripted]" in smoke.ini
    flags = headstart.load_config(overrides={"dribble.enabled": True, "dribble.agents": ["fsm", "rl"]})
    assert flags["dribble.enabled"] == "true" and flags["dribble.agents"] == "fsm, rl"


def test_unknown_key_is_a_key_error_with_did_you_mean():
    with pytest.raises(KeyError, match=r"--set.*dribble.bta.*did you mean dribble.beta\?"):
        headstart.load_config(overrides={"dribble.bta": 0.5})


def test_bad_values_are_value_errors_with_the_cli_message(tmp_path):
    with pytest.raises(ValueError, match=r"dribble.beta.*-1"):
        headstart.load_config(overrides={"dribble.beta": -1})
    with pytest.raises(ValueError, match=r"run.seeds"):
        headstart.load_config(overrides={"run.seeds": "three"})
    bad = tmp_path / "bad.ini"
    bad.write_text("[dribble]\nepisode_seconds = nan\n")
    with pytest.raises(ValueError, match=r"bad.ini:2.*dribble.episode_seconds"):
        headstart.load_config(bad)


def test_a_missing_config_file_is_a_file_not_found_error_naming_it(tmp_path):
    missing = tmp_path / "missing.ini"
    message = r"missing.ini: cannot open config file \(no such file\)"
    with pytest.raises(FileNotFoundError, match=message):
        headstart.load_config(missing)
    with pytest.raises(FileNotFoundError, match=message):
        headstart.load_config([CONFIGS / "smoke.ini", str(missing)])  # any file of a list
    with pytest.raises(FileNotFoundError, match=message):
        headstart.make("dribble", config=missing)
    with pytest.raises(FileNotFoundError, match=message):
        headstart.VectorEnv("dribble", num_envs=1, config=missing)
    # A file that is there but not readable as a config stays a ValueError.
    with pytest.raises(ValueError, match="is a directory"):
        headstart.load_config(tmp_path)


def test_a_message_quoting_bytes_that_are_not_utf8_keeps_its_text(tmp_path):
    # The config's own bytes appear in the message; Python gets them as \xNN, not an empty error.
    bad = tmp_path / "latin1.ini"
    bad.write_bytes(b"[dribble]\nepisode_seconds = 3\xff\n")
    with pytest.raises(ValueError, match=r"latin1.ini:2.*dribble.episode_seconds.*3\\xff"):
        headstart.load_config(bad)
