"""Many walks as worlds of one MJWarp batch: one ``mjw.step`` advances them all, the one loop judges each.

Every world runs the one walking loop (:func:`walker_mj.walk.loop.walk`) on its own
:class:`~walker_mj.sim.mjwarp_plant.MjwarpPlant`, in a thread of its own; the worlds' physics steps meet in
:class:`Lockstep`: when every walk still running waits for its next physics step, one ``mjw.step`` takes all of them
(a walk that has ended is stepped along and ignored).  A world's controls, resets and first-contact rewind touch only
its own rows, so a world walks as it would alone (``tests/test_mjwarp.py`` checks a batch against walks one by one).
The worlds of a batch share everything but :data:`~walker_mj.sim.mjwarp_world.BATCHED` (the foot contact's solref,
solimp and friction) and gravity (the ground slope): :func:`group_key` says which settings may share a batch.
"""

from __future__ import annotations

import threading

import numpy as np

from walker_mj.exceptions import WalkerError
from walker_mj.sim.mujoco_robot import RobotWalker
from walker_mj.sim.mjwarp_law import BatchLaw, batched
from walker_mj.sim.mjwarp_plant import MjwarpPlant
from walker_mj.sim.mjwarp_world import BATCHED, Worlds
from walker_mj.walk.loop import walk

PER_WORLD = ("solref", "solimp", "friction", "slope_deg")
"""The settings (:class:`~walker_mj.sim.mujoco_settings.MujocoSettings` fields) that may differ within a batch."""


def group_key(settings) -> str:
    """The settings a batch must share: all but :data:`PER_WORLD` (and the name)."""
    d = settings.to_dict()
    for k in (*PER_WORLD, "name"):
        d.pop(k, None)
    return repr(sorted(d.items()))


def batches(settings_list) -> list[list[int]]:
    """Indices of ``settings_list`` grouped into batches (:func:`group_key`), in first-seen order."""
    groups: dict[str, list[int]] = {}
    for i, st in enumerate(settings_list):
        groups.setdefault(group_key(st), []).append(i)
    return list(groups.values())


class Lockstep:
    """The clock of a batch walked by one thread per world: a step waits for every running walk's step."""

    def __init__(self, worlds: Worlds) -> None:
        self.worlds = worlds
        self.live = set(range(worlds.nworld))
        self.waiting: dict[int, str] = {}
        self.round = 0
        self.cond = threading.Condition()
        self.steps = 0
        self.batch_law = BatchLaw(worlds.nworld)
        self.law_in: dict[int, tuple] = {}
        self.law_out: dict[int, tuple] = {}

    def _request(self, world: int, kind: str, state=None) -> None:
        with self.cond:
            self.waiting[world] = kind
            if state is not None:
                self.law_in[world] = state
            self._maybe_run()
            while world in self.waiting:  # a round removes the requests it served
                self.cond.wait()

    def _maybe_run(self) -> None:
        if not self.live or len(self.waiting) < len(self.live):
            return
        fwd = [w for w, k in self.waiting.items() if k == "forward"]
        laws = [w for w, k in self.waiting.items() if k == "law"]
        if fwd:  # starts: forward dynamics recompute every world's readings of its own (unchanged) state
            self.worlds.forward()
            for w in fwd:
                del self.waiting[w]
        elif laws:  # the control periods' torques of every world that asks, in one evaluation
            self.law_out.update(self.batch_law.evaluate({w: self.law_in.pop(w) for w in laws}))
            for w in laws:
                del self.waiting[w]
        else:
            self.worlds.step()
            self.steps += 1
            self.waiting.clear()
        self.round += 1
        self.cond.notify_all()

    def step(self, world: int) -> None:
        self._request(world, "step")

    def forward(self, world: int) -> None:
        self._request(world, "forward")

    def law(self, world: int, state) -> tuple:
        """World ``world``'s torques (u...) at ``state`` (q..., dq...) from the batch's law
        (:mod:`walker_mj.sim.mjwarp_law`)."""
        self._request(world, "law", tuple(state))
        with self.cond:
            return self.law_out.pop(world)

    def finish(self, world: int) -> None:
        """World ``world``'s walk has ended: the others no longer wait for it."""
        with self.cond:
            self.live.discard(world)
            self.waiting.pop(world, None)
            self._maybe_run()


def walk_batch(walkers, make_walk) -> list:
    """Walk ``walkers`` (MuJoCo C walkers whose settings share one :func:`group_key`) as the worlds of one batch: the
    first one's model put on the device, each world's :data:`~walker_mj.sim.mjwarp_world.BATCHED` fields and gravity
    from its own; ``make_walk(index, plant) -> RunResult`` walks one world's plant (the one loop).  One RunResult per
    walker, in order; a walk that raised is re-raised here after the batch."""
    if not walkers:
        return []
    if len({group_key(w.settings) for w in walkers}) > 1:
        raise WalkerError("walk_batch: the walkers' settings differ beyond the per-world fields")
    worlds = Worlds(walkers[0].model, len(walkers))
    for i, w in enumerate(walkers):
        for f in BATCHED:
            worlds.set_field(f, i, getattr(w.model, f))
        worlds.set_field("gravity", i, np.asarray(w.model.opt.gravity))
    if len(walkers) == 1:
        return [make_walk(0, MjwarpPlant(worlds, 0, walkers[0]))]
    clock = Lockstep(worlds)
    results, errors = [None] * len(walkers), [None] * len(walkers)

    def one(i: int) -> None:
        try:
            results[i] = make_walk(i, MjwarpPlant(worlds, i, walkers[i], clock))
        except BaseException as exc:  # noqa: BLE001  (re-raised in the caller's thread)
            errors[i] = exc
        finally:
            clock.finish(i)

    threads = [threading.Thread(target=one, args=(i,), daemon=True) for i in range(len(walkers))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for exc in (e for e in errors if e is not None):
        raise exc
    for r in results:  # batch_law_calls: control periods whose torques came from one evaluation for all that asked
        r.info.setdefault("mjwarp", {}).update(batch_steps=clock.steps, batch_law_calls=clock.batch_law.calls)
    return results


def walk_settings(gait, settings_list, steps: int, ctrl_of, options, reference, progress=None) -> list:
    """Walk ``gait`` (a :class:`~walker_mj.gait.robot_gait.RobotGait`) ``steps`` steps at each of ``settings_list``
    in batches of :func:`batches`; ``ctrl_of(settings)`` gives a world's controller (``progress``: the loop's, once
    per walked step of every world).  One RunResult per settings, in order."""
    walkers = [walker_of(gait, st) for st in settings_list]
    out: list = [None] * len(walkers)
    for group in batches(settings_list):

        def make(k, plant, group=group):
            ctrl = ctrl_of(settings_list[group[k]])
            if isinstance(plant.clock, Lockstep):  # a batch of several worlds: the law evaluated with the others'
                ctrl = batched(ctrl, k, plant.clock, plant.clock.batch_law)
            return walk(plant, ctrl, *gait.post_impact_state(), steps, options, progress=progress, reference=reference)

        for k, run in zip(group, walk_batch([walkers[k] for k in group], make)):
            out[k] = run
    return out


def walker_of(gait, settings) -> RobotWalker:
    """The MuJoCo C walker of ``gait``'s robot (its generated MJCF) under ``settings``: its model is what MJWarp
    walks."""
    return RobotWalker(gait.plant, settings)
