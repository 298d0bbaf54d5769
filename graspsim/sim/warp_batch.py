"""Many trials as the worlds of one MuJoCo Warp batch: ``[shake] backend = "warp"``.

A batch is a list of :class:`graspsim.sim.rollout.PreparedTrial` of one compiled scene (the
same bodies, geoms and sensors; trials of many grasps of one object). What differs between
their model copies (the wrist mount, the object's mass, inertia and friction, and what
``mj_setConst`` derives from them) becomes a batched field of one ``mujoco_warp.Model``
(``put_model(batch_sizes=)``); each world starts from its trial's mjSTATE_FULLPHYSICS state and
is driven by its trial's open-loop control array, all worlds stepped in lockstep. Per step the
batch records each world's ``sensordata``; the outcome rule then reads it exactly as it reads
``mujoco.rollout``'s (:func:`graspsim.sim.outcome.judge_trial`).

Buffers: MuJoCo Warp holds contacts in one array shared by all worlds (``naconmax``) and
constraint rows per world (``njmax``). :func:`sizing` takes both from the scene
(:func:`contact_bound`) and the worlds per batch from the device's free memory; a batch whose
contacts or constraints overflowed (``Data.overflow``) is never judged: it is rerun with twice
the buffers (and fewer worlds, where memory says so), up to :data:`MAX_GROWTH` times.
Unstable physics (MuJoCo Warp's BADQACC, its counterpart of mjWARN_BADQACC) is passed to the
outcome rule as a warning, as the C path passes MuJoCo's: the trial is ``unstable``.

Precision: MuJoCo Warp computes in float32, the C path in float64; equivalence is tested on
Warp's CPU device (tests/test_warp.py) and measured on a GPU (experiments/benchmarks/warp.py).
Simulated time is reconstructed as start + (k + 1) * timestep in float64 instead of read back
from float32, so ``trial_simulated_seconds`` means the same on both backends.
"""

from __future__ import annotations

import dataclasses
import time

import mujoco
import numpy as np

from graspsim.errors import GraspsimError

#: Overflow bits (mujoco_warp.OverflowType) that mean a buffer was too small: rerun larger.
_BUFFER_BITS = ("NEFC", "NJMAX_NNZ", "BROADPHASE", "NARROWPHASE", "CCD", "EPA_HORIZON")
#: Times a batch's buffers are doubled before the batch is given up as an error.
MAX_GROWTH = 4
#: Steps recorded on the device between two copies to the host.
CHUNK_STEPS = 250
#: Share of the device's free memory a batch may take (the rest: Warp's own, the kernels').
MEMORY_SHARE = 0.6
#: Worlds per batch at most, whatever the memory (MuJoCo Warp's world id is a 32-bit int).
MAX_WORLDS = 16384


class WarpUnavailable(GraspsimError, RuntimeError):
    """The Warp backend cannot run here: the extra is not installed, or no such device."""


class WarpOverflow(GraspsimError, RuntimeError):
    """A batch still overflowed its contact or constraint buffers after :data:`MAX_GROWTH`
    doublings."""


def load(device: str):
    """(warp, mujoco_warp) initialised, with ``device`` checked; WarpUnavailable with the fix."""
    try:
        import mujoco_warp as mjw
        import warp as wp
    except ImportError as exc:
        raise WarpUnavailable(
            f"[shake] backend = \"warp\" needs MuJoCo Warp, which is not installed ({exc}): "
            "install graspsim's gpu extra (`make install-gpu`, or pip install 'graspsim[gpu]'), "
            "or use backend = \"mujoco\" (the default)") from exc
    wp.config.quiet = True
    wp.init()
    if device.startswith("cuda") and not wp.is_cuda_available():
        raise WarpUnavailable(
            f"[shake] warp_device = {device!r}: this machine has no CUDA device Warp can use. Run "
            "on a machine with an NVIDIA GPU, use warp_device = \"cpu\" (Warp's CPU device: "
            "slow, for tests and debugging) or backend = \"mujoco\" (the default)")
    try:
        wp.get_device(device)
    except (RuntimeError, ValueError) as exc:
        raise WarpUnavailable(f"[shake] warp_device = {device!r} is not a Warp device here "
                              f"({exc}): use \"cuda\", \"cuda:N\" or \"cpu\"") from exc
    return wp, mjw


