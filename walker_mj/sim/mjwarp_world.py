"""MuJoCo Warp (MJWarp) worlds: one compiled MuJoCo model put on a Warp device as ``nworld`` worlds of one batch.

:class:`Worlds` holds the device model and data and gives each world's state, motors, feet's readings and foot
switches, and the physics step of the whole batch (``mjw.step``: every world at once).  The MuJoCo C model is the
project's one loader's (:class:`~walker_mj.sim.mujoco_robot.RobotWalker`: the robot's generated MJCF) under the walk's
settings, so MJWarp walks the same model.  What differs from MuJoCo C, and how it is handled (never dropped silently):

* MJWarp filters collision pairs when the model is put on the device, so a foot's floor collision is switched at run
  time through its per-world ``geom_margin`` (:data:`OFF_MARGIN`: no contact can be generated), not ``contype``;
* MJWarp computes in float32; its clock ``d.time`` drifts from ``n * dt`` by milliseconds over a walk (8.5 ms after
  17 s), so each world keeps its own step count and its time is ``n * dt`` in float64 (MJWarp's clock reported beside);
* MJWarp raises no MuJoCo warnings: a diverging world shows as a non-finite state (the loop's ``diverged``);
* a setting MJWarp cannot run (``put_model`` raises ``NotImplementedError``) is refused in one line.

mujoco_warp and warp-lang are the optional ``[warp]`` extra: :func:`require` refuses in one line without them.
"""

from __future__ import annotations

import importlib
import os
import threading

import mujoco
import numpy as np

from walker_mj.exceptions import WalkerError
from walker_mj.provenance import _version

OFF_MARGIN = -1.0e3
"""A foot's ``geom_margin`` while its floor collision is off [m]: a contact needs a distance below the margin."""

DEVICES = ("cpu", "cuda")
"""Device names ``--device`` takes (``cuda`` is Warp's first GPU; ``cuda:N`` picks one)."""

DEVICE_ENV = "WALKER_MJ_WARP_DEVICE"
"""Environment variable naming the device when no ``--device`` is given (else Warp's default device)."""

_device: str | None = None
"""The device chosen by :func:`set_device` (None: the environment variable, else Warp's default)."""


def require():
    """``(warp, mujoco_warp)``, imported quietly; a :class:`WalkerError` in one line where the extra is missing."""
    try:
        wp = importlib.import_module("warp")  # deferred: an optional, heavy extra (Warp starts its runtime)
        # before Warp starts: no banner, no module-load lines, no CUDA-driver notice on a CPU machine (errors only)
        wp.config.quiet = True
        if hasattr(wp, "LOG_ERROR"):  # warp-lang 1.20's switch (quiet is the older one)
            wp.config.log_level = wp.LOG_ERROR
        mjw = importlib.import_module("mujoco_warp")
    except ImportError as exc:
        raise WalkerError(
            f"the mjwarp engine needs the [warp] extra (pip install 'walker_mj[warp]'): {exc.msg}"
        ) from None
    return wp, mjw


def versions() -> dict:
    """The installed versions of mujoco_warp and warp-lang (None: not installed), for result stamps."""
    return {"mujoco_warp": _version("mujoco-warp"), "warp": _version("warp-lang")}


def set_device(name: str | None) -> None:
    """Choose the Warp device of every later MJWarp walk (``cpu``, ``cuda``, ``cuda:N``; None: the default)."""
    if name is not None and name.split(":")[0] not in DEVICES:
        raise WalkerError(f"--device must be one of {', '.join(DEVICES)} (or cuda:N), got {name!r}")
    global _device
    _device = name


def device() -> str:
    """The Warp device MJWarp walks run on (checked: a missing GPU is refused in one line)."""
    wp, _ = require()
    name = _device or os.environ.get(DEVICE_ENV) or str(wp.get_preferred_device())
    if name.startswith("cuda") and not wp.is_cuda_available():  # asked before Warp's own CUDA errors are printed
        raise WalkerError(f"Warp device {name!r} is not available here (no CUDA device or driver): use --device cpu")
    try:
        return str(wp.get_device(name))
    except (RuntimeError, ValueError) as exc:
        raise WalkerError(f"Warp device {name!r} is not available here ({exc})") from None


