"""headstart.make and VectorEnv: the Gymnasium API, the farm's episodes, thread independence."""

import math
import os

import numpy as np
import pytest

import headstart
from conftest import SMALL_RUN_INI


@pytest.fixture(scope="module")
def dribble():
    return headstart.make("dribble", config=SMALL_RUN_INI, job="dribble-rl-s00")


# The policy's inputs (ball_bearing, ball_distance, goal_bearing) from the env's raw observation.
POLICY_INPUTS = ["ball_bearing_rad", "ball_range_m", "goal_bearing_rad"]


def policy_input(env, raw):
    return [raw[env.raw_names.index(name)] for name in POLICY_INPUTS]


def rollout(env, policy, seed=None, options=None):
    obs, info = env.reset(seed=seed, options=options)
    steps = []
    done = False
    while not done:
        x = policy_input(env, info["raw"])
        assert policy.state(x) == obs  # the env encodes its state as the exported policy does
        action = policy.greedy(x, info["action_mask"])
        obs, reward, terminated, truncated, info = env.step(action)
        steps.append((action, reward, obs))
        done = terminated or truncated
    return steps, info


def test_api_types_and_spaces(dribble):
    assert dribble.action_space.n == len(dribble.actions) == 5
    obs, info = dribble.reset(seed=5)
    assert isinstance(obs, int) and dribble.observation_space.contains(obs)
    assert set(info) >= {"action_mask", "raw", "episode", "seed_index", "run_seed", "diverged"}
    assert info["action_mask"].dtype == bool and info["action_mask"].shape == (5,)
    assert info["raw"].shape == (len(dribble.raw_names),) and info["episode"] == 0
    # The README's sample: the mask as int8 (what gymnasium's Discrete.sample takes), only allowed
    # actions drawn.
    mask = np.zeros(5, dtype=bool)
    mask[[1, 3]] = True
    assert {int(dribble.action_space.sample(mask.astype(np.int8))) for _ in range(50)} == {1, 3}
    result = dribble.step(0)
    assert len(result) == 5
    obs, reward, terminated, truncated, info = result
    assert isinstance(reward, float) and isinstance(terminated, bool) and isinstance(truncated, bool)
    assert dribble.observation_space.contains(obs)
    frame = dribble.render()
    assert len(frame["robots"]) >= 1 and frame["robots"][0]["kind"] == "robosapien"
    assert len(frame["ball_position_m"]) == 3


def test_head_env_has_a_box_state():
    env = headstart.make("head", config=SMALL_RUN_INI)
    obs, info = env.reset(seed=5)
    assert obs.shape == env.observation_space.shape == (10,)
    assert env.observation_space.contains(obs)
    assert env.actions == ["post1", "post2", "post3", "post4", "ball"]
    done, n = False, 0
    while not done:
        action = int(np.flatnonzero(info["action_mask"])[0])
        obs, reward, terminated, truncated, info = env.step(action)
        assert env.observation_space.contains(obs)
        done, n = terminated or truncated, n + 1
    assert truncated and not terminated  # a phase's decision budget is a truncation
    assert info["record"]["decisions"] == n


def test_same_key_same_episode_and_seeding(dribble, small_run):
    policy = headstart.load_policy(small_run / "dribble.policy")
    a, info_a = rollout(dribble, policy, seed=5, options={"episode": 9})
    b, info_b = rollout(dribble, policy, seed=5, options={"episode": 9})
    assert a == b and info_a["record"] == info_b["record"]
    c, _ = rollout(dribble, policy, seed=6, options={"episode": 9})
    assert c != a
    dribble.reset(seed=5)
    _, info = dribble.reset()
    assert info["episode"] == 1  # a reset without options takes the next episode
    # info names the episode being played, as reset was given it, on reset and on every step
    _, info = dribble.reset(seed=3, options={"seed_index": 1, "episode": 2})
    assert (info["run_seed"], info["seed_index"], info["episode"]) == (3, 1, 2)
    *_, info = dribble.step(int(np.flatnonzero(info["action_mask"])[0]))
    assert (info["run_seed"], info["seed_index"], info["episode"]) == (3, 1, 2)


