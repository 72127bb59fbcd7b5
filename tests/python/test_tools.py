"""The user-facing scripts of tools/: tools/calibrate_profile.py and tools/plot_difficulty.py on a
small difficulty sweep of their own (bad input is one message and exit code 2, and writes nothing;
the difficulty map looks like the other plots; tools/plot_head.py draws a panel per sweep point),
tools/plot_dribble.py's legends on a transfer run,
and how tools/run hands its arguments to `headstart run` (with its build stubbed out)."""

import importlib
import os
import re
import shutil
import stat
import subprocess
import sys

import h5py
import numpy as np
import pytest

from conftest import EXECUTABLE, SOURCE_DIR

TOOLS = SOURCE_DIR / "tools"
NOMINAL = SOURCE_DIR / "configs" / "calibration" / "robot2012_nominal.ini"


def tool(name, *args, cwd=None):
    return subprocess.run([sys.executable, str(TOOLS / name), *map(str, args)], capture_output=True,
                          text=True, timeout=120, cwd=cwd)


def refused(result, name, argument):
    """Exit code 2 and one line on stderr, naming the argument, without a traceback."""
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"{name}: error: "), result.stderr
    assert argument in lines[0], result.stderr


def drawn_figure(name, run, tmp_path, monkeypatch):
    """The matplotlib figure tools/NAME.py draws for `run`, caught before it is saved."""
    monkeypatch.syspath_prepend(str(TOOLS))
    plot_style = importlib.import_module("plot_style")
    script = importlib.import_module(name)
    saved = {}
    monkeypatch.setattr(plot_style, "save", lambda fig, out: saved.update(fig=fig) or ())
    monkeypatch.setattr(sys, "argv", [f"{name}.py", str(run), "--out", str(tmp_path / "f.png")])
    script.main()
    return saved["fig"]


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    """Uniform and RL over three difficulty scales, two seeds, a reduced protocol (about a second)."""
    out = tmp_path_factory.mktemp("difficulty") / "run"
    configs = SOURCE_DIR / "configs"
    subprocess.run([str(EXECUTABLE), "run", str(configs / "head_actuation.ini"), str(NOMINAL),
                    str(configs / "difficulty_map.ini"), "--set", "run.seeds=2", "--set", "head.agents=uniform,rl",
                    "--set", "sweep.humanoid.difficulty_scale=0,0.5,1", "--set", "head.soccer_episodes=1",
                    "--set", "head.soccer_decisions=5", "--set", "head.fixed_episodes=1",
                    "--set", "head.fixed_decisions=5", "--set", "head.test_positions=4",
                    "--set", "head.test_decisions=8", "--quiet", "--out", str(out)],
                   check=True, capture_output=True, timeout=300)
    return out


@pytest.fixture(scope="module")
def empty_run(tmp_path_factory):
    """A farm results.h5 without the head task's summary: one short scripted episode."""
    folder = tmp_path_factory.mktemp("empty")
    ini = folder / "scripted.ini"
    ini.write_text("[run]\nseeds = 1\n[scripted]\nenabled = true\nepisodes = 1\nepisode_seconds = 1\n")
    out = folder / "run"
    subprocess.run([str(EXECUTABLE), "run", str(ini), "--quiet", "--out", str(out)], check=True,
                   capture_output=True, timeout=120)
    return out


def test_the_tools_refuse_a_damaged_results_file(sweep, tmp_path):
    """A flipped byte inside results.h5: refused with report's checksum message, not plotted."""
    damaged = tmp_path / "damaged"
    shutil.copytree(sweep, damaged)
    path = damaged / "results.h5"
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x01
    path.write_bytes(bytes(data))
    out = tmp_path / "plot.png"
    for name, args in [("plot_difficulty.py", [damaged, "--out", out]),
                       ("plot_head.py", [damaged, "--out", out]),
                       ("calibrate_profile.py", [damaged, "--nominal", NOMINAL, "--out", tmp_path / "p.ini",
                                                 "--headstart", EXECUTABLE])]:
        refused(tool(name, *args), name, "checksum")
    assert not out.exists() and not (tmp_path / "p.ini").exists()


