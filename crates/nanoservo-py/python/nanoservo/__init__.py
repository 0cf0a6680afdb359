"""nanoservo from Python: the Rust library's virtual stages, closed-loop tracking, identification,
Table 1 and ensembles, with numpy arrays in and out.

>>> import nanoservo
>>> r = nanoservo.track("fotsmc", 50.0)
>>> r.max_pct, r.rms_pct, r.y.shape        # doctest: +SKIP

Figures are the library's, the same as ``nanoservo <command> --json`` (the documents come from
the same builders). Errors of the library are :class:`NanoservoError` (a ``ValueError``) with
its message; long runs release the GIL.
"""

from __future__ import annotations

import functools
import json
import os
from typing import Any, Optional, Sequence, Union

import numpy as np

from . import _native
from ._native import NanoservoError, Params, Stage

__all__ = [
    "NanoservoError",
    "controllers",
    "Stage",
    "Params",
    "Record",
    "TrackResult",
    "IdentifiedModel",
    "HysteresisModel",
    "track",
    "experiment",
    "identify",
    "identify_hysteresis",
    "table1",
    "ensemble",
]

PathLike = Union[str, "os.PathLike[str]"]


def _params(params: Union[None, Params, PathLike]) -> Optional[Params]:
    if params is None or isinstance(params, Params):
        return params
    return Params.from_file(os.fspath(params))


def _stage(stage: Union[None, Stage, PathLike]) -> Optional[Stage]:
    if stage is None or isinstance(stage, Stage):
        return stage
    return Stage.from_file(os.fspath(stage))


def _native_of(obj: Any) -> Any:
    """A model object's native handle, a path as a string, None as None."""
    if obj is None:
        return None
    native = getattr(obj, "_native", None)
    if native is not None:
        return native
    return os.fspath(obj)


def _vector(name: str, v: Any) -> np.ndarray:
    a = np.ascontiguousarray(v, dtype=np.float64)
    if a.ndim != 1:
        raise NanoservoError(f"invalid {name}: expected a one-dimensional array, got shape {a.shape}")
    return a


class TrackResult:
    """A tracking run: eq. (57)-(58) figures and the time series.

    Attributes: ``max_pct``, ``rms_pct`` (measured position, % of the reference range),
    ``order`` (design order of a sliding-mode controller, else None), ``warnings``, ``report``
    (the whole ``nanoservo track --json`` document) and the numpy arrays ``t`` (s), ``y_ref``,
    ``y``, ``e`` (m) and ``u`` (V, amplifier input) over the whole run (warm-up and window).
    """

    def __init__(self, report: dict, series: Sequence[np.ndarray]):
        self.report = report
        self.t, self.y_ref, self.y, self.e, self.u = series
        self.max_pct: float = report["max_pct"]
        self.rms_pct: float = report["rms_pct"]
        self.order: Optional[int] = report["order"]
        self.warnings: list = report["warnings"]

    def __getattr__(self, name: str) -> Any:
        # every other field of the document (faults, loop, samples, ...)
        try:
            return self.__dict__["report"][name]
        except KeyError:
            raise AttributeError(name) from None

    def __repr__(self) -> str:
        return (
            f"TrackResult({self.report['controller']} at {self.report['freq_hz']} Hz: "
            f"MAX {self.max_pct:.3f} %, RMS {self.rms_pct:.3f} %)"
        )