def versions(device: str) -> dict:
    """mujoco-warp's and warp's versions and the device's name (the manifest's provenance)."""
    wp, mjw = load(device)
    from importlib.metadata import version

    dev = wp.get_device(device)
    return {"backend": "warp", "mujoco_warp": version("mujoco-warp"), "warp": wp.__version__,
            "device": str(dev), "device_name": getattr(dev, "name", str(dev))}


def contact_bound(model: mujoco.MjModel) -> int:
    """Contacts one world can have at most: every pair of geoms that may collide (contype /
    conaffinity, not of one body, not excluded) times the contacts MuJoCo makes per pair (4 for
    a box or mesh pair, MuJoCo's multi-contact; 1 otherwise)."""
    exclude = {(int(model.exclude_signature[i]) >> 16, int(model.exclude_signature[i]) & 0xFFFF)
               for i in range(model.nexclude)}
    many = {int(mujoco.mjtGeom.mjGEOM_BOX), int(mujoco.mjtGeom.mjGEOM_MESH)}
    total = 0
    for a in range(model.ngeom):
        for b in range(a + 1, model.ngeom):
            ba, bb = int(model.geom_bodyid[a]), int(model.geom_bodyid[b])
            if ba == bb or (min(ba, bb), max(ba, bb)) in exclude:
                continue
            if not (model.geom_contype[a] & model.geom_conaffinity[b]
                    or model.geom_contype[b] & model.geom_conaffinity[a]):
                continue
            if model.body_weldid[ba] == model.body_weldid[bb]:
                continue
            both = int(model.geom_type[a]) in many and int(model.geom_type[b]) in many
            total += 4 if both else 1
    return total + model.npair


