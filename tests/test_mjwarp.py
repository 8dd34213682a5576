"""The mjwarp engine: MuJoCo Warp behind the one walking loop, against MuJoCo C at the same settings.

The MJWarp walks need the [warp] extra (skipped without it), run on the CPU here (about 3 ms per physics step:
a step of the default gait takes about 13 s) and are marked slow.  At a 1 ms timestep the two engines part by
1 % in the second step (the clamped 2 ms contact), so the walks keep the matched 0.2 ms.
"""

from __future__ import annotations

import importlib.util
import json
import sys

import numpy as np
import pytest

import walker_mj
from walker_mj.exceptions import WalkerError
from walker_mj.gait.robot_gait import as_robot_gait
from walker_mj.sim import mjwarp_batch, mjwarp_world
from walker_mj.sim.mujoco_settings import resolve

HAVE_WARP = importlib.util.find_spec("mujoco_warp") is not None and importlib.util.find_spec("warp") is not None
needs_warp = pytest.mark.skipif(not HAVE_WARP, reason="needs the [warp] extra (mujoco-warp, warp-lang)")

FAST = {"noslip_iterations": 0}
"""Settings of the walks: the matched contact with noslip off in both engines (the three-way validation's)."""


def test_missing_extra_is_one_line(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco_warp", None)  # import mujoco_warp now raises ImportError
    with pytest.raises(WalkerError) as err:
        mjwarp_world.require()
    assert "[warp] extra" in str(err.value) and "\n" not in str(err.value)


def test_device_names_are_checked():
    with pytest.raises(WalkerError, match="--device"):
        mjwarp_world.set_device("tpu")
    mjwarp_world.set_device(None)


def test_batches_share_all_but_the_per_world_settings():
    base = resolve("matched")
    sts = [
        base.replace(friction=0.6),
        base.replace(timestep=1e-4),
        base.replace(solref=(0.002, 1.0), slope_deg=2.0),
        base.replace(cone="elliptic"),
        base.replace(timestep=1e-4, friction=2.0),
    ]
    assert mjwarp_batch.batches(sts) == [[0, 2], [1, 4], [3]]


def test_map_batches_never_mix_robots_or_gaits():
    """The MJWarp map's batches: points of one robot and gait that differ only in per-world settings share one;
    another robot (RABBIT, as ``--robot rabbit`` gives the tasks), another gait or a timestep does not."""
    from walker_mj.study import mjwarp_map

    base = {"n_steps": 2, "tail": 1, "axis": "friction", "value": 0}
    tasks = [
        base | {"gait_spec": "default", "point": {"friction": 0.8}, "robot": "three-link", "other_robot": False},
        base | {"gait_spec": "default", "point": {"friction": 0.8}, "robot": "rabbit", "other_robot": False},
        base | {"gait_spec": "default", "point": {"friction": 2.0}, "robot": "rabbit", "other_robot": False},
        base
        | {"gait_spec": "speed_0.40.json", "point": {"friction": 2.0}, "robot": "three-link", "other_robot": False},
        base | {"gait_spec": "default", "point": {"friction": 2.0}},  # no robot key: the seed's walker
        base | {"gait_spec": "default", "point": {"timestep": 1e-4}, "robot": "rabbit", "other_robot": False},
    ]
    assert mjwarp_map.groups(tasks, range(len(tasks))) == [[0, 4], [1, 2], [3], [5]]


def test_lockstep_steps_every_running_world_together():
    """Worlds asking for 3, 7 and 5 physics steps (one also a mid-walk forward): one batch step serves every world
    still running, so the batch takes 7 steps, and every world gets exactly the steps it asked for."""
    import threading

    class Fake:
        nworld = 3

        def __init__(self):
            self.steps = self.forwards = 0
            self.n = np.zeros(3, dtype=int)

        def step(self):
            self.steps += 1
            self.n += 1

        def forward(self):
            self.forwards += 1

    fake = Fake()
    clock = mjwarp_batch.Lockstep(fake)
    got = [None] * 3

    def one(i, k):
        clock.forward(i)
        n0 = int(fake.n[i])
        for j in range(k):
            clock.step(i)
            if i == 2 and j == 1:
                clock.forward(i)
        got[i] = int(fake.n[i]) - n0
        clock.finish(i)

    threads = [threading.Thread(target=one, args=(i, k)) for i, k in enumerate((3, 7, 5))]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=30)
    assert got == [3, 7, 5] and fake.steps == 7 and fake.forwards >= 2


