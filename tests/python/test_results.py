"""headstart.open against the raw contents of the same results.h5 read with h5py."""

import subprocess

import h5py
import numpy as np
import pytest

import headstart
from conftest import EXECUTABLE


def text(v):
    return v.decode() if isinstance(v, bytes) else v


@pytest.fixture(scope="module")
def run(results_path):
    return headstart.open(results_path)


def test_jobs_hold_every_group_and_attribute(run, results_path):
    with h5py.File(results_path, "r") as f:
        ids = list(f["jobs"].keys())
        assert list(run.jobs.index) == ids
        for job in ids:
            for key, raw in f["jobs"][job].attrs.items():
                value = run.jobs.at[job, key]
                if isinstance(raw, (bytes, str)):
                    assert value == text(raw), (job, key)
                else:
                    assert value == raw.item() and type(value) is not str, (job, key)
    assert set(run.jobs["task"]) == {"head", "dribble"}
    assert run.jobs.at["dribble-rl-s01", "seed_index"] == 1


def test_folder_or_file_opens_the_same(run, small_run):
    assert headstart.open(small_run).jobs.equals(run.jobs)


def test_episodes_one_row_per_stored_row_with_job_columns(run, results_path):
    episodes = run.episodes()
    with h5py.File(results_path, "r") as f:
        total = sum(f["jobs"][j]["episodes"].shape[0] for j in f["jobs"])
        assert len(episodes) == total
        raw = f["jobs"]["dribble-imitative-s01"]["episodes"][()]
    one = run.episodes("dribble-imitative-s01")
    assert len(one) == len(raw)
    for name in raw.dtype.names:
        if raw.dtype[name].kind in "fi":
            np.testing.assert_array_equal(one[name].to_numpy(), raw[name], err_msg=name)
        else:
            assert list(one[name]) == [text(v) for v in raw[name]], name
    # Job attributes as columns, units in names as in the file.
    assert set(one["agent"]) == {"imitative"} and set(one["seed_index"]) == {1}
    assert "final_ball_goal_m" in one.columns and "dribble.beta" in one.columns
    assert one["goals"].dtype.kind == "i" and one["return"].dtype.kind == "f"
    # Both tasks together: the head jobs have no dribble measurement.
    assert episodes.loc[episodes["task"] == "head", "final_ball_goal_m"].isna().all()
    assert len(run.episodes(task="head")) == (episodes["task"] == "head").sum()
    assert len(run.episodes(["head-rl-s00", "head-rl-s01"])) == \
        len(episodes[episodes["job"].isin(["head-rl-s00", "head-rl-s01"])])


def test_head_curves_are_the_stored_matrices(run, results_path):
    curves = run.curves(task="head")
    with h5py.File(results_path, "r") as f:
        reward = f["jobs"]["head-motivated-s01"]["curves/reward"][()]
    one = curves[curves["job"] == "head-motivated-s01"]
    assert len(one) == reward.size
    got = one.pivot(index="position", columns="decision", values="reward").to_numpy()
    np.testing.assert_array_equal(got, reward)
    assert set(one["agent"]) == {"motivated"}


def test_dribble_curves_average_to_the_farm_summary(run):
    curves = run.curves(task="dribble")
    summary = run.summary("dribble_curve")
    assert set(curves["block"]) == {0, 1, 2}  # 9 training episodes in blocks of 4
    assert list(curves.loc[curves["job"] == "dribble-scratch-s00", "episode_end"]) == [4, 8, 9]
    per_group = curves.groupby(["agent", "block"])["goal_rate"].mean()
    for row in summary.itertuples():
        assert per_group[(row.group, row.block)] == pytest.approx(row.goal_rate_mean, abs=1e-12)
    assert summary["goal_rate_mean"].max() > 0  # the comparison is not all zeros


def test_curves_of_both_tasks_need_a_task(run):
    with pytest.raises(ValueError, match="task='head'"):
        run.curves()


def test_summary_tables_numbers_as_numbers(run, results_path):
    with h5py.File(results_path, "r") as f:
        stored = sorted(f["summary"], key=lambda n: f["summary"][n].attrs["order"])
        raw = f["summary"]["dribble_learners"][()]
        title = text(f["summary"]["dribble_learners"].attrs["title"])
    assert run.summaries == stored
    table = run.summary("dribble_learners")
    assert table.attrs["title"] == title
    assert list(table.columns) == list(raw.dtype.names)
    for name in raw.dtype.names:
        if raw.dtype[name].kind == "f":
            assert table[name].dtype == np.float64
            np.testing.assert_array_equal(table[name].to_numpy(), raw[name])
    assert table["group"].map(type).eq(str).all()


def test_config_is_the_resolved_ini(run, results_path):
    with h5py.File(results_path, "r") as f:
        config_text = text(f.attrs["config"])
    assert run.config_text == config_text
    assert run.config["run.seed"] == "5"
    assert run.config["dribble.block"] == "4"
    assert run.config["head.order"] == "6"
    assert run.attrs["seeds"] == 2 and run.attrs["name"] == "python_test"