def track(
    controller: str,
    freq_hz: float,
    stage: Union[None, Stage, PathLike] = None,
    params: Union[None, Params, PathLike] = None,
    sensing: str = "measured",
    *,
    amplitude_um: Optional[float] = None,
    reference: str = "triangle",
    mode1_shift_pct: float = 0.0,
    seed: int = 1,
    design_model: Any = None,
    hysteresis: Any = None,
    learn: Optional[str] = None,
    iterations: Optional[int] = None,
    learn_gain: Optional[float] = None,
    q_bandwidth_hz: Optional[float] = None,
) -> TrackResult:
    """Track a reference in closed loop on the virtual stage (``nanoservo track``).

    ``controller``: one of {controllers}. ``stage``: a :class:`Stage` or a
    stage file (default: the reference stage); ``params``: :class:`Params` or a parameter file
    (default: the paper's). ``design_model`` / ``hysteresis``: identified models (objects of
    :func:`identify` / :func:`identify_hysteresis`, or their files) for the sliding-mode
    design. ``learn``: "ilc" or "rc" for a learned feedforward.
    """
    doc, series = _native.track(
        controller,
        freq_hz,
        _stage(stage),
        _params(params),
        sensing,
        amplitude_um,
        reference,
        mode1_shift_pct,
        seed,
        _native_of(design_model),
        _native_of(hysteresis),
        learn,
        iterations,
        learn_gain,
        q_bandwidth_hz,
    )
    return TrackResult(json.loads(doc), series)


class Record:
    """A record ``t`` (s), ``u`` (amplifier-input V), ``y`` (sensor V) as numpy arrays."""

    def __init__(self, t: np.ndarray, u: np.ndarray, y: np.ndarray):
        self.t, self.u, self.y = t, u, y

    @property
    def sample_rate_hz(self) -> float:
        return (len(self.t) - 1) / (self.t[-1] - self.t[0])

    def __iter__(self):
        return iter((self.t, self.u, self.y))

    def __repr__(self) -> str:
        return f"Record({len(self.t)} samples at {self.sample_rate_hz:.6g} Hz)"



def controllers() -> list:
    """The controllers of the registry, by name, in its order (``nanoservo controllers``)."""
    return list(_native.controllers())


# the controller list is the program's registry's
track.__doc__ = track.__doc__.format(controllers=", ".join(_native.controllers()))

def experiment(kind: str = "chirp", stage: Union[None, Stage, PathLike] = None, seed: int = 1, **options) -> Record:
    """An open-loop experiment on a virtual stage (``nanoservo experiment``): ``kind`` "chirp"
    (options ``duration_s``, ``amplitude_v``, ``fmin_hz``, ``fmax_hz``, ``sweep``) or
    "hysteresis" (option ``amplitude_v``)."""
    t, u, y = _native.experiment(kind, _stage(stage), seed, **options)
    return Record(t, u, y)


class IdentifiedModel:
    """A linear model ``G(s) = gain * prod(s - zeros) / prod(s - poles)`` (rad/s) from the
    command column to the output, ``delay_samples`` samples of delay at ``sample_rate_hz``.

    ``report`` is the ``nanoservo identify --json`` document; ``warnings`` what makes the model
    less trustworthy (empty when the library raised none).
    """

    def __init__(self, native: Any):
        self._native = native
        self.report: dict = json.loads(native.report_json())
        self.zeros: np.ndarray = native.zeros
        self.poles: np.ndarray = native.poles
        self.gain: float = native.gain
        self.delay_samples: int = native.delay_samples
        self.sample_rate_hz: float = native.sample_rate_hz
        self.warnings: list = list(self.report.get("warnings", []))

    def frequency_response(self, f_hz: Any, sampled: bool = False) -> np.ndarray:
        """Complex response at ``f_hz`` (Hz): ``G(j w) exp(-j w d / fs)`` (the continuous model
        with its delay), or with ``sampled`` the exact sampled model ``z^-d ZOH{G}`` at
        ``z = exp(j w / fs)`` (what a record at ``fs`` sees)."""
        f = np.asarray(f_hz, dtype=np.float64)
        out = self._native.frequency_response(np.ascontiguousarray(f.ravel()), sampled)
        return out.reshape(f.shape)

    def to_control(self, delay: str = "pade", pade_order: int = 6):
        """A ``control.TransferFunction`` (python-control) of the model with its delay:
        ``delay="pade"``, continuous ``G(s)`` times a Padé approximant of order ``pade_order``
        of ``exp(-s d / fs)`` (matches ``frequency_response(f)``); ``delay="sampled"``, the
        exact discrete model ``z^-d ZOH{G}`` with ``dt = 1/fs`` (matches
        ``frequency_response(f, sampled=True)``)."""
        try:
            import control
        except ImportError as e:
            raise ImportError(
                "IdentifiedModel.to_control() needs python-control: pip install control"
            ) from e
        if delay == "sampled":
            a, b, c, d, dt = self._native.sampled_state_space()
            return control.ss2tf(control.ss(a, b, c, d, dt))
        if delay != "pade":
            raise NanoservoError(f'invalid delay "{delay}": expected "pade" or "sampled"')
        g = control.zpk(self.zeros, self.poles, self.gain)
        td = self.delay_samples / self.sample_rate_hz
        if td == 0.0:
            return g
        num, den = control.pade(td, pade_order)
        return g * control.tf(num, den)

    def to_toml(self) -> str:
        """The model file (what ``nanoservo identify --out`` writes)."""
        return self._native.to_toml()

    def save(self, path: PathLike) -> None:
        """Write the model file (loadable as ``design_model`` and by the CLI)."""
        self._native.save(os.fspath(path))

    def __repr__(self) -> str:
        return (
            f"IdentifiedModel({len(self.poles)} poles, {len(self.zeros)} zeros, "
            f"delay {self.delay_samples} samples at {self.sample_rate_hz:.6g} Hz)"
        )


