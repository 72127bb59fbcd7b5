"""results.h5 as pandas DataFrames (format version 1, see README "Results: results.h5").

Nothing is recomputed that the file already holds: jobs, episodes, head curves and the report's
summary tables are read as stored. The one derived view is the dribble learners' goal rate per
block of training episodes, computed per job exactly as the farm computes it for /summary/
dribble_curve (which holds only the mean and CI over seeds).
"""

import configparser
import os
import signal
import subprocess
import sys

import h5py
import numpy as np
import pandas as pd

from . import _headstart


def _value(v):
    """An HDF5 attribute or field value as a plain Python value (str, int, float)."""
    if isinstance(v, bytes):
        return v.decode("utf-8")
    if isinstance(v, np.generic):
        return v.item()
    return v


def _frame(table, where):
    """A compound dataset (numpy structured array) as a DataFrame, strings decoded; `where` names
    it in the ValueError raised for a plain array."""
    if table.dtype.names is None:  # written by another tool: a plain array where a table belongs
        raise ValueError(f"{where}: a {table.dtype} array of shape {table.shape}, not a table (a "
                         "compound dataset)")
    frame = pd.DataFrame({name: table[name] for name in table.dtype.names})
    for name in frame.columns:
        if frame[name].dtype == object:
            frame[name] = [_value(v) for v in frame[name]]
    return frame


class Results:
    """One run's results.h5. `path` may be the file or the run folder holding it."""

    def __init__(self, path):
        path = os.fspath(path)
        if os.path.isdir(path):
            path = os.path.join(path, "results.h5")
        if not os.path.exists(path):
            raise FileNotFoundError(f"{path}: no such results file")
        self.path = path
        if _headstart.is_unchecked_hdf5(path):
            # No checksum block (written by another tool): libhdf5 parses it unchecked and can
            # crash on damaged metadata, so the checks and the index are read in a child process
            # first, as `headstart report` reads such a file.
            _in_child(path)
        self._open_checked()

    def _open_checked(self):
        path = self.path
        # The checks `headstart report` makes, with its messages: the file's checksum (a damaged
        # or truncated file), the /jobs group and format_version.
        _headstart.check_results_file(path)
        try:
            self._read_index()
        except (KeyError, TypeError, AttributeError, ValueError, configparser.Error) as error:
            # A file that passed the checks but whose layout is not the farm's (written by
            # another tool: such files carry no checksum).
            raise ValueError(f"{path}: not laid out as a headstart results file "
                             f"({type(error).__name__}: {error})") from None

    def _read_index(self):
        path = self.path
        with self._file() as f:
            self.attrs = {k: _value(v) for k, v in f.attrs.items()}
            self._job_ids = list(f["jobs"].keys())
            rows = []
            for job in self._job_ids:
                row = {"job": job}
                row.update({k: _value(v) for k, v in f["jobs"][job].attrs.items()})
                rows.append(row)
            self.summaries = sorted(f["summary"].keys(),
                                    key=lambda n: f["summary"][n].attrs.get("order", 0)) \
                if "summary" in f else []
        # A run of no jobs is an empty index, not a frame without its "job" column.
        self.jobs = pd.DataFrame(rows, columns=None if rows else ["job"]).set_index("job")
        self.config_text = self.attrs.get("config", "")
        parser = configparser.ConfigParser(interpolation=None, delimiters=("=",))
        parser.optionxform = str  # keys are case-sensitive in the farm
        parser.read_string(self.config_text, source=path)
        # The resolved config as the farm names its keys: {"section.key": "INI text"}.
        self.config = {f"{section}.{key}": value
                       for section in parser.sections() for key, value in parser[section].items()}

    def _file(self):
        return h5py.File(self.path, "r")

    def __repr__(self):
        tasks = sorted(set(self.jobs["task"])) if len(self.jobs) else []
        return (f"<headstart.Results {self.attrs.get('name', '')!r}: {len(self.jobs)} jobs "
                f"({', '.join(tasks)}), {len(self.summaries)} summary tables, {self.path}>")

    def _select(self, job=None, task=None):
        """Job ids selected by id (one or a list) and/or task; KeyError for an unknown id."""
        if job is None:
            ids = list(self._job_ids)
        else:
            ids = [job] if isinstance(job, str) else list(job)
            for j in ids:
                if j not in self.jobs.index:
                    raise KeyError(f"{self.path}: no job {j!r} (jobs: {_some(self._job_ids)})")
        if task is not None:
            tasks = sorted(set(self.jobs["task"]))
            if task not in tasks:
                raise KeyError(f"{self.path}: no {task!r} jobs (tasks: {', '.join(tasks)})")
            ids = [j for j in ids if self.jobs.at[j, "task"] == task]
        return ids

    def _with_job_columns(self, frames, ids):
        """Concatenates per-job frames and puts the job's attributes in front as columns."""
        if not frames:
            return pd.DataFrame()
        data = pd.concat(frames, ignore_index=True)
        attrs = self.jobs.loc[ids].dropna(axis=1, how="all").reset_index()
        attrs = attrs.drop(columns=[c for c in attrs.columns if c in data.columns and c != "job"])
        return attrs.merge(data, on="job", how="right", validate="one_to_many")

    def episodes(self, job=None, task=None):
        """One row per episode (the /jobs/ID/episodes tables), the job's attributes as columns.
        `job`: an id or a list of ids (default: all); `task`: "head", "dribble", "scripted"."""
        ids = self._select(job, task)
        frames = []
        with self._file() as f:
            for j in ids:
                if "episodes" not in f["jobs"][j]:
                    raise KeyError(f"{self.path}: job {j!r} has no episodes table")
                frame = _frame(f["jobs"][j]["episodes"][()], f"{self.path}: /jobs/{j}/episodes")
                frame.insert(0, "job", j)
                frames.append(frame)
        return self._with_job_columns(frames, ids)

    def curves(self, job=None, task=None):
        """Learning curves, tidy. Head jobs: the stored /jobs/ID/curves/reward, one row per
        (job, position, decision) with column reward. Dribble jobs: the goal rate per block of
        `dribble.block` training episodes, one row per (job, block) with columns episode_end
        (training episodes done at the block's end) and goal_rate. A file with both tasks needs
        `task`."""
        ids = self._select(job, task)
        tasks = sorted(set(self.jobs.loc[ids, "task"])) if ids else []
        tasks = [t for t in tasks if t in ("head", "dribble")]
        if len(tasks) > 1:
            raise ValueError(f"{self.path}: curves of {' and '.join(tasks)} jobs have different "
                             "columns: pass task='head' or task='dribble'")
        frames = []
        with self._file() as f:
            for j in ids:
                kind = self.jobs.at[j, "task"]
                if kind == "head" and "curves/reward" in f["jobs"][j]:
                    reward = f["jobs"][j]["curves/reward"][()]
                    position, decision = np.indices(reward.shape)
                    frames.append(pd.DataFrame({"job": j, "position": position.ravel(),
                                                "decision": decision.ravel(),
                                                "reward": reward.ravel()}))
                elif kind == "dribble":
                    table = f["jobs"][j]["episodes"][()]
                    goals = table["goals"][_strings(table["phase"]) == "train"] > 0
                    block = self.jobs.at[j, "dribble.block"] if "dribble.block" in self.jobs else None
                    if block is None or pd.isna(block) or int(block) < 1:
                        raise ValueError(f"{self.path}: job {j!r} has no dribble.block of 1 or "
                                         f"more (got {block!r}), so its curve has no blocks")
                    block = int(block)
                    starts = np.arange(0, len(goals), block)
                    frames.append(pd.DataFrame({
                        "job": j, "block": np.arange(len(starts)),
                        "episode_end": np.minimum(starts + block, len(goals)),
                        "goal_rate": [goals[s:s + block].mean() for s in starts]}))
        return self._with_job_columns(frames, ids)

    def summary(self, name):
        """The report's table /summary/NAME with numbers as numbers, columns as stored (X_mean with
        X_ci95, or X_mean_lo/X_mean_hi and X_iqm...; README "Summary statistics"); its title is in
        `.attrs["title"]`."""
        if name not in self.summaries:
            raise KeyError(f"{self.path}: no summary table {name!r} "
                           f"(tables: {', '.join(self.summaries) or 'none'})")
        with self._file() as f:
            dataset = f["summary"][name]
            frame = _frame(dataset[()], f"{self.path}: /summary/{name}")
            frame.attrs["title"] = _value(dataset.attrs.get("title", ""))
        return frame

    def array(self, job, name):
        """A job's stored array as numpy, e.g. array(id, "q/q"), array(id, "fourier/weights")."""
        self._select(job)
        # A name inside the job's group: h5py would resolve an absolute path ("/provenance/...")
        # or ".." anywhere in the file.
        if (not isinstance(name, str) or not name or name.startswith("/")
                or ".." in name.split("/")):
            raise KeyError(f"{self.path}: job {job!r} has no array {name!r} (a name inside the "
                           "job's group, e.g. 'q/q')")
        with self._file() as f:
            group = f["jobs"][job]
            if name not in group or not isinstance(group[name], h5py.Dataset):
                raise KeyError(f"{self.path}: job {job!r} has no array {name!r}")
            return group[name][()]