def test_env_rollout_equals_the_farms_episode_row(dribble, small_run):
    """The RL expert's greedy test episodes (8 training, then 4 tests) replayed from Python with
    the exported table give the farm's rows."""
    policy = headstart.load_policy(small_run / "dribble.policy")
    rows = headstart.open(small_run).episodes("dribble-rl-s00")
    tests = rows[rows["phase"] == "test"]
    assert len(tests) == 4
    for row in tests.itertuples():
        steps, info = rollout(dribble, policy, seed=5, options={"seed_index": 0, "episode": row.episode})
        record = info["record"]
        assert record["phase"] == "test"
        assert record["decisions"] == row.decisions == len(steps)
        assert record["return"] == rows.loc[row.Index, "return"]
        assert record["goals"] == row.goals and record["sim_seconds"] == row.sim_seconds
        for name, value in record["measurements"]:
            stored = rows.loc[row.Index, name]
            assert value == stored or (math.isnan(value) and math.isnan(stored)), name


def test_bad_input_raises_the_cli_messages(dribble):
    with pytest.raises(KeyError, match="did you mean dribble.beta"):
        headstart.make("dribble", overrides={"dribble.bta": 0.5})
    with pytest.raises(ValueError, match="dribble.episode_seconds"):
        headstart.make("dribble", overrides={"dribble.episode_seconds": -3})
    with pytest.raises(ValueError, match="robosapien, humanoid|robosapien"):
        headstart.make("dribble", robot="nao")
    with pytest.raises(KeyError, match="unknown task 'kick'"):
        headstart.make("kick")
    with pytest.raises(KeyError, match="no such dribble job"):
        headstart.make("dribble", config=SMALL_RUN_INI, job="dribble-nope-s00")
    dribble.reset(seed=5, options={"episode": 0})
    with pytest.raises(ValueError, match=r"action 7 out of range: allowed 0 to 4 \(0 walk_slow"):
        dribble.step(7)
    with pytest.raises(ValueError, match="action index"):
        dribble.step(1.5)
    # Beyond int64: out of range, as 7 is (it was pybind's TypeError about argument types).
    for huge in (2**70, np.uint64(2**64 - 1)):
        with pytest.raises(ValueError, match=f"action {int(huge)} is out of range"):
            dribble.step(huge)
    with pytest.raises(ValueError, match=r"episode = 9223372036854775807: allowed an integer"):
        dribble.reset(options={"episode": 2**63 - 1})  # its next reset() would overflow
    with pytest.raises(ValueError, match="seed_index = -1"):
        dribble.reset(options={"seed_index": -1})
    # Bad seeds and episodes are ValueErrors naming them, and leave the env as it was.
    before = (dribble.run_seed, dribble.seed_index)
    for seed, options, message in [(-1, None, r"seed = -1: allowed an integer 0 \.\. 9"),
                                   (2**70, None, "seed = 1180591620717411303424"),
                                   (1.5, None, "seed = 1.5"),
                                   (None, {"episode": -1}, "episode = -1"),
                                   (None, {"seed_index": "0"}, "seed_index = '0'")]:
        with pytest.raises(ValueError, match=message):
            dribble.reset(seed=seed, options=options)
        assert (dribble.run_seed, dribble.seed_index) == before
    dribble.reset()  # still usable
    with pytest.raises(ValueError, match="seed = -1"):
        headstart.VectorEnv("dribble", 1, config=SMALL_RUN_INI).reset(seed=-1)
    with pytest.raises(KeyError, match="unknown episodes"):
        dribble.reset(options={"episodes": 3})
    dribble.reset(seed=5, options={"seed_index": 0, "episode": 0})
    done = False
    while not done:
        _, _, terminated, truncated, _ = dribble.step(4)  # stop: the time limit ends it
        done = terminated or truncated
    with pytest.raises(ValueError, match=r"the episode is over \((terminated|truncated)\)"):
        dribble.step(0)