@dataclasses.dataclass(frozen=True)
class Sizing:
    """A batch's buffers: contacts and constraint rows per world, bytes per world, worlds."""

    nconmax: int
    njmax: int
    bytes_per_world: int
    worlds: int
    free_bytes: int | None

    def to_dict(self) -> dict:
        """Plain values (the benchmark's and the manifest's)."""
        return dataclasses.asdict(self)

    def grown(self) -> Sizing:
        """Twice the buffers, and the worlds that still fit the same memory."""
        per = 2 * self.bytes_per_world
        worlds = self.worlds if self.free_bytes is None else max(
            1, min(self.worlds, int(self.free_bytes * MEMORY_SHARE // per)))
        return Sizing(2 * self.nconmax, 2 * self.njmax, per, worlds, self.free_bytes)


def _condim_rows(model: mujoco.MjModel) -> int:
    """Constraint rows of one contact: its condim (elliptic cone) or 2 (condim - 1) (pyramid)."""
    condim = int(model.geom_condim.max()) if model.ngeom else 3
    return condim if model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC else max(1, 2 * (condim - 1))


def sizing(model: mujoco.MjModel, device: str, worlds: int | None = None,
           nconmax: int | None = None) -> Sizing:
    """Buffers for ``model``'s worlds on ``device``: contacts per world from
    :func:`contact_bound` (or ``nconmax``), constraint rows from them (plus equality, limit and
    friction-loss rows), the bytes one world takes (measured: the Data of two worlds less the
    Data of one, plus its rows of the control and sensor buffers of :data:`CHUNK_STEPS`), and
    the worlds that fit :data:`MEMORY_SHARE` of the free memory (at most ``worlds`` when
    given)."""
    wp, mjw = load(device)
    ncon = int(nconmax or max(16, contact_bound(model)))
    njmax = int(ncon * _condim_rows(model) + model.neq * 6 + model.njnt + model.nv + 8)
    with wp.ScopedDevice(device):
        dev = wp.get_device(device)
        free = int(dev.free_memory) if dev.is_cuda else None
        one = _data_bytes(mjw, model, 1, ncon, njmax)
        two = _data_bytes(mjw, model, 2, ncon, njmax)
    # the Data of one world, and its share of the batch's control and sensor buffers
    per = max(1, two - one) + 4 * CHUNK_STEPS * (model.nu + model.nsensordata)
    fit = MAX_WORLDS if free is None else max(1, int(free * MEMORY_SHARE // per))
    return Sizing(ncon, njmax, per, min(fit, worlds or MAX_WORLDS, MAX_WORLDS), free)


def _data_bytes(mjw, model: mujoco.MjModel, nworld: int, nconmax: int, njmax: int) -> int:
    data = mjw.make_data(model, nworld=nworld, nconmax=nconmax, njmax=njmax)
    total = 0
    for f in dataclasses.fields(data):
        value = getattr(data, f.name, None)
        total += int(getattr(value, "capacity", 0) or 0)
        if dataclasses.is_dataclass(value):  # Contact, Efc, ...: arrays one level down
            total += sum(int(getattr(getattr(value, g.name, None), "capacity", 0) or 0)
                         for g in dataclasses.fields(value))
    return total


@dataclasses.dataclass
class BatchRecord:
    """What one world recorded: ``time`` (n,) s, ``sensordata`` (n, nsensordata) per step
    (float64 on the host), ``warnings`` ({} or {"warp_BADQACC": 1}) and the world's overflow
    bits."""

    time: np.ndarray
    sensordata: np.ndarray
    warnings: dict
    overflow: int


@dataclasses.dataclass
class World:
    """One world of a batch: its trial's mjSTATE_FULLPHYSICS ``state``, its open-loop ``ctrl``
    (steps, nu) and ``changes``: the model fields (name -> array) in which its trial's model
    copy differs from the batch's base model (the wrist mount, the object's mass, inertia and
    friction, and what mj_setConst derived from them). Small enough to come back from a worker
    process, unlike an MjModel (:func:`graspsim.sim.warp_runner.prepare_worlds`)."""

    state: np.ndarray
    ctrl: np.ndarray
    changes: dict


def batchable(mjw) -> tuple[str, ...]:
    """The Model fields MuJoCo Warp can hold per world (array spec ``("*", ...)``)."""
    from mujoco_warp._src import types, warp_util

    return tuple(f.name for f in dataclasses.fields(types.Model)
                 if warp_util.is_array_spec(f.type)
                 and getattr(f.type, "shape", ())[:1] == ("*",))


def model_changes(base: mujoco.MjModel, model: mujoco.MjModel, names=None) -> dict:
    """The array fields (of ``names``; default every array field of MjModel) in which ``model``
    differs from ``base``: name -> a copy. Computed without MuJoCo Warp (a worker process's);
    the batch keeps those MuJoCo Warp's Model has and refuses those it cannot hold per world."""
    out = {}
    for name in names if names is not None else _array_fields(base):
        ref = getattr(base, name, None)
        if isinstance(ref, np.ndarray):
            value = getattr(model, name)
            if not np.array_equal(value, ref):
                out[name] = np.array(value)
    return out


_ARRAY_FIELDS: list[str] = []


def _array_fields(model: mujoco.MjModel) -> list[str]:
    if not _ARRAY_FIELDS:
        _ARRAY_FIELDS.extend(n for n in dir(model) if not n.startswith("_")
                             and isinstance(getattr(model, n, None), np.ndarray))
    return _ARRAY_FIELDS


def batched_fields(mjw, models: list[mujoco.MjModel]) -> list[str]:
    """The batchable Model fields whose values differ between ``models``."""
    base, out = models[0], []
    for name in batchable(mjw):
        ref = getattr(base, name, None)
        if isinstance(ref, np.ndarray) and any(
                not np.array_equal(getattr(m, name), ref) for m in models[1:]):
            out.append(name)
    return out


class WarpBatch:
    """Runs prepared trials of one scene as the worlds of MuJoCo Warp batches on ``device``."""

    def __init__(self, device: str = "cuda", sizing_: Sizing | None = None):
        self.device = device
        self.wp, self.mjw = load(device)
        self.sizing = sizing_
        self.compile_seconds = 0.0  # the first step of each new batch shape (kernel compile)
        self.reruns = 0

    def run(self, trials: list, nstep: int, base: mujoco.MjModel | None = None
            ) -> list[BatchRecord]:
        """Steps [0, nstep) of every trial, in batches of at most ``sizing.worlds``; a batch
        that overflows is rerun with grown buffers. ``trials``: valid PreparedTrials (their
        models are compared with the first's), or :class:`World` s of ``base``."""
        if not trials:
            return []
        if base is None:
            base = trials[0].model
            trials = [World(t.state, t.ctrl, model_changes(base, t.model)) for t in trials]
        size = self.sizing or sizing(base, self.device)
        out: list[BatchRecord] = []
        k = 0
        while k < len(trials):
            chunk = trials[k:k + size.worlds]
            for _ in range(MAX_GROWTH + 1):
                records = self._run(base, chunk, nstep, size)
                if not any(r.overflow for r in records):
                    break
                self.reruns += 1
                size = size.grown()
                chunk = trials[k:k + size.worlds]
            else:
                raise WarpOverflow(
                    f"a batch of {len(chunk)} worlds still overflowed its buffers with "
                    f"nconmax {size.nconmax} and njmax {size.njmax}: lower the worlds per "
                    "batch or report the scene")
            out += records
            k += len(chunk)
        self.sizing = size
        return out

    def _run(self, base: mujoco.MjModel, worlds: list[World], nstep: int,
             size: Sizing) -> list[BatchRecord]:
        wp, mjw = self.wp, self.mjw
        from graspsim.sim.warp_kernels import advance, feed, record

        n = len(worlds)
        from mujoco_warp._src import types

        known = {f.name for f in dataclasses.fields(types.Model)}  # the rest Warp never reads
        fields = sorted({name for w in worlds for name in w.changes} & known)
        unbatched = sorted(set(fields) - set(batchable(mjw)))
        if unbatched:
            raise GraspsimError(f"the trials' models differ in {unbatched}, which MuJoCo Warp "
                                "cannot hold per world: run them with backend = \"mujoco\"")
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        datas = []
        for w in worlds:  # the state's layout depends only on the model's sizes
            d = mujoco.MjData(base)
            mujoco.mj_setState(base, d, w.state, spec)
            datas.append(d)
        with wp.ScopedDevice(self.device):
            wm = mjw.put_model(base, batch_sizes={f: n for f in fields})
            for f in fields:
                arr = getattr(wm, f)
                arr.assign(np.stack([w.changes.get(f, getattr(base, f)) for w in worlds])
                           .reshape(arr.numpy().shape))
            wm.opt.warn_overflow = 0  # detected below, from Data.overflow, not printed
            wd = mjw.put_data(base, datas[0], nworld=n, nconmax=size.nconmax, njmax=size.njmax)
            for name in ("qpos", "qvel", "act", "mocap_pos", "mocap_quat"):
                arr = getattr(wd, name)
                if arr.size:
                    arr.assign(np.stack([getattr(d, name) for d in datas])
                               .reshape(arr.numpy().shape))
            wd.time.assign(np.array([d.time for d in datas], dtype=np.float32))
            nu, ns = base.nu, base.nsensordata
            steps = wp.zeros(1, dtype=int)
            ctrl = wp.zeros((n, CHUNK_STEPS, nu), dtype=float)
            rec = wp.zeros((n, CHUNK_STEPS, ns), dtype=float)
            host = np.empty((n, nstep, ns))
            graph = None
            t0 = time.perf_counter()
            for start in range(0, nstep, CHUNK_STEPS):
                stop = min(nstep, start + CHUNK_STEPS)
                block = np.zeros((n, CHUNK_STEPS, nu), dtype=np.float32)
                block[:, :stop - start] = np.stack([w.ctrl[start:stop] for w in worlds])
                ctrl.assign(block)
                steps.zero_()

                def one_step():
                    wp.launch(feed, dim=(n, nu), inputs=[ctrl, steps], outputs=[wd.ctrl])
                    mjw.step(wm, wd)
                    wp.launch(record, dim=(n, ns), inputs=[wd.sensordata, steps],
                              outputs=[rec])
                    wp.launch(advance, dim=1, inputs=[steps])

                for k in range(stop - start):
                    if graph is not None:
                        wp.capture_launch(graph)
                    elif start == 0 and k == 0:
                        one_step()  # compiles every kernel of this batch's shapes
                        wp.synchronize()
                        self.compile_seconds += time.perf_counter() - t0
                        if wp.get_device(self.device).is_cuda:
                            with wp.ScopedCapture() as capture:
                                one_step()
                            graph = capture.graph  # captured, not run: step 1 is next
                    else:
                        one_step()
                host[:, start:stop] = rec.numpy()[:, :stop - start]
            overflow = wd.overflow.numpy()
        return self._records(worlds, host, overflow, base.opt.timestep)

    def _records(self, worlds, host, overflow, dt) -> list[BatchRecord]:
        bits = self.mjw.OverflowType
        buffer = int(sum(int(getattr(bits, b)) for b in _BUFFER_BITS if hasattr(bits, b)))
        bad = int(bits.BADQACC)
        out = []
        nstep = host.shape[1]
        for k, w in enumerate(worlds):
            start = float(w.state[0])
            stamps = start + dt * np.arange(1, nstep + 1)
            flags = int(overflow[k])
            out.append(BatchRecord(stamps, host[k], {"warp_BADQACC": 1} if flags & bad else {},
                                   flags & buffer))
        return out
