"""Controllers from outside the package: ``--controller PKG.MODULE:FACTORY``.

A plug-in is a factory ``FACTORY(params, plant) -> controllers.Controller`` importable as
``PKG.MODULE:FACTORY`` (the module is looked up on ``sys.path``, then in the working
directory). It receives the scenario's resolved parameter dataclass and a :class:`PlantInfo`
(sensor and actuator names, control ranges, ``dt``, the control period) and returns a
controller. The loop wires it by name exactly like a built-in one: it sees only the sensors
it declares and writes only the actuators it declares.

The plug-in replaces the scenario's controller; the plant, initial state, duration, control
period, figures and metrics stay the scenario's. A metric that reads the built-in controller's
internals (e.g. ``x_hat`` of the VTS scenarios) is ``None`` unless the plug-in declares
internals of the same names (:func:`flexbed.scenarios.metrics.recorded`); a metrics function
that still fails on a missing channel is replaced by :func:`plant_metrics` (named
``<sensor>_final`` and ``peak_abs_<sensor>``); figures that need missing channels are skipped.

Before anything runs (and before any file is written) the plug-in is checked: importable,
factory present and callable, factory does not raise, returns a ``Controller``, declares only
sensors and actuators the plant has, and its first step at the initial state returns finite
commands of the declared shape. Each failure is one :class:`PluginError` line (exit 2).

Transport: the plug-in travels with the run's overrides under the reserved key
:data:`OVERRIDE_KEY` (``--controller X`` is ``--set controller_plugin=X``), so campaigns,
sweeps and their workers carry it with the other overrides; ``run.json`` and the trace's
metadata record :meth:`Plugin.describe` (import path, file, distribution version, SHA-256 of
the module file) so that ``replay`` and ``--resimulate`` rebuild the same controller.

Backends: the plug-in goes through the same backend selection as a built-in controller. A
plug-in in plain Python runs on ``backend=python``; ``backend=compiled`` accepts the controller
types it has kernels for (a factory that returns e.g. a configured :class:`controllers.MotorPD`
or :class:`controllers.VTSController` runs fully compiled) and refuses any other type with one
line. See ``docs/plugins.md``.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import hashlib
import importlib
import importlib.metadata
import math
import os
import sys
import warnings
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from controllers import Controller
from flexbed.errors import FlexbedError, InvalidParameterError
from flexbed.resolve import OVERRIDE_KEY, resolve, split_plugin
from flexbed.scenarios import Metrics, Scenario, Setup
from flexbed.sim.simulation import ClosedLoop
from flexbed.traces.recording import Trajectory

__all__ = [
    "OVERRIDE_KEY",
    "PlantInfo",
    "Plugin",
    "PluginError",
    "change_note",
    "check",
    "load",
    "plant_metrics",
    "plugin_changed",
    "plugin_record",
    "recorded_plugin",
    "split_plugin",
    "substituted",
    "with_plugin",
]


Factory = Callable[[Any, "PlantInfo"], Controller]


class PluginError(FlexbedError):
    """A controller plug-in that cannot be imported, built or run (one line, exit 2)."""


@dataclass(frozen=True)
class PlantInfo:
    """What a plug-in factory is told about the plant it will control.

    ``sensors`` maps every sensor name to its dimension; ``actuators`` lists every actuator
    name, ``ctrl_range[name]`` its ``(low, high)`` (``(-inf, inf)`` when unlimited). The
    controller is called every ``control_every`` physics steps of ``dt``, i.e. with the
    period ``control_period``. ``builtin`` is the scenario's own controller (to wrap or reuse).
    """

    scenario: str
    sensors: Mapping[str, int]
    actuators: tuple[str, ...]
    ctrl_range: Mapping[str, tuple[float, float]]
    dt: float
    control_every: int
    builtin: Controller

    @property
    def control_period(self) -> float:
        return self.dt * self.control_every


def _one_line(text: str) -> str:
    return " ".join(str(text).split()) or "no message"


def _import(module_name: str, spec: str):
    """Import ``module_name``; on failure retry once with the working directory on the path."""
    try:
        return importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        cwd = os.getcwd()
        top = module_name.split(".")[0]
        if exc.name in (top, module_name) and cwd not in sys.path:  # cwd: tried last
            sys.path.append(cwd)  # as `python -m` would; spawned workers inherit sys.path
            return _import(module_name, spec)
        raise PluginError(
            f"controller plug-in {spec}: cannot import module '{module_name}' ({exc}); "
            "install its package or run from the directory that holds it"
        ) from None
    except (Exception, SystemExit) as exc:
        raise PluginError(
            f"controller plug-in {spec}: importing '{module_name}' failed: "
            f"{type(exc).__name__}: {_one_line(exc)}"
        ) from None


@functools.cache
def _distribution(top: str) -> tuple[str | None, str | None]:
    """The installed distribution that provides the top-level package ``top`` and its version
    (scanning the installed distributions takes ~0.2 s: once per process)."""
    for dist in importlib.metadata.packages_distributions().get(top, []):
        try:
            return dist, importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            continue
    return None, None


def _sha256(path: str | None) -> str | None:
    if not path or not Path(path).is_file():
        return None
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@dataclass(frozen=True)
class Plugin:
    """A loaded plug-in: its import path ``spec`` and its factory."""

    spec: str
    factory: Factory
    module_file: str | None
    distribution: str | None
    version: str | None
    sha256: str | None

    def describe(self) -> dict[str, Any]:
        """What ``run.json`` and the trace record to find the plug-in again."""
        return {
            "spec": self.spec,
            "file": self.module_file,
            "distribution": self.distribution,
            "version": self.version,
            "sha256": self.sha256,
        }

    def changes_since(self, recorded: Mapping[str, Any]) -> list[str]:
        """How this plug-in differs from a recorded :meth:`describe` (empty: the same code)."""
        now = self.describe()
        return [
            f"{key} {recorded.get(key)} then, {now[key]} now"
            for key in ("version", "sha256")
            if recorded.get(key) != now[key]
        ]


@functools.cache
def load(spec: str) -> Plugin:
    """Import ``PKG.MODULE:FACTORY`` (:class:`PluginError` with one line on any failure).

    Cached per process, like the import itself: the file hash describes the code as first
    loaded, which is the code that runs."""
    module_name, sep, attr = spec.partition(":")
    module_name, attr = module_name.strip(), attr.strip()
    if not sep or not module_name or not attr:
        raise PluginError(
            f"bad controller plug-in '{spec}': write PKG.MODULE:FACTORY, e.g. my_ctl.pid:make"
        )
    module = _import(module_name, spec)
    obj: Any = module
    for part in attr.split("."):
        if not hasattr(obj, part):
            public = sorted(n for n in vars(module) if not n.startswith("_"))
            raise PluginError(
                f"controller plug-in {spec}: module '{module_name}' has no attribute '{attr}'; "
                f"it defines: {', '.join(public) or 'nothing public'}"
            )
        obj = getattr(obj, part)
    if not callable(obj):
        raise PluginError(
            f"controller plug-in {spec}: '{attr}' is of type {type(obj).__name__}, not a factory "
            "(a callable taking (params, plant) and returning a controllers.Controller)"
        )
    file = getattr(module, "__file__", None)
    dist, version = _distribution(module.__name__.split(".")[0])
    return Plugin(spec, obj, file, dist, version, _sha256(file))


def spec_of(factory: Callable[..., Any]) -> str:
    """The import path of a module-level factory (so that a later replay can find it)."""
    module, name = getattr(factory, "__module__", None), getattr(factory, "__qualname__", "")
    if not module or module == "__main__" or "<" in name:
        raise PluginError(
            f"controller factory {factory!r} is not importable by name; define it at module "
            "level in an importable module, or pass its import path 'PKG.MODULE:FACTORY'"
        )
    spec = f"{module}:{name}"
    if load(spec).factory is not factory:
        raise PluginError(f"controller factory {factory!r} is not what {spec} imports")
    return spec


def recorded_plugin(meta: Mapping[str, Any]) -> str | None:
    """The plug-in import path a trace's metadata records (None for a built-in controller)."""
    return (meta.get("controller_plugin") or {}).get("spec")