def identify(t: Any, u: Any, y: Any, poles: Union[None, int, str] = None,
             zeros: Union[None, int, str] = None, **options) -> IdentifiedModel:
    """Identify a linear model from a chirp record (``nanoservo identify``): arrays ``t`` (s,
    uniform), ``u`` (amplifier-input V), ``y`` (sensor V); ``poles`` N, ``zeros`` M < N, each
    ``None`` or ``"auto"`` (the default, as the CLI's): the simplest structure that fits.

    Options: ``fmin_hz`` (10), ``fmax_hz`` (1500), ``delay_samples`` ("auto", the CLI's
    default, or an integer), ``estimator`` ("auto", "welch", "fourier"), ``origin`` (the
    record's name in messages and files). ``report`` is the CLI's ``--json`` document, with
    ``record_format`` null (arrays, no file).
    """
    native = _native.identify(_vector("t", t), _vector("u", u), _vector("y", y), poles, zeros, **options)
    return IdentifiedModel(native)


class HysteresisModel:
    """A Bouc-Wen element (eq. 2) in record units: ``y = c + d u - h``. ``report`` is the
    ``nanoservo identify-hysteresis --json`` document (``d``, ``alpha1``..``alpha3``,
    ``offset_v``, fit errors); ``simulate(u)`` its output."""

    def __init__(self, native: Any):
        self._native = native
        self.report: dict = json.loads(native.report_json())
        self.warnings: list = list(self.report.get("warnings", []))

    def __getattr__(self, name: str) -> Any:
        try:
            return self.__dict__["report"][name]
        except KeyError:
            raise AttributeError(name) from None

    def simulate(self, u: Any) -> np.ndarray:
        return self._native.simulate(_vector("u", u))

    def to_toml(self) -> str:
        return self._native.to_toml()

    def save(self, path: PathLike) -> None:
        self._native.save(os.fspath(path))

    def __repr__(self) -> str:
        r = self.report
        return f"HysteresisModel(d={r['d']:.6g}, alpha1={r['alpha1']:.6g}, RMS {r['rms_error_pct']:.3g} %)"


def identify_hysteresis(t: Any, u: Any, y: Any, seed: int = 1, origin: str = "arrays") -> HysteresisModel:
    """Identify a Bouc-Wen element by differential evolution from a quasi-static record
    (``nanoservo identify-hysteresis``)."""
    native = _native.identify_hysteresis(_vector("t", t), _vector("u", u), _vector("y", y), seed, origin)
    return HysteresisModel(native)