def test_the_batch_law_is_each_worlds_own_law_to_the_bit():
    """Two worlds of the seed's walker (the default and the 0.8 m/s gait on ``three_link.json``, their impact-aware
    corrections armed at different states) and a third unarmed, in one compiled evaluation: each gets its
    controller's own scalar law (the generic compiled law, corrected where armed) to the bit."""
    pytest.importorskip("numba")
    from walker_mj.control import build_controller
    from walker_mj.sim.mjwarp_law import BatchLaw, why_not

    law = BatchLaw(3)
    ctrls, states = [], {}
    for w, name in enumerate(("default", "speed-0.80", "default")):
        gait = as_robot_gait(walker_mj.load_gait(name))
        c = build_controller(gait, gait.default_gains, None, None)
        assert why_not(c) == "" and c.correction_phase == 0.2  # the seed's walker's default s_c
        q0, dq0 = gait.post_impact_state()
        if w < 2:
            c.on_impact(q0, dq0 * (1.0 + 0.05 * (w + 1)))  # off the orbit: the correction is not zero
            assert c.corr_packed is not None
        law.join(w, c)
        ctrls.append(c)
        states[w] = (*(q0 + 0.01 * (w + 1)), *(dq0 * 0.9))
    got = law.evaluate(states)
    for w, c in enumerate(ctrls):
        assert got[w] == tuple(c.scalar()(*states[w]))
    plain = build_controller(as_robot_gait(walker_mj.load_gait("default")), None, None, None)
    assert got[0] != tuple(plain.scalar()(*states[0]))  # the armed correction acted
    limited = build_controller(as_robot_gait(walker_mj.load_gait("default")), None, None, 40.0)
    assert "motor limit" in why_not(limited)