# Signals of a crash, as src/app/unchecked_read.cpp (kCrashSignals) counts them; any other is not
# the file's fault.
_CRASH_SIGNALS = (signal.SIGSEGV, signal.SIGBUS, signal.SIGABRT, signal.SIGFPE, signal.SIGILL)

_CHILD = """import sys
from headstart.results import Results
run = Results.__new__(Results)
run.path = sys.argv[1]
try:
    run._open_checked()
except ValueError as error:
    sys.stderr.write(str(error))
    sys.exit(2)
"""


def _in_child(path):
    """Opens `path` as Results does, in a separate interpreter: its ValueError is raised here with
    its message, and a crash (libhdf5 on damaged metadata) becomes a ValueError naming the file
    instead of killing this interpreter. A new process, not a fork, so that this one's threads
    and locks play no part."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    child = subprocess.run([sys.executable, "-c", _CHILD, path], capture_output=True, text=True,
                           env=env, check=False)
    if child.returncode < 0:
        number = -child.returncode
        if number in _CRASH_SIGNALS:
            raise ValueError(f"{path}: reading it crashed libhdf5 (signal {number}): it has no "
                             "checksum block to be checked by first (written by another tool, or "
                             "its block stripped), and its HDF5 metadata is damaged")
        raise RuntimeError(f"{path}: the process checking it was ended by signal {number}")
    if child.returncode == 2:
        raise ValueError(child.stderr.strip())
    if child.returncode != 0:
        raise RuntimeError(f"{path}: checking it failed: {child.stderr.strip()[-2000:]}")


def _strings(values):
    return np.array([_value(v) for v in values], dtype=object)


def _some(names, limit=8):
    shown = ", ".join(names[:limit])
    return shown + (f", ... ({len(names)} in all)" if len(names) > limit else "")


def open(path):  # noqa: A001 (shadows the builtin inside this module on purpose)
    """Opens a run's results: `headstart.open("runs/NAME")` or `.../results.h5`."""
    return Results(path)