def change_note(meta: Mapping[str, Any]) -> str | None:
    """One line if the plug-in a trace recorded is now different code (None if the same)."""
    spec = recorded_plugin(meta)
    if spec is None:
        return None
    changes = load(spec).changes_since(meta["controller_plugin"])
    if not changes:
        return None
    return f"note: controller plug-in {spec} changed since the recording ({'; '.join(changes)})"


def plugin_record(overrides: Mapping[str, str]) -> dict[str, Any]:
    """``{"controller_plugin": describe()}`` for the plug-in in ``overrides`` (else empty)."""
    spec, _ = split_plugin(overrides)
    return {"controller_plugin": load(spec).describe()} if spec else {}


def plugin_changed(meta: Mapping[str, Any], where: Path) -> None:
    """Refuse to add results to ``where`` (a campaign) from plug-in code other than the one
    that produced its earlier results."""
    spec = recorded_plugin(meta)
    changes = load(spec).changes_since(meta["controller_plugin"]) if spec else []
    if changes:
        raise PluginError(
            f"controller plug-in {spec} changed since {where} was started ({'; '.join(changes)}); "
            "resuming would mix results of different code: choose another --out"
        )


# ----------------------------------------------------------------------------- building
def plant_info(scenario: str, loop: ClosedLoop) -> PlantInfo:
    m = loop.plant.model
    sensors = {
        mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_SENSOR, i) or f"sensor{i}": int(m.sensor_dim[i])
        for i in range(m.nsensor)
    }
    actuators, ranges = [], {}
    for i in range(m.nu):
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, i) or f"actuator{i}"
        actuators.append(name)
        limited = bool(m.actuator_ctrllimited[i])
        lo, hi = m.actuator_ctrlrange[i] if limited else (-math.inf, math.inf)
        ranges[name] = (float(lo), float(hi))
    return PlantInfo(
        scenario,
        sensors,
        tuple(actuators),
        ranges,
        float(m.opt.timestep),
        loop.control_every,
        loop.controller,
    )


