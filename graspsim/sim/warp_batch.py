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

#: Overflow bits (mujoco_warp.OverflowType) that mean a buffer was too small, by the buffer a
#: rerun grows: the contacts, the constraint rows, the contacts a contact sensor matches.
_BUFFER_BITS = {"nconmax": ("BROADPHASE", "NARROWPHASE", "CCD", "EPA_HORIZON"),
                "njmax": ("NEFC", "NJMAX_NNZ"), "maxmatch": ("CONTACT_MATCH",)}
#: MuJoCo Warp's default of ``opt.contact_sensor_maxmatch``: contacts a contact sensor matches.
MAXMATCH = 64
#: Times a batch's buffers are doubled before the batch is given up as an error.
MAX_GROWTH = 4
#: Steps recorded on the device between two copies to the host.
CHUNK_STEPS = 250
#: Share of the device's free memory a batch may take (the rest: Warp's own, the kernels').
MEMORY_SHARE = 0.6
#: Worlds per batch at most, whatever the memory: the host keeps every world's per-step
#: sensors (float32) for the outcome rule, about 0.4 MB a world for the reference protocol.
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
    """A batch's buffers: contacts and constraint rows per world, the contacts a contact sensor
    matches (``maxmatch``), bytes per world, worlds."""

    nconmax: int
    njmax: int
    bytes_per_world: int
    worlds: int
    free_bytes: int | None
    maxmatch: int = MAXMATCH

    def to_dict(self) -> dict:
        """Plain values (the benchmark's and the manifest's)."""
        return dataclasses.asdict(self)

    def grown(self, buffers=("nconmax", "njmax")) -> Sizing:
        """Twice the named ``buffers`` (those that overflowed), and the worlds that still fit
        the same memory (the bytes per world counted as doubling with either buffer)."""
        grow = set(buffers)
        per = self.bytes_per_world * (2 if grow & {"nconmax", "njmax"} else 1)
        worlds = self.worlds if self.free_bytes is None else max(
            1, min(self.worlds, int(self.free_bytes * MEMORY_SHARE // per)))
        return dataclasses.replace(
            self, bytes_per_world=per, worlds=worlds,
            **{name: 2 * getattr(self, name) for name in grow})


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
    njmax = int(ncon * _condim_rows(model) + model.neq * 6 + model.njnt + model.nv
                + 2 * model.ntendon + 8)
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
    """What one world recorded: ``time`` (n,) s and ``sensordata`` (n, nsensordata) per step
    (float64 on the host), ``warnings`` ({} or {"warp_BADQACC": 1}) over the whole run and
    ``warnings_at_cut`` over its steps before the batch's ``cut`` (what judges a trial that
    ends there), and the world's buffer-overflow bits."""

    time: np.ndarray
    sensordata: np.ndarray
    warnings: dict
    overflow: int
    warnings_at_cut: dict = dataclasses.field(default_factory=dict)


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


def model_changes(base: mujoco.MjModel, model: mujoco.MjModel) -> dict:
    """The array fields of MjModel in which ``model`` differs from ``base``: name -> a copy.
    Computed without MuJoCo Warp (a worker process's); the batch keeps those MuJoCo Warp's Model
    has and refuses those it cannot hold per world."""
    out = {}
    for name in _array_fields(base):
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


class WarpBatch:
    """Runs prepared trials of one scene as the worlds of MuJoCo Warp batches on ``device``.

    ``sizing_``: the buffers of every batch (default: :func:`sizing` of each scene, kept per
    scene; a rerun grows only the buffer that overflowed). One step (feed the controls, step,
    record the sensors, count) is captured as a graph and replayed (on a CUDA device a CUDA
    graph; Warp captures on its CPU device too), or launched directly where capture fails."""

    def __init__(self, device: str = "cuda", sizing_: Sizing | None = None):
        self.device = device
        self.wp, self.mjw = load(device)
        self.fixed = sizing_
        self.sizing = sizing_  # the last batch's, for the provenance and the benchmark
        self._sizings: dict = {}
        self.compile_seconds = 0.0  # the first step of each new batch shape (kernel compile)
        self.reruns = 0
        self.captured = None  # whether the last batch's step ran as a captured graph

    @property
    def sizings(self) -> list[Sizing]:
        """The sizing of every scene this batch has run, as grown."""
        return list(self._sizings.values())

    @staticmethod
    def _scene_key(base: mujoco.MjModel) -> tuple:
        return (base.nq, base.nv, base.nbody, base.ngeom, base.nsensordata, base.nu)

    def scene_sizing(self, base: mujoco.MjModel) -> Sizing:
        """The sizing of ``base``'s scene: the fixed one, else :func:`sizing` of it, kept (and
        grown when a batch of it overflowed)."""
        key = self._scene_key(base)
        if self.fixed is not None:
            return self._sizings.get(key, self.fixed)
        if key not in self._sizings:
            self._sizings[key] = sizing(base, self.device)
        return self._sizings[key]

    def run(self, trials: list, nstep: int, base: mujoco.MjModel | None = None,
            cut: int | None = None) -> list[BatchRecord]:
        """Steps [0, nstep) of every trial, in batches of at most the scene's sizing's worlds;
        a batch that overflows a buffer is rerun with that buffer grown. ``trials``: valid
        PreparedTrials (their models are compared with the first's), or :class:`World` s of
        ``base``. ``cut``: a step at which the solver's warm start is cleared, as the C path's
        second rollout starts without one (:meth:`graspsim.sim.rollout.TrialRunner.run` splits
        its trials at the end of the lift), and the unstable-physics flags are read for the
        trials judged there."""
        if not trials:
            return []
        if base is None:
            base = trials[0].model
            trials = [World(t.state, t.ctrl, model_changes(base, t.model)) for t in trials]
        size = self.scene_sizing(base)
        out: list[BatchRecord] = []
        k = 0
        while k < len(trials):
            chunk = trials[k:k + size.worlds]
            for _ in range(MAX_GROWTH + 1):
                records = self._run(base, chunk, nstep, size, cut)
                grow = sorted({name for r in records for name, bits in self._buffers().items()
                               if r.overflow & bits})
                if not grow:
                    break
                self.reruns += 1
                tried, size = size, size.grown(grow)
                chunk = trials[k:k + size.worlds]
            else:
                raise WarpOverflow(
                    f"a batch of {len(chunk)} worlds still overflowed its buffers with "
                    f"nconmax {tried.nconmax}, njmax {tried.njmax} and contact-sensor maxmatch "
                    f"{tried.maxmatch}: lower the worlds per batch or report the scene")
            out += records
            k += len(chunk)
        self._sizings[self._scene_key(base)] = self.sizing = size
        return out

    def _buffers(self) -> dict[str, int]:
        bits = self.mjw.OverflowType
        return {name: int(sum(int(getattr(bits, b)) for b in names if hasattr(bits, b)))
                for name, names in _BUFFER_BITS.items()}

    def _model_and_data(self, base: mujoco.MjModel, worlds: list[World], size: Sizing):
        """The batch's Model (per-world fields assigned) and Data (per-world start states)."""
        wp, mjw = self.wp, self.mjw
        from mujoco_warp._src import types

        n = len(worlds)
        known = {f.name for f in dataclasses.fields(types.Model)}  # the rest Warp never reads
        fields = sorted({name for w in worlds for name in w.changes} & known)
        unbatched = sorted(set(fields) - set(batchable(mjw)))
        if unbatched:
            raise GraspsimError(f"the trials' models differ in {unbatched}, which MuJoCo Warp "
                                "cannot hold per world: run them with backend = \"mujoco\"")
        wm = mjw.put_model(base, batch_sizes={f: n for f in fields})
        for f in fields:
            arr = getattr(wm, f)
            host = np.stack([w.changes.get(f, getattr(base, f)) for w in worlds])
            arr.assign(host.reshape(n, *arr.shape[1:], *np.shape(getattr(base, f))[1:]))
        wm.opt.warn_overflow = 0  # detected below, from Data.overflow, not printed
        wm.opt.contact_sensor_maxmatch = size.maxmatch
        if wp.get_device(self.device).is_cuda:  # conditional graph nodes need CUDA 12.4+
            wm.opt.graph_conditional = bool(wp.is_conditional_graph_supported())
        # one MjData unpacks every world's state (the layout depends only on the sizes)
        data = mujoco.MjData(base)
        names = [name for name in ("qpos", "qvel", "act", "mocap_pos", "mocap_quat")
                 if getattr(data, name).size]
        starts = {name: np.empty((n, *getattr(data, name).shape)) for name in names}
        times = np.empty(n, dtype=np.float32)
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        for k, w in enumerate(worlds):
            mujoco.mj_setState(base, data, w.state, spec)
            for name in names:
                starts[name][k] = getattr(data, name)
            times[k] = data.time
        mujoco.mj_setState(base, data, worlds[0].state, spec)
        wd = mjw.put_data(base, data, nworld=n, nconmax=size.nconmax, njmax=size.njmax)
        for name in names:
            getattr(wd, name).assign(starts[name])
        wd.time.assign(times)
        return wm, wd

    def _run(self, base: mujoco.MjModel, worlds: list[World], nstep: int, size: Sizing,
             cut: int | None) -> list[BatchRecord]:
        wp, mjw = self.wp, self.mjw
        from graspsim.sim.warp_kernels import advance, feed, record

        n, nu, ns = len(worlds), base.nu, base.nsensordata
        bounds = sorted({0, nstep, *range(0, nstep, CHUNK_STEPS),
                         *([cut] if cut is not None and 0 < cut < nstep else [])})
        with wp.ScopedDevice(self.device):
            wm, wd = self._model_and_data(base, worlds, size)
            steps = wp.zeros(1, dtype=int)
            ctrl = wp.zeros((n, CHUNK_STEPS, nu), dtype=float)
            rec = wp.zeros((n, CHUNK_STEPS, ns), dtype=float)
            host = np.empty((n, nstep, ns), dtype=np.float32)
            at_cut = None

            def one_step():
                wp.launch(feed, dim=(n, nu), inputs=[ctrl, steps], outputs=[wd.ctrl])
                mjw.step(wm, wd)
                wp.launch(record, dim=(n, ns), inputs=[wd.sensordata, steps], outputs=[rec])
                wp.launch(advance, dim=1, inputs=[steps])

            graph = None
            t0 = time.perf_counter()
            for start, stop in zip(bounds[:-1], bounds[1:], strict=True):
                if start == cut:
                    at_cut = wd.overflow.numpy().copy()
                    wd.qacc_warmstart.zero_()  # as the C path's second rollout starts
                block = np.zeros((n, CHUNK_STEPS, nu), dtype=np.float32)
                block[:, :stop - start] = np.stack([w.ctrl[start:stop] for w in worlds])
                ctrl.assign(block)
                steps.zero_()
                for k in range(stop - start):
                    if graph is not None:
                        wp.capture_launch(graph)
                    elif start == 0 and k == 0:
                        one_step()  # compiles the kernels of this batch's shapes
                        wp.synchronize()
                        self.compile_seconds += time.perf_counter() - t0
                        graph = self._capture(one_step)  # captured, not run: step 1 next
                    else:
                        one_step()
                host[:, start:stop] = rec.numpy()[:, :stop - start]
            overflow = wd.overflow.numpy()
        self.captured = graph is not None
        return self._records(worlds, host, overflow, at_cut, base.opt.timestep)

    def _capture(self, one_step):
        """One step captured as a graph, or None where this device or build cannot capture."""
        wp = self.wp
        try:
            with wp.ScopedCapture() as capture:
                one_step()
        except Exception:  # noqa: BLE001 - capture unsupported here: launch step by step
            return None
        return capture.graph

    def _records(self, worlds, host, overflow, at_cut, dt) -> list[BatchRecord]:
        buffer = int(sum(self._buffers().values()))
        bad = int(self.mjw.OverflowType.BADQACC)
        out = []
        nstep = host.shape[1]

        def warned(flags) -> dict:
            return {"warp_BADQACC": 1} if int(flags) & bad else {}

        for k, w in enumerate(worlds):
            start = float(w.state[0])
            stamps = start + dt * np.arange(1, nstep + 1)
            flags = int(overflow[k])
            out.append(BatchRecord(stamps, host[k].astype(np.float64), warned(flags),
                                   flags & buffer,
                                   warned(flags if at_cut is None else at_cut[k])))
        return out