# --- tools/calibrate_profile.py ----------------------------------------------------------------

def test_calibrate_writes_the_profile_from_any_folder(sweep, tmp_path):
    out = tmp_path / "profile.ini"
    args = [sweep, "--nominal", NOMINAL, "--out", out]
    if not (TOOLS.parent / "build" / "release" / "src" / "app" / "headstart").exists():
        args += ["--headstart", EXECUTABLE]  # the default is this tree's release build
    # Started elsewhere than the source folder: the default --headstart is found all the same.
    result = tool("calibrate_profile.py", *args, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip().endswith(f"wrote {out}")
    profile = out.read_text()
    assert profile.startswith("# Sensor profile written by tools/calibrate_profile.py from robot2012_nominal.ini")
    assert "# Chosen scale " in profile and "[humanoid]" in profile
    assert not re.search(r"^difficulty_scale\s*=", profile, flags=re.M)  # the profile is its own scale 1


def bad_inputs(tmp_path):
    """Files of each kind of bad --nominal, a folder, and where --out would go."""
    paths = dict(folder=tmp_path / "folder", binary=tmp_path / "binary.ini", nul=tmp_path / "nul.ini",
                 bad_value=tmp_path / "bad_value.ini", bad_key=tmp_path / "bad_key.ini", out=tmp_path / "p.ini")
    paths["folder"].mkdir()
    paths["binary"].write_bytes(bytes(range(256)) * 4)
    paths["nul"].write_bytes(b"\0\0\0")
    paths["bad_value"].write_text("[humanoid]\ndetect_near = high\n")
    paths["bad_key"].write_text("[humanoid]\nno_such_key = 1\n")
    return paths


# Each: the arguments after the run folder (from the paths of bad_inputs) and what the message names.
CALIBRATE_CASES = {
    "out in a missing folder": (lambda p: ["--out", p["folder"] / "missing" / "p.ini"], "--out"),
    "out is a folder": (lambda p: ["--out", p["folder"]], "--out"),
    "nominal is missing": (lambda p: ["--nominal", p["folder"] / "none.ini", "--out", p["out"]], "--nominal"),
    "nominal is a folder": (lambda p: ["--nominal", p["folder"], "--out", p["out"]], "--nominal"),
    "nominal is binary": (lambda p: ["--nominal", p["binary"], "--out", p["out"]], "--nominal"),
    "nominal holds NULs": (lambda p: ["--nominal", p["nul"], "--out", p["out"]], "--nominal"),
    "nominal value is no number": (lambda p: ["--nominal", p["bad_value"], "--out", p["out"]],
                                   "humanoid.detect_near"),
    "nominal key is unknown": (lambda p: ["--nominal", p["bad_key"], "--out", p["out"]], "humanoid.no_such_key"),
    "headstart is missing": (lambda p: ["--out", p["out"], "--headstart", p["folder"] / "none"], "--headstart"),
    "headstart is not headstart": (lambda p: ["--out", p["out"], "--headstart", shutil.which("true")],
                                   "--headstart"),
}


@pytest.mark.parametrize("case", list(CALIBRATE_CASES))
def test_calibrate_refuses_bad_input(sweep, tmp_path, case):
    make_args, argument = CALIBRATE_CASES[case]
    args = make_args(bad_inputs(tmp_path))
    if "--nominal" not in args:
        args = ["--nominal", NOMINAL] + args
    if "--headstart" not in args:
        args += ["--headstart", EXECUTABLE]
    before = sorted(tmp_path.rglob("*"))
    refused(tool("calibrate_profile.py", sweep, *args), "calibrate_profile.py", argument)
    assert sorted(tmp_path.rglob("*")) == before  # nothing written


def test_calibrate_refuses_a_nominal_file_the_sweep_did_not_run(sweep, tmp_path):
    """The profile is default + s (nominal - default) of the nominal file the sweep measured: the
    calibrated profile (robot2012.ini) given as --nominal is refused, and nothing is written."""
    out = tmp_path / "p.ini"
    result = tool("calibrate_profile.py", sweep, "--nominal", SOURCE_DIR / "configs" / "profiles" / "robot2012.ini",
                  "--out", out, "--headstart", EXECUTABLE)
    refused(result, "calibrate_profile.py", "give the nominal file the sweep was run with")
    assert not out.exists()


def test_calibrate_refuses_a_bad_run(sweep, empty_run, tmp_path):
    out = tmp_path / "p.ini"
    common = ["--nominal", NOMINAL, "--out", out, "--headstart", EXECUTABLE]
    refused(tool("calibrate_profile.py", tmp_path / "none", *common), "calibrate_profile.py", "no such file")
    refused(tool("calibrate_profile.py", empty_run, *common), "calibrate_profile.py", "/summary/head_table2")
    not_hdf5 = tmp_path / "not_hdf5"
    not_hdf5.mkdir()
    (not_hdf5 / "results.h5").write_text("not HDF5\n")
    refused(tool("calibrate_profile.py", not_hdf5, *common), "calibrate_profile.py", "results.h5")
    assert not out.exists()
    assert tool("calibrate_profile.py", "--help").returncode == 0


# --- tools/plot_difficulty.py ------------------------------------------------------------------

def test_plot_difficulty_writes_png_and_pdf(sweep, tmp_path):
    out = tmp_path / "map.png"
    result = tool("plot_difficulty.py", sweep, "--out", out)
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    assert result.stdout.splitlines()[-2:] == [str(out), str(tmp_path / "map.pdf")]
    assert "| rl vs Uniform |" in result.stdout.splitlines()[0]
    # the run's own number of test positions (4 here), not the paper's 15
    assert "| Uniform: cases within 4 (of 4) |" in result.stdout.splitlines()[0]
    assert out.stat().st_size > 10000 and (tmp_path / "map.pdf").stat().st_size > 5000


def test_plot_difficulty_refuses_an_out_that_is_not_a_png(sweep, tmp_path):
    refused(tool("plot_difficulty.py", sweep, "--out", tmp_path / "map.svg"), "plot_difficulty.py", "give a .png")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_plot_difficulty_refuses_a_bad_profile_scale(sweep, tmp_path, value):
    result = tool("plot_difficulty.py", sweep, "--out", tmp_path / "map.png", f"--profile-scale={value}")
    refused(result, "plot_difficulty.py", "--profile-scale")
    assert list(tmp_path.iterdir()) == []


def test_plot_difficulty_refuses_a_run_without_the_sweep(empty_run, tmp_path):
    refused(tool("plot_difficulty.py", empty_run, "--out", tmp_path / "m.png"), "plot_difficulty.py",
            "/summary/head_table2")
    refused(tool("plot_difficulty.py", tmp_path / "none"), "plot_difficulty.py", "no such file")
    assert not (tmp_path / "none").exists() and not (tmp_path / "m.png").exists()


def test_plot_difficulty_looks_like_the_other_plots(sweep, tmp_path, monkeypatch):
    """Okabe-Ito colours with markers, the legend outside the axes, saved by plot_style.save."""
    fig = drawn_figure("plot_difficulty", sweep, tmp_path, monkeypatch)
    plot_style = importlib.import_module("plot_style")
    ax = fig.axes[0]
    bars = [c for c in ax.containers if c.get_label() == "rl"]
    assert len(bars) == 1
    data_line = bars[0].lines[0]
    assert data_line.get_color() in plot_style.PALETTE and data_line.get_marker() not in ("", "None")
    fig.canvas.draw()
    legend = ax.get_legend().get_window_extent()
    assert legend.x0 >= ax.get_window_extent().x1  # outside the data
    assert not list(tmp_path.iterdir())


def test_plot_head_draws_a_panel_per_sweep_point(sweep, tmp_path, monkeypatch):
    """A sweep drew every (agent, point) as one line of one panel: 2 x 3 curves here, 30 for the
    difficulty map. Now a panel per point, each agent drawn alike in all, one legend."""
    panels = [ax for ax in drawn_figure("plot_head", sweep, tmp_path, monkeypatch).axes if ax.get_visible()]
    assert [ax.get_title() for ax in panels] == [f"humanoid.difficulty_scale={v}" for v in ("0", "0.5", "1")]
    styles = []
    for ax in panels:
        lines = [line for line in ax.get_lines() if line.get_label() in ("uniform", "rl")]
        assert [line.get_label() for line in lines] == ["uniform", "rl"]
        styles.append([(line.get_color(), line.get_marker()) for line in lines])
    assert styles[0] != [] and all(s == styles[0] for s in styles)  # an agent looks alike everywhere
    legends = [ax.get_legend() for ax in panels if ax.get_legend()]
    assert len(legends) == 1
    assert [t.get_text() for t in legends[0].get_texts()] == ["uniform", "rl", "R = 0.8 (Table 2 threshold)"]


# --- tools/run ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def run_copy(tmp_path_factory):
    """tools/run in a scratch tree whose setup.sh builds nothing and whose headstart prints its
    arguments and working folder."""
    root = tmp_path_factory.mktemp("run_copy")
    (root / "tools").mkdir()
    shutil.copy(TOOLS / "run", root / "tools" / "run")
    (root / "tools" / "setup.sh").write_text(
        'HEADSTART_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)\n'
        "headstart_install_missing() { :; }\n"
        'headstart_build() { cd "$HEADSTART_ROOT" || return 1; }\n')
    app = root / "build" / "release" / "src" / "app"
    app.mkdir(parents=True)
    (app / "headstart").write_text('#!/bin/bash\necho "$PWD"\nprintf "%s\\n" "$@"\n')
    (app / "headstart").chmod(stat.S_IRWXU)
    (root / "elsewhere").mkdir()
    return root


@pytest.mark.parametrize("args, expected", [
    ([], ["{reproduce}"]),
    (["--threads", "2", "configs/smoke.ini"], []),
    (["configs/smoke.ini", "--threads", "2"], []),
    (["--threads", "2"], ["{reproduce}"]),  # no argument ending in .ini: the main job
    (["--out", "o", "-q"], ["{reproduce}"]),
])
def test_run_hands_its_arguments_over_as_they_are(run_copy, args, expected):
    result = subprocess.run(["bash", str(run_copy / "tools" / "run"), *args], capture_output=True, text=True,
                            timeout=60, cwd=run_copy / "elsewhere")
    assert result.returncode == 0, result.stderr
    reproduce = str(run_copy / "configs" / "reproduce.ini")
    cwd, *passed = result.stdout.splitlines()
    assert os.path.realpath(cwd) == os.path.realpath(run_copy / "elsewhere")  # paths stay the caller's
    assert passed == ["run"] + [e.format(reproduce=reproduce) for e in expected] + args


def test_group_labels_keep_values_with_spaces(monkeypatch):
    """The plot tools read a group label as `headstart report` does: a swept value may hold spaces
    (an edge list, robots.extra), so points that differ after the first space stay apart."""
    monkeypatch.syspath_prepend(str(TOOLS))
    plot_style = importlib.import_module("plot_style")
    plot_dribble = importlib.import_module("plot_dribble")
    label = "rl dribble.ball_bearing_edges=-180, -60, 60, 180 robots.extra=robosapien 1.5 -1 180 1"
    assert plot_style.group_parts(label) == (
        "rl", [("dribble.ball_bearing_edges", "-180, -60, 60, 180"),
               ("robots.extra", "robosapien 1.5 -1 180 1")])
    assert plot_style.group_parts("scratch") == ("scratch", [])
    assert plot_dribble.key_value(label, "robots.extra") == "robosapien 1.5 -1 180 1"
    assert plot_dribble.key_value(label, "dribble.beta") is None
    assert (plot_dribble.short_label("imitative dribble.beta=0.5 dribble.expert=fsm")
            == "imitative β=0.5")
    assert (plot_dribble.short_label(label, ()) ==
            "rl ball_bearing_edges=-180, -60, 60, 180 extra=robosapien 1.5 -1 180 1")


def test_plots_refuse_a_folder_as_out_and_tables_without_their_columns(sweep, tmp_path):
    """--out DIR/ wrote DIR/.png and a PNG named .pdf.png; a summary table without the columns a
    tool reads gave a traceback; a map without Uniform rows an empty plot and exit 0."""
    folder = tmp_path / "plots"
    folder.mkdir()
    for out in (f"{folder}{os.sep}", folder):
        refused(tool("plot_head.py", sweep, "--out", out), "plot_head.py", "not a folder")
    assert list(folder.iterdir()) == []
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    with h5py.File(foreign / "results.h5", "w") as f:
        f.attrs["format_version"] = 1
        f.create_group("jobs")
        for name in ("head_curve", "dribble_curve", "head_table2"):
            f.create_dataset(f"summary/{name}", data=np.array([(b"uniform",)], dtype=[("group", "S8")]))
    for name, column in (("plot_head.py", "action"), ("plot_dribble.py", "episode_end"),
                         ("plot_difficulty.py", "cases_r08_within4_mean")):
        refused(tool(name, foreign, "--out", tmp_path / "x.png"), name, f"has no column {column}")
    no_uniform = tmp_path / "no_uniform"
    no_uniform.mkdir()
    with h5py.File(sweep / "results.h5", "r") as f:
        table = f["summary/head_table2"][()]
        attrs = dict(f.attrs)
    # Written by h5py, the file has no checksum block: read unchecked, as another tool's would be.
    with h5py.File(no_uniform / "results.h5", "w") as f:
        f.attrs.update(attrs)
        f.create_group("jobs")
        f.create_dataset("summary/head_table2",
                         data=table[[not g.startswith(b"uniform") for g in table["group"]]])
    refused(tool("plot_difficulty.py", no_uniform, "--out", tmp_path / "m.png"), "plot_difficulty.py",
            "no uniform rows")


# --- tools/plot_dribble.py ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def transfer_run(tmp_path_factory):
    """configs/transfer.ini cut to a few episodes, one seed and one learner: learners of both
    robots, each panel holding both robots' labels (well under a second)."""
    out = tmp_path_factory.mktemp("transfer") / "run"
    sets = ["run.seeds=1", "dribble.agents=rl,imitative", "sweep.dribble.beta=0.5", "dribble.episodes=4",
            "dribble.expert_episodes=4", "dribble.eval_episodes=2", "dribble.decay_episodes=2",
            "dribble.block=2"]
    subprocess.run([str(EXECUTABLE), "run", str(SOURCE_DIR / "configs" / "transfer.ini"),
                    *[a for s in sets for a in ("--set", s)], "--quiet", "--out", str(out)],
                   check=True, capture_output=True, timeout=120)
    return out


def test_plot_dribble_legends_stay_under_their_own_panels(transfer_run, tmp_path, monkeypatch):
    """Two columns of long labels ran into the next panel's legend."""
    fig = drawn_figure("plot_dribble", transfer_run, tmp_path, monkeypatch)
    fig.canvas.draw()
    legends = [ax.get_legend().get_window_extent() for ax in fig.axes if ax.get_legend()]
    assert len(legends) == 3  # two learner panels (one per expert read) and the experts'
    assert max(len(t.get_text()) for t in fig.axes[0].get_legend().get_texts()) > 40
    for left, right in zip(legends, legends[1:]):
        assert left.x1 <= right.x0, (left, right)