def _call_factory(plugin: Plugin, params: Any, info: PlantInfo) -> Controller:
    try:
        ctl = plugin.factory(params, info)
    except SystemExit as exc:  # a plug-in cannot choose flexbed's exit status
        raise PluginError(
            f"controller plug-in {plugin.spec}: the factory called sys.exit({exc.code!r}); "
            "raise an exception to refuse the parameters instead"
        ) from None
    except Exception as exc:
        raise PluginError(
            f"controller plug-in {plugin.spec}: the factory raised "
            f"{type(exc).__name__}: {_one_line(exc)}"
        ) from None
    if not isinstance(ctl, Controller):
        raise PluginError(
            f"controller plug-in {plugin.spec}: the factory returned a {type(ctl).__name__}, "
            "not a controllers.Controller"
        )
    for what in ("sensors", "actuators", "internal_names"):
        names = getattr(ctl, what)
        if not isinstance(names, tuple) or not all(isinstance(n, str) for n in names):
            raise PluginError(
                f"controller plug-in {plugin.spec}: {type(ctl).__name__}.{what} must be a "
                f"tuple of names, got {names!r}"
            )
    if not ctl.actuators:
        raise PluginError(f"controller plug-in {plugin.spec}: the controller writes no actuator")
    return ctl


def _check_first_step(plugin: Plugin, loop: ClosedLoop) -> None:
    """Run ``initial_state`` and one ``step`` at the initial state on a copy of the controller
    (the plant's state is restored) and check shapes and finiteness."""
    ctl = loop.controller
    try:
        probe = copy.deepcopy(ctl)
    except Exception:
        probe = ctl  # the interface is pure: a controller that cannot be copied is still safe
    plant = loop.plant
    with loop.callback_installed():
        snap = plant.snapshot()
        plant.forward()
        t0, y0 = float(plant.data.time), plant.data.sensordata[loop.sensor_index].copy()
        plant.restore(snap)
    where = f"controller plug-in {plugin.spec}: at the first step (t={t0:g} s)"
    try:
        x0 = probe.initial_state(y0)
        out = probe.step(t0, y0, x0)
    except SystemExit as exc:
        raise PluginError(
            f"{where} the controller called sys.exit({exc.code!r}); raise an exception instead"
        ) from None
    except Exception as exc:
        msg = f"{where} the controller raised {type(exc).__name__}: {_one_line(exc)}"
        raise PluginError(msg) from None
    try:
        u, _, w = out
    except (TypeError, ValueError):
        raise PluginError(
            f"{where} step returned {type(out).__name__}; return ControlStep(u, state, internals)"
        ) from None
    try:
        u = np.asarray(u, dtype=float)
    except (TypeError, ValueError):
        raise PluginError(
            f"{where} the command is {type(u).__name__} {u!r:.60}, not numbers: return a float "
            "array with one entry per actuator"
        ) from None
    if u.shape != (len(ctl.actuators),):
        raise PluginError(
            f"{where} the command has shape {u.shape}, expected ({len(ctl.actuators)},) "
            f"for the actuators {', '.join(ctl.actuators)}"
        )
    if not np.all(np.isfinite(u)):
        raise PluginError(f"{where} the command is not finite: {u.tolist()}")
    if np.shape(w) != (len(ctl.internal_names),):
        raise PluginError(
            f"{where} the internals have shape {np.shape(w)}, expected "
            f"({len(ctl.internal_names)},) for internal_names {ctl.internal_names}"
        )