def vector_run(threads, steps=60):
    envs = headstart.VectorEnv("dribble", num_envs=4, threads=threads, config=SMALL_RUN_INI,
                               job="dribble-scratch-s00")
    obs, info = envs.reset(seed=5)
    rng = np.random.default_rng(1)
    trace = [obs.copy()]
    for _ in range(steps):
        mask = info["action_mask"]
        actions = np.array([rng.choice(np.flatnonzero(m)) for m in mask])
        obs, rewards, terminated, truncated, info = envs.step(actions)
        trace += [obs.copy(), rewards.copy(), terminated.copy(), truncated.copy(), info["episode"].copy()]
    return trace, envs.records()


def test_vector_env_is_independent_of_threads():
    one, records_one = vector_run(1)
    for threads in (2, 3):  # 3: more threads than the 4 worlds split evenly
        other, records_other = vector_run(threads)
        assert len(records_one) > 0 and records_one == records_other
        for a, b in zip(one, other):
            np.testing.assert_array_equal(a, b)


def test_the_default_job_is_the_first_learner():
    # small_run.ini's dribble jobs start with the experts fsm and rl; their protocol (training,
    # then test passes) is not a learner's.
    assert headstart.make("dribble", config=SMALL_RUN_INI).job == "dribble-scratch-s00"
    assert headstart.VectorEnv("dribble", num_envs=1, config=SMALL_RUN_INI).job == "dribble-scratch-s00"
    assert headstart.make("head", config=SMALL_RUN_INI).job == "head-uniform-s00"
    experts_only = headstart.make("dribble", config=SMALL_RUN_INI, overrides={"dribble.agents": "fsm"})
    assert experts_only.job == "dribble-fsm-s00"


def test_vector_env_autoresets_on_the_next_step_and_matches_single_envs():
    envs = headstart.VectorEnv("dribble", num_envs=2, threads=2, config=SMALL_RUN_INI,
                               job="dribble-scratch-s00")
    single = headstart.make("dribble", config=SMALL_RUN_INI, job="dribble-scratch-s00")
    obs, info = envs.reset(seed=5)
    assert obs.shape == (2,) and obs.dtype == np.int64 and list(info["episode"]) == [0, 1]
    s1, _ = single.reset(seed=5, options={"episode": 1})
    assert obs[1] == s1
    ended = False
    for _ in range(200):
        obs, rewards, terminated, truncated, info = envs.step(np.array([4, 4]))
        if not ended:
            s1, r1, t1, u1, _ = single.step(4)
            assert (obs[1], rewards[1], terminated[1], truncated[1]) == (s1, r1, t1, u1)
        if terminated[1] or truncated[1]:
            ended = True
            obs, rewards, terminated, truncated, info = envs.step(np.array([4, 4]))
            assert rewards[1] == 0.0 and not terminated[1] and not truncated[1]
            assert info["episode"][1] == 3  # world 1 runs episodes 1, 3, 5, ...
            s3, _ = single.reset(options={"episode": 3})
            assert obs[1] == s3
            break
    assert ended
    with pytest.raises(ValueError, match=r"world 0: action 9 out of range"):
        envs.step(np.array([9, 0]))
    with pytest.raises(ValueError, match="give 2 action indices"):
        envs.step(np.array([0, 0, 0]))
    with pytest.raises(ValueError, match=r"world 1: action 18446744073709551615 is out of range"):
        envs.step(np.array([0, 2**64 - 1], dtype=np.uint64))  # was wrapped to -1


def test_vector_env_threads_are_checked_before_any_world_is_built(monkeypatch):
    # The C++ pool starts every thread asked for: a bad count must not reach it.
    built = []
    real = headstart.envs._headstart.VectorTaskEnv
    monkeypatch.setattr(headstart.envs._headstart, "VectorTaskEnv",
                        lambda *args: built.append(args) or real(*args))
    for threads in (100000, 1025, -1, 1.5, True, "2", None):
        with pytest.raises(ValueError, match=r"threads = .*: allowed an integer 0 \.\. 1024 \(0 = all cores\)"):
            headstart.VectorEnv("dribble", num_envs=2, threads=threads, config=SMALL_RUN_INI)
    assert built == []
    all_cores = headstart.VectorEnv("dribble", num_envs=2, threads=0, config=SMALL_RUN_INI)
    assert all_cores.threads == (os.cpu_count() or 1) and built[-1][-1] == all_cores.threads
    assert headstart.VectorEnv("dribble", num_envs=2, threads=np.int64(3), config=SMALL_RUN_INI).threads == 3