NCON, NJ = 8, 64
"""Contacts per world (a biped has two feet on one floor) and constraint rows per world MJWarp allocates."""

BATCHED = ("geom_margin", "geom_solref", "geom_solimp", "geom_friction")
"""The model fields every world holds its own copy of (the foot switch; the map's per-world contact)."""

OPTION_BATCHED = ("gravity",)
"""The options every world holds its own copy of (MJWarp indexes them by world: the ground slope)."""


class Worlds:
    """``nworld`` copies of one compiled MuJoCo ``model`` (its settings the walk's) on Warp device ``dev`` (default
    :func:`device`), stepped together: ``m``, ``d`` MJWarp's model and data, ``dt`` the timestep [s], ``n`` physics
    steps taken per world (float64 clock).  The host reads a device array once per batch step (a copy on a GPU, the
    memory itself on the CPU; ``copies``: copies on the CPU too, the GPU's data path for tests) and writes into that
    copy; the arrays written are copied back before the next device work (:meth:`sync`)."""

    def __init__(self, model: mujoco.MjModel, nworld: int = 1, dev: str | None = None, copies: bool = False) -> None:
        self.wp, self.mjw = require()
        self.device = dev or device()
        self.model, self.nworld = model, int(nworld)
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        with self.wp.ScopedDevice(self.device):
            try:
                self.m = self.mjw.put_model(model, batch_sizes={f: self.nworld for f in BATCHED})
                for f in OPTION_BATCHED:  # put_model batches Model fields only: the options' rows are tiled here
                    arr = getattr(self.m.opt, f)
                    setattr(self.m.opt, f, self.wp.array(np.repeat(arr.numpy(), self.nworld, 0), dtype=arr.dtype))
            except NotImplementedError as exc:
                raise WalkerError(f"MJWarp cannot run these settings: {exc}") from None
            self.d = self.mjw.put_data(model, data, nworld=self.nworld, naconmax=NCON * self.nworld, njmax=NJ)
        self.dt = float(model.opt.timestep)
        self.n = np.zeros(self.nworld, dtype=np.int64)
        self.host = self.device == "cpu" and not copies  # zero-copy numpy views of the device memory
        self._cache: dict[int, tuple] = {}  # id(array) -> (array, host copy) of this batch step
        self._dirty: dict[int, object] = {}  # id(array) -> array written since the last device work
        self._margin = self.m.geom_margin.numpy().copy()
        self._ids = self.wp.zeros(model.ngeom * 4, dtype=int, device=self.device)
        self._out = self.wp.zeros(model.ngeom * 4, dtype=self.wp.spatial_vector, device=self.device)
        self._force_lock = threading.Lock()  # _ids and _out are shared by the worlds' threads (mjwarp_batch)

    # ------------------------------------------------------------------ host views of the device arrays
    def view(self, arr) -> np.ndarray:
        """The host side of a Warp array: on the CPU its memory itself, else a copy taken once per batch step."""
        if self.host:
            return arr.numpy()
        hit = self._cache.get(id(arr))
        if hit is None:  # setdefault: two worlds' threads reading at once share one copy (atomic under the GIL)
            hit = self._cache.setdefault(id(arr), (arr, arr.numpy().copy()))
        return hit[1]

    def write(self, arr, world: int, value) -> None:
        """Write ``value`` into world ``world``'s row of ``arr`` (copied to the device before the next device work)."""
        self.view(arr)[world] = value
        if not self.host:
            self._dirty[id(arr)] = arr

    def sync(self) -> None:
        """Before device work: the host copies written since the last one go to the device."""
        for key, arr in self._dirty.items():
            arr.assign(self._cache[key][1])
        self._dirty.clear()

    def _device_work(self, fn, *args) -> None:
        """``fn(*args)`` on the device, the host copies synced before and dropped after (they are stale then)."""
        self.sync()
        with self.wp.ScopedDevice(self.device):
            fn(*args)
        self._cache.clear()

    def qpos(self, world: int) -> np.ndarray:
        return self.view(self.d.qpos)[world].astype(float)

    def qvel(self, world: int) -> np.ndarray:
        return self.view(self.d.qvel)[world].astype(float)

    def time(self, world: int) -> float:
        """World ``world``'s time [s]: its physics steps times the timestep, in float64."""
        return float(self.n[world]) * self.dt

    def set_ctrl(self, world: int, tau) -> None:
        self.write(self.d.ctrl, world, tau)

    def set_collision(self, world: int, geom: int, on: bool) -> None:
        """Switch ``geom``'s collisions on (its compiled margin) or off (:data:`OFF_MARGIN`) in one world."""
        row = self.view(self.m.geom_margin)[world].copy()
        row[geom] = self._margin[world, geom] if on else OFF_MARGIN
        self.write(self.m.geom_margin, world, row)

    def set_field(self, name: str, world: int, value) -> None:
        """Set a batched model field (:data:`BATCHED`, :data:`OPTION_BATCHED`) of one world; ``geom_margin`` also
        moves the foot switch's 'on'."""
        arr = getattr(self.m.opt if name in OPTION_BATCHED else self.m, name)
        self.write(arr, world, value)
        if name == "geom_margin":
            self._margin[world] = np.asarray(value, dtype=self._margin.dtype)

    # ------------------------------------------------------------------ state
    STATE = ("qpos", "qvel", "act", "qacc_warmstart", "ctrl", "time")
    """The Data fields of one world's integration state (:meth:`save`, :meth:`restore`, :meth:`reset`)."""

    def save(self, world: int) -> tuple:
        return tuple(self.view(getattr(self.d, f))[world].copy() for f in self.STATE) + (int(self.n[world]),)

    def restore(self, world: int, saved: tuple) -> None:
        for f, v in zip(self.STATE, saved):
            self.write(getattr(self.d, f), world, v)
        self.n[world] = saved[-1]

    def reset(self, world: int, qpos, qvel) -> None:
        """World ``world`` at (qpos, qvel), at rest otherwise (no controls, no warm start, time 0)."""
        for f in self.STATE:
            self.write(getattr(self.d, f), world, 0.0)
        self.write(self.d.qpos, world, qpos)
        self.write(self.d.qvel, world, qvel)
        self.n[world] = 0

    def forward(self, world: int | None = None) -> None:
        """MJWarp's forward dynamics on every world (positions, sensors, contacts); ``world``: the one asking (a
        one-world batch is its own clock: :class:`~walker_mj.sim.mjwarp_batch.Lockstep`'s signature)."""
        self._device_work(self.mjw.forward, self.m, self.d)

    def step(self, world: int | None = None) -> None:
        """One physics step of every world (``world``: as :meth:`forward`'s)."""
        self._device_work(self.mjw.step, self.m, self.d)
        self.n += 1

    # ------------------------------------------------------------------ readings
    def sensor(self, world: int, adr: int) -> float:
        return float(self.view(self.d.sensordata)[world, adr])

    def geom_xpos(self, world: int, geom: int) -> np.ndarray:
        return self.view(self.d.geom_xpos)[world, geom].astype(float)

    def geom_force(self, world: int, geom: int) -> np.ndarray:
        """World (x, z) floor force on ``geom`` in world ``world``, summed over its contacts [N]."""
        nacon = int(self.view(self.d.nacon)[0])
        if nacon == 0:
            return np.zeros(2)
        c = self.d.contact
        pairs, worlds = self.view(c.geom)[:nacon], self.view(c.worldid)[:nacon]
        mine = np.nonzero((worlds == world) & ((pairs[:, 0] == geom) | (pairs[:, 1] == geom)))[0]
        if mine.size == 0:
            return np.zeros(2)
        ids = np.full(self._ids.shape[0], -1, dtype=np.int32)
        ids[: mine.size] = mine
        with self._force_lock, self.wp.ScopedDevice(self.device):  # one world's query at a time: no mixed buffers
            self._ids.assign(ids)
            self.sync()
            self.mjw.contact_force(self.m, self.d, self._ids, True, self._out)
            f = self._out.numpy()[: mine.size].astype(float)  # (force, torque) of geom1 on geom2, world frame
        sign = np.where(pairs[mine, 1] == geom, 1.0, -1.0)
        return np.array([float(sign @ f[:, 0]), float(sign @ f[:, 2])])