def table1(
    sensing: str = "measured",
    stage: Union[None, Stage, PathLike] = None,
    params: Union[None, Params, PathLike] = None,
    seed: int = 1,
    design_model: Any = None,
    hysteresis: Any = None,
) -> dict:
    """Table 1 (``nanoservo table1 --json``): every controller at 25, 50 and 100 Hz beside the
    paper's figures. The document: ``cells`` (a list of dicts: ``controller``, ``freq_hz``,
    ``rms_pct``, ``max_pct``, ``paper_rms_pct``, ``paper_max_pct``, ``diverged``, ...),
    ``status``, ``warnings`` (every cell whose loop did not hold, and the controllers'
    warnings about their parameters), ``stage``, ``design_from``."""
    doc = _native.table1(sensing, _stage(stage), _params(params), seed, _native_of(design_model), _native_of(hysteresis))
    return json.loads(doc)


@functools.lru_cache(maxsize=8)
def _plan(key: tuple) -> Any:
    """The ensemble's plan in this process (built once per worker and ensemble)."""
    (samples, spread, seed, controllers, freqs_hz, extra_delay_pct, stage_toml, stage_name, params_toml) = key
    return _native.EnsemblePlan(
        samples,
        spread,
        seed,
        list(controllers) if controllers is not None else None,
        list(freqs_hz) if freqs_hz is not None else None,
        extra_delay_pct,
        Stage.from_toml(stage_toml, stage_name),
        None if params_toml is None else Params.from_toml(params_toml),
    )


def _run_block(key: tuple, start: int, stop: int) -> str:
    """One Dask task: samples ``start..stop`` of the ensemble ``key``."""
    return _plan(key).run(start, stop)


def ensemble(
    samples: int = 200,
    spread: float = 10.0,
    seed: int = 1,
    client: Any = None,
    *,
    controllers: Optional[Sequence[str]] = None,
    freqs_hz: Optional[Sequence[float]] = None,
    extra_delay_pct: float = 0.0,
    stage: Union[None, Stage, PathLike] = None,
    params: Union[None, Params, PathLike] = None,
    chunk_size: Optional[int] = None,
) -> dict:
    """Every controller, designed for the nominal stage, over ``samples`` stages drawn around
    it (``nanoservo ensemble --json``): a dict with per-controller fraction that holds and MAX /
    RMS median and 95th percentile.

    With ``client`` (a ``dask.distributed.Client``), the stages are Dask tasks of
    ``chunk_size`` stages each (default: about four tasks per worker thread); stage ``i`` is
    drawn from ``seed`` and ``i`` alone, so the result is the same as in this process.
    """
    stage_obj = _stage(stage) or Stage.reference()
    # None: the library's default, the paper's parameters scaled for a stage other than the
    # reference, as `nanoservo ensemble --stage` has them
    params_obj = _params(params)
    args = (
        samples,
        spread,
        seed,
        None if controllers is None else list(controllers),
        None if freqs_hz is None else [float(f) for f in freqs_hz],
        extra_delay_pct,
    )
    # checked here, before any task is sent
    plan = _native.EnsemblePlan(*args, stage_obj, params_obj)
    if client is None:
        return json.loads(plan.run_all())
    key = (
        samples,
        float(spread),
        seed,
        None if controllers is None else tuple(controllers),
        None if freqs_hz is None else tuple(float(f) for f in freqs_hz),
        float(extra_delay_pct),
        stage_obj.to_toml(),
        stage_obj.name,
        None if params_obj is None else params_obj.to_toml(),
    )
    if chunk_size is None:
        threads = sum(client.nthreads().values()) or 1
        chunk_size = max(1, -(-plan.samples // (4 * threads)))
    if not (isinstance(chunk_size, int) and chunk_size >= 1):
        raise NanoservoError(f"invalid chunk_size {chunk_size!r}: must be an integer >= 1")
    starts = list(range(0, plan.samples, chunk_size))
    stops = [min(s + chunk_size, plan.samples) for s in starts]
    futures = client.map(_run_block, [key] * len(starts), starts, stops, pure=False)
    blocks = client.gather(futures)
    return json.loads(plan.document(blocks))