@pytest.mark.parametrize("task, shape, dtype", [("dribble", (3,), np.int64), ("head", (3, 10), np.float64)])
def test_vector_env_has_gymnasiums_single_and_batched_spaces(task, shape, dtype):
    envs = headstart.VectorEnv(task, num_envs=3, config=SMALL_RUN_INI)
    single = headstart.make(task, config=SMALL_RUN_INI)
    assert envs.single_action_space == single.action_space
    assert envs.single_observation_space == single.observation_space
    assert envs.action_space.shape == (3,) and envs.action_space.dtype == np.int64
    assert list(envs.action_space.low) == [0] * 3 and list(envs.action_space.high) == [4] * 3
    assert envs.observation_space.shape == shape and envs.observation_space.dtype == dtype
    obs, info = envs.reset(seed=5)
    assert obs.shape == shape and envs.observation_space.contains(obs)
    for _ in range(3):
        obs, *_ = envs.step(np.array([int(np.flatnonzero(m)[0]) for m in info["action_mask"]]))
        assert envs.observation_space.contains(obs)
    if task == "dribble":
        assert not envs.observation_space.contains(obs + single.observation_space.n)
    else:
        low, high = single.observation_space.low, single.observation_space.high
        np.testing.assert_array_equal(envs.observation_space.low, np.tile(low, (3, 1)))
        np.testing.assert_array_equal(envs.observation_space.high, np.tile(high, (3, 1)))
    # Samples of the batched action space are action indices, every index reachable.
    envs.action_space.seed(0)
    samples = np.array([envs.action_space.sample() for _ in range(100)])
    assert samples.dtype.kind == "i" and set(samples.ravel()) == set(range(5))
    assert envs.action_space.contains(samples[0]) and not envs.action_space.contains(samples[0] + 0.5)


def test_bad_counts_and_overrides_are_clear_python_errors():
    for bad in (0, -1, 10**12, 2.0, True):
        with pytest.raises(ValueError, match="num_envs"):
            headstart.VectorEnv("dribble", num_envs=bad, config=SMALL_RUN_INI)
    with pytest.raises(TypeError, match=r"overrides: give a dict"):
        headstart.load_config(SMALL_RUN_INI, ["run.seeds=3"])
    with pytest.raises(TypeError, match=r"overrides: give a dict"):
        headstart.make("dribble", config=SMALL_RUN_INI, overrides=["run.seeds=3"])
    with pytest.raises(TypeError, match=r"overrides: keys are 'section.key' strings, got int 3"):
        headstart.load_config(None, {3: 3})


def test_head_env_past_its_schedule_is_a_value_error_that_changes_nothing():
    """A head job has a fixed schedule (small_run.ini: 1 soccer, 2 fixed-start, 3 test positions):
    a reset past it names the allowed episodes, and the episode that was running goes on."""
    env = headstart.make("head", config=SMALL_RUN_INI)
    _, info = env.reset(seed=3, options={"episode": 5})
    before = env.render()
    with pytest.raises(ValueError, match=r"episode = 6: a head job has 6 episodes .*allowed 0 \.\. 5"):
        env.reset()
    with pytest.raises(ValueError, match="episode = 1000000"):
        env.reset(options={"episode": 10**6})
    assert env.episode == 5
    assert env.render()["time_s"] == before["time_s"]
    _, _, _, _, info = env.step(int(np.flatnonzero(info["action_mask"])[0]))
    assert info["episode"] == 5
    # A VectorEnv's reset checks every world's first episode before any world moves.
    with pytest.raises(ValueError, match="world 6: episode = 6"):
        headstart.VectorEnv("head", num_envs=8, threads=1, config=SMALL_RUN_INI).reset(seed=1)