def plant_metrics(traj: Trajectory) -> Metrics:
    """Scenario-independent metrics: final value and peak magnitude of every sensor channel."""
    out: Metrics = {}
    for j, name in enumerate(traj.groups["plant/sensors"]):
        col = traj.values["plant/sensors"][:, j]
        out[f"{name}_final"] = float(col[-1])
        out[f"peak_abs_{name}"] = float(np.max(np.abs(col)))
    return out


def build_with(plugin: Plugin, scenario: Scenario, params: Any, seed: int) -> Setup:
    """``scenario.build(params, seed)`` with its controller replaced by the plug-in's."""
    setup = scenario.build(params, seed)
    info = plant_info(scenario.name, setup.loop)
    ctl = _call_factory(plugin, params, info)
    try:
        loop = ClosedLoop(setup.plant, ctl, setup.loop.control_every, setup.loop.sensing)
    except InvalidParameterError as exc:
        raise PluginError(f"controller plug-in {plugin.spec}: {exc}") from None
    _check_first_step(plugin, loop)

    def figures(traj: Trajectory, out_dir: Path) -> list[Path]:
        try:
            return setup.figures(traj, out_dir) if setup.figures is not None else []
        except KeyError:  # a figure of a channel the plug-in does not record
            return []

    metrics = setup.metrics if _metrics_apply(setup.metrics, loop) else plant_metrics
    return dataclasses.replace(setup, loop=loop, metrics=metrics, figures=figures)


def _metrics_apply(metrics: Callable[[Trajectory], Metrics], loop: ClosedLoop) -> bool:
    """Whether ``metrics`` finds every channel it reads in ``loop``'s record (tried on two
    rows of zeros: only a missing channel, a ``KeyError``, says no)."""
    groups = loop.channel_groups()
    groups.update({g: names for g, (names, _) in loop.derived_groups().items()})
    zeros = Trajectory(
        np.array([0.0, loop.plant.model.opt.timestep]),
        np.array([0, 1]),
        groups,
        {g: np.zeros((2, len(names))) for g, names in groups.items()},
    )
    try:
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            metrics(zeros)
    except KeyError:
        return False
    except Exception:
        return True
    return True


def with_plugin(scenario: Scenario, spec: str | None) -> tuple[Scenario, Plugin | None]:
    """``scenario`` whose ``build`` installs the plug-in ``spec`` (unchanged for None)."""
    if spec is None:
        return scenario, None
    plugin = load(spec)

    def build(params: Any, seed: int) -> Setup:
        return build_with(plugin, scenario, params, seed)

    return dataclasses.replace(scenario, build=build), plugin


def check(
    name: str, overrides: Mapping[str, str] | None, duration: float | None = None
) -> Plugin | None:
    """Build scenario ``name`` with the plug-in in ``overrides`` once, so that a bad plug-in
    fails with its one line before a campaign starts its workers; None without a plug-in."""

    spec, _ = split_plugin(overrides)
    if spec is None:
        return None
    scenario, params = resolve(name, overrides, duration)
    wrapped, plugin = with_plugin(scenario, spec)
    wrapped.build(params, 0)
    return plugin


@contextmanager
def substituted(name: str, spec: str | None) -> Iterator[Plugin | None]:
    """Within the block, the registry's scenario ``name`` runs the plug-in ``spec`` (for code
    that looks scenarios up by name, e.g. ``flexbed bench``); restored on exit."""
    from flexbed import scenarios

    original = scenarios.get(name)
    wrapped, plugin = with_plugin(original, spec)
    wrapped.build(original.defaults, 0)  # a bad plug-in fails here, before anything is timed
    scenarios.REGISTRY[name] = wrapped
    try:
        yield plugin
    finally:
        scenarios.REGISTRY[name] = original