def test_arrays_and_unknown_names(run, results_path):
    with h5py.File(results_path, "r") as f:
        q = f["jobs"]["dribble-rl-s00"]["q/q"][()]
    np.testing.assert_array_equal(run.array("dribble-rl-s00", "q/q"), q)
    with pytest.raises(KeyError, match="no job 'nope'"):
        run.episodes("nope")
    with pytest.raises(KeyError, match="no summary table 'nope'.*dribble_learners"):
        run.summary("nope")
    with pytest.raises(KeyError, match="no 'kicking' jobs"):
        run.episodes(task="kicking")
    # Only the job's own arrays: no path out of its group, no non-string names.
    for name in ("/provenance/files", "../dribble-fsm-s00/q/q", "", 5):
        with pytest.raises(KeyError, match="has no array"):
            run.array("dribble-rl-s00", name)


def test_bad_files_raise_the_command_lines_messages(tmp_path, results_path):
    with pytest.raises(FileNotFoundError, match="no such results file"):
        headstart.open(tmp_path / "missing.h5")
    (tmp_path / "text.h5").write_text("not hdf5")
    with pytest.raises(ValueError, match="cannot open HDF5 file: not an HDF5 file"):
        headstart.open(tmp_path / "text.h5")
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f.attrs["format_version"] = 7
    with pytest.raises(ValueError, match=r"not a headstart results file \(no /jobs group\)"):
        headstart.open(tmp_path / "other.h5")
    with h5py.File(tmp_path / "other.h5", "a") as f:
        f.create_group("jobs")
    with pytest.raises(ValueError, match=r"format_version 7 is not supported \(this build reads version 1\)"):
        headstart.open(tmp_path / "other.h5")
    # One flipped bit in the middle of a real results file: its checksum no longer matches.
    data = bytearray(results_path.read_bytes())
    data[len(data) // 2] ^= 1
    (tmp_path / "damaged.h5").write_bytes(bytes(data))
    with pytest.raises(ValueError, match="checksum mismatch") as raised:
        headstart.open(tmp_path / "damaged.h5")
    cli = subprocess.run([str(EXECUTABLE), "report", str(tmp_path / "damaged.h5")], capture_output=True,
                         text=True, timeout=60)
    assert cli.returncode == 2 and str(raised.value) in cli.stderr


def test_a_damaged_file_without_the_checksum_block_is_a_value_error_not_a_crash(tmp_path, results_path):
    """A copy written by h5py (no checksum block) with one length field of a root attribute
    damaged: libhdf5 segfaulted inside headstart.open, killing the interpreter. It is read in a
    child process first now, as `headstart report` reads it."""
    copy = tmp_path / "copy.h5"
    with h5py.File(results_path, "r") as source, h5py.File(copy, "w") as target:
        for key, value in source.attrs.items():
            target.attrs[key] = value
        for key in source:
            source.copy(key, target)
    data = bytearray(copy.read_bytes())
    at = data.find(b"name\x00", 0, 4096) - 6  # the length field of the root attribute 'name'
    assert at > 0
    data[at] = 105
    damaged = tmp_path / "damaged.h5"
    damaged.write_bytes(bytes(data))
    with pytest.raises(ValueError, match=r"damaged.h5: (reading it crashed libhdf5|cannot)"):
        headstart.open(damaged)
    assert headstart.open(copy).jobs.equals(headstart.open(results_path).jobs)  # undamaged: read


def test_a_results_file_of_no_jobs_opens_with_an_empty_index(tmp_path):
    """An empty /jobs group raised 'not laid out as a headstart results file (KeyError: None of
    ['job'] are in the columns)'."""
    path = tmp_path / "none.h5"
    with h5py.File(path, "w") as f:
        f.attrs["format_version"] = 1
        f.create_group("jobs")
    run = headstart.open(path)
    assert len(run.jobs) == 0 and run.jobs.index.name == "job"


def test_files_of_another_layout_and_jobs_without_tables_raise_value_and_key_errors(tmp_path):
    # Written by another tool (no checksum, so read unchecked): the farm's layout is not assumed.
    path = tmp_path / "odd.h5"
    with h5py.File(path, "w") as f:
        f.attrs["format_version"] = 1
        f.create_group("jobs")
        f["summary"] = np.zeros(3)  # a dataset where the summary group belongs
    with pytest.raises(ValueError, match=r"odd.h5: not laid out as a headstart results file"):
        headstart.open(path)
    with h5py.File(path, "w") as f:
        f.attrs["format_version"] = 1
        f.attrs["config"] = "[dribble]\nblock = 0\n"
        job = f.create_group("jobs/dribble-rl-s00")
        job.attrs["task"] = "dribble"
        job.attrs["dribble.block"] = 0
    run = headstart.open(path)
    with pytest.raises(KeyError, match=r"job 'dribble-rl-s00' has no episodes table"):
        run.episodes()
    with h5py.File(path, "a") as f:
        f["jobs/dribble-rl-s00/episodes"] = np.zeros(3)  # a plain array where the table belongs
    with pytest.raises(ValueError, match=r"odd.h5: /jobs/dribble-rl-s00/episodes: a float64 array "
                                         r"of shape \(3,\), not a table"):
        headstart.open(path).episodes()
    with h5py.File(path, "a") as f:
        del f["jobs/dribble-rl-s00/episodes"]
        f["jobs/dribble-rl-s00/episodes"] = np.zeros(2, dtype=[("phase", "S5"), ("goals", "<i8")])
    with pytest.raises(ValueError, match=r"has no dribble.block of 1 or more"):
        headstart.open(path).curves()