def test_a_head_vector_env_plays_every_episode_of_its_job():
    """A world with no next episode refused every later step of the batch, so a head job's
    episodes could not all be collected (small_run.ini: 6 episodes; 6 and 4 worlds). Such a world
    is exhausted now: it waits, reward 0, while the others finish theirs; then step() refuses."""
    single = headstart.make("head", config=SMALL_RUN_INI)
    single.reset(seed=2)
    expected = {}
    for episode in range(6):
        _, info = single.reset(seed=2, options={"episode": episode})
        done = False
        while not done:
            _, _, term, trunc, info = single.step(int(np.flatnonzero(info["action_mask"])[0]))
            done = term or trunc
        expected[episode] = info["record"]
    def play(envs):
        _, info = envs.reset(seed=2)
        assert not info["exhausted"].any()
        records = []
        with pytest.raises(ValueError, match="every world has played its last episode of job"):
            for _ in range(10_000):  # bounded; the episodes end long before
                actions = np.array([np.flatnonzero(m)[0] for m in info["action_mask"]])
                _, rewards, term, trunc, info = envs.step(actions)
                assert not (rewards[info["exhausted"]] != 0).any()
                assert not (term | trunc)[info["exhausted"]].any()
                records += envs.records()
        with pytest.raises(ValueError, match="call reset"):  # and stays so until a reset
            envs.step(np.zeros(envs.num_envs, dtype=np.int64))
        return records

    for worlds in (6, 4):
        envs = headstart.VectorEnv("head", num_envs=worlds, threads=1, config=SMALL_RUN_INI)
        records = play(envs)
        assert sorted(r["episode"] for r in records) == list(range(6))
        for r in records:  # the same episodes as one env plays them
            assert r["world"] == r["episode"] % worlds
            assert r["return"] == expected[r["episode"]]["return"], (worlds, r["episode"])
        # A reset starts over: nothing is exhausted, and the same episodes come again; on two
        # threads too.
        assert [r["return"] for r in play(envs)] == [r["return"] for r in records]
        threaded = headstart.VectorEnv("head", num_envs=worlds, threads=2, config=SMALL_RUN_INI)
        assert [(r["world"], r["return"]) for r in play(threaded)] == \
            [(r["world"], r["return"]) for r in records]


def test_one_env_used_from_two_threads_is_refused_not_a_crash():
    """The worlds of one env are not made to be stepped at once: a second thread gets a ValueError
    (it crashed the process with a double free before), and the first goes on undisturbed."""
    import threading

    envs = headstart.VectorEnv("dribble", num_envs=4, threads=2, config=SMALL_RUN_INI)
    envs.reset(seed=1)
    refused, stepped = [], []

    def run():
        for _ in range(100):
            try:
                envs.step(np.zeros(4, dtype=np.int64))
                stepped.append(1)
            except ValueError as error:
                refused.append(str(error))

    threads = [threading.Thread(target=run) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120)
    assert len(stepped) + len(refused) == 200
    assert stepped, "neither thread stepped"
    assert all("being reset or stepped by another thread" in m for m in refused)


def test_interpreter_exit_with_a_thread_inside_step_is_clean(tmp_path):
    """A daemon thread still stepping when Python exits is ended by the interpreter; that must not
    abort the process (it did in 9 of 10 runs: 'terminate called without an active exception')."""
    import subprocess
    import sys

    script = tmp_path / "daemon.py"
    script.write_text(
        "import threading, time, headstart\n"
        f"env = headstart.make('dribble', config={str(SMALL_RUN_INI)!r})\n"
        "env.reset(seed=1)\n"
        "def run():\n"
        "    while True:\n"
        "        _, _, terminated, truncated, _ = env.step(0)\n"
        "        if terminated or truncated:\n"
        "            env.reset()\n"
        "threading.Thread(target=run, daemon=True).start()\n"
        "time.sleep(0.3)\n")
    for _ in range(3):
        done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                              timeout=120, env=dict(os.environ))
        assert done.returncode == 0, done.stderr[-500:]