def test_device_flag_is_the_mjwarp_engines(capsys):
    from walker_mj.cli.main import main

    assert main(["simulate", "--engine", "mujoco", "--device", "cpu", "--steps", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("walker-mj: error:") and "--device" in err[0]


@needs_warp
@pytest.mark.slow
def test_mjwarp_walks_as_mujoco_c():
    """Two steps of the default gait: the same status as MuJoCo C and per-step periods within 0.1 %."""
    mjwarp_world.set_device("cpu")
    c = walker_mj.simulate("default", engine="mujoco", steps=2, settings=FAST)
    w = walker_mj.simulate("default", engine="mjwarp", steps=2, settings=FAST)
    assert w.status == c.status
    assert w.n_steps == c.n_steps == 2
    pc, pw = np.array(c.column("period")), np.array(w.column("period"))
    assert np.all(np.abs(pw / pc - 1.0) < 1e-3), (pc, pw)
    assert np.all(np.abs(np.array(w.column("dq1_minus")) / np.array(c.column("dq1_minus")) - 1.0) < 5e-3)
    assert w.info["mjwarp"]["precision"] == "float32" and w.info["mjwarp"]["device"] == "cpu"


@needs_warp
@pytest.mark.slow
def test_one_batch_equals_walks_one_by_one():
    """Two worlds of one batch with their own foot contact (the matched 0.5 ms / 6 and 20 ms / 1): each gives the records
    of its walk alone to the bit (the batch's compiled law against each world's scalar law alone), and each agrees
    with MuJoCo C at its settings (the per-world field acts)."""
    from walker_mj.sim.mjwarp_engine import run_many, settings_of

    mjwarp_world.set_device("cpu")
    gait = as_robot_gait(walker_mj.load_gait("default"))
    points = [FAST, {**FAST, "solref": [0.02, 1.0]}]
    sts = [settings_of(p)[0] for p in points]
    both = run_many(gait, 1, sts)
    alone = [run_many(gait, 1, [st])[0] for st in sts]
    c = [walker_mj.simulate("default", engine="mujoco", steps=1, settings=p) for p in points]
    for b, a, ref in zip(both, alone, c):
        assert b.status == a.status == ref.status
        assert [s.period for s in b.steps] == [s.period for s in a.steps]
        assert [s.dq_minus for s in b.steps] == [s.dq_minus for s in a.steps]
        assert np.all(np.abs(np.array(b.column("period")) / np.array(ref.column("period")) - 1.0) < 1e-3)
    assert both[0].info["mjwarp"]["nworld"] == 2 and alone[0].info["mjwarp"]["nworld"] == 1
    assert both[0].info["mjwarp"]["batch_law_calls"] > 500  # the batch's law ran (one call per control period)
    stiff, soft = (b.steps[0].impact_duration for b in both)
    assert soft > 3 * stiff  # the two contacts impact differently: the batch did not give both worlds one contact
    for b, ref in zip(both, c):
        assert abs(b.steps[0].impact_duration - ref.steps[0].impact_duration) <= 0.1 * ref.steps[0].impact_duration


@needs_warp
@pytest.mark.slow
def test_map_points_in_one_batch_resume_and_match_mujoco_c(tmp_path, monkeypatch):
    """Two map points (one batch) walked in MJWarp: the statuses of MuJoCo C's map at the same points, periods
    within 0.1 %; a second run resumes both from the journal without walking."""
    from walker_mj.study import mjwarp_map
    from walker_mj.study.measure import measure_point

    mjwarp_world.set_device("cpu")
    tasks = [
        {"gait_spec": "default", "point": p, "axis": "friction_pyramidal", "value": p["friction"], "n_steps": 2}
        | {"tail": 1}
        for p in ({"friction": 0.8, "noslip_iterations": 0}, {"friction": 2.0, "noslip_iterations": 0})
    ]
    assert mjwarp_map.groups(tasks, range(2)) == [[0, 1]]
    journal = tmp_path / "points.jsonl"
    got = mjwarp_map.run_points(tasks, journal=journal, progress=False)
    for t, w in zip(tasks, got):
        c = measure_point(**t)
        assert w["walk"]["status"] == c["walk"]["status"]
        assert abs(w["walk"]["period"] / c["walk"]["period"] - 1.0) < 1e-3
        assert w["engine"] == "mjwarp" and w["mjwarp"]["nworld"] == 2 and w["impact"]["engine"] == "mujoco"
        assert w["impact"]["dq_plus_error"] == c["impact"]["dq_plus_error"]  # MuJoCo C's, labelled so
        assert abs(w["impact_mjwarp"]["dq_plus_error"] - c["impact"]["dq_plus_error"]) < 0.01  # within 1 % of dq+
    monkeypatch.setattr(mjwarp_map, "run_many", lambda *a, **k: pytest.fail("resumed points were walked again"))
    assert mjwarp_map.run_points(tasks, journal=journal, resume=True, progress=False) == got


@needs_warp
@pytest.mark.slow
def test_cli_walks_rabbit_in_mjwarp_as_in_mujoco_c(capsys, tmp_path):
    """``walker-mj simulate --robot rabbit --engine mjwarp``: MuJoCo C's exit code and per-step periods within 0.1 %
    (the settings flags reach the engine: noslip off in both)."""
    from walker_mj.cli.main import main

    codes, periods = [], []
    for eng in ("mujoco", "mjwarp"):
        out = tmp_path / f"{eng}.json"
        flags = ["--device", "cpu"] if eng == "mjwarp" else []
        argv = ["simulate", "--robot", "rabbit", "--engine", eng, "--steps", "2", "--noslip", "0", "--quiet"]
        codes.append(main([*argv, *flags, "--out", str(out)]))
        periods.append([s["period"] for s in json.loads(out.read_text())["steps"]])
    mjwarp_world.set_device(None)
    assert codes[0] == codes[1]
    assert len(periods[0]) == len(periods[1]) == 2
    assert np.all(np.abs(np.array(periods[1]) / np.array(periods[0]) - 1.0) < 1e-3)
    assert "status:" in capsys.readouterr().out


@needs_warp
@pytest.mark.slow
def test_the_gpu_data_path_walks_as_the_zero_copy_one(monkeypatch):
    """Host copies synced around every batch step (the GPU's data path, here on the CPU) give the records of the
    CPU's zero-copy views to the bit."""
    mjwarp_world.set_device("cpu")
    runs = []
    for copies in (False, True):
        monkeypatch.setattr(
            mjwarp_batch, "Worlds", lambda model, n, copies=copies: mjwarp_world.Worlds(model, n, copies=copies)
        )
        runs.append(walker_mj.simulate("default", engine="mjwarp", steps=1, settings=FAST))
    assert runs[0].status == runs[1].status and runs[0].n_steps == 1
    dump = lambda run: json.dumps([s.to_dict() for s in run.steps])  # noqa: E731  (nan-safe: as text)
    assert dump(runs[0]) == dump(runs[1])


@needs_warp
def test_a_missing_gpu_is_one_line():
    wp, _ = mjwarp_world.require()
    if wp.is_cuda_available():
        pytest.skip("a CUDA device is present")
    mjwarp_world.set_device("cuda")
    try:
        with pytest.raises(WalkerError, match="not available here") as err:
            mjwarp_world.device()
        assert "\n" not in str(err.value)
    finally:
        mjwarp_world.set_device(None)
