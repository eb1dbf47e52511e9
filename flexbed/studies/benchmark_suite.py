"""The benchmark's fixed suite: cases, sensing grades, payloads, seeds and entries.

Changing anything here changes the scores: bump ``SUITE_VERSION`` with it (results.json records
it, so two leaderboards are comparable only under the same version).

* **Joint cases** (``FULL``): the VTS paper's joint (Table I) with and without hysteresis (39)
  and gravity g = 2000 N m fed forward (``vts.{nohyst,hyst}_{nograv,grav}``), from
  θ = q = −1 rad at rest to θ_r = 0, link inertia H from the specified range [0.5, 2] kg m²
  (every design assumes H = 1), 1.5 s per run. The scenarios' own VTS settings follow the
  zoo's tuning rule (L = ω_o), so a plug-in wrapping the scenario's controller sees the same
  observer as the built-in entries.
* **Sensing grades** (docs/sensing.md): ``ideal`` (exact sensors); ``2^17+noise`` (motor and
  link encoders of 2¹⁷ counts/rev, velocity the filtered difference of the quantised angle at
  500 rad/s, motor-current torque noise σ_τ = 10 N m); ``2^14+noise+delay`` (2¹⁴ counts, the
  same noise, one control period of delay). The link *velocity* sensor, which the encoder-state
  entries read, has no model in the sensing layer and stays exact in every grade.
* **Arm case**: ``arm.regulate`` (ideal sensing, the arm has no sensing layer), payload
  {0, 2} kg, with the arm's own decentralised PD + torsion feedback (none / VTS / encoder): the
  zoo's laws are single-joint.
* **Robot case**: ``robot.posture`` on ``mjcf/arm3`` (three compliant hysteretic joints,
  the scenario's own design rule), from rest to the ``ready`` keyframe (a step), with
  its own PD + torsion feedback (none / VTS / encoder) per joint; ideal and the worst grade
  (the quick suite: ideal), its plant's stiffness as designed (``stiffness_scale`` = 1).
* The full suite runs ``backend=auto`` (the zoo, the arm and the robot have compiled kernels;
  a plug-in without one runs hybrid or python; a noisy grade runs the Python loop): every
  backend gives the same bits (tests/test_zoo_compiled.py), so a plug-in and a built-in with
  the same law still score alike. The quick suite runs ``backend=python``, so that CI does not
  compile the kernels.
"""

from __future__ import annotations

from dataclasses import dataclass

from controllers.zoo import ENTRIES, OBSERVERS
from flexbed.studies.benchmark_entries import design_of, spec_of_entry

__all__ = [
    "ARM_ENTRIES",
    "GRADES",
    "SUITE_VERSION",
    "Case",
    "Entry",
    "Grade",
    "suite",
]

SUITE_VERSION = "2"
PLUGIN_KEY = "controller_plugin"


@dataclass(frozen=True)
class Grade:
    name: str
    overrides: tuple[tuple[str, str], ...]
    description: str


_NOISE = (("velocity", "filtered"), ("velocity_cutoff", "500"), ("torque_noise", "10"))
GRADES = (
    Grade("ideal", (), "exact sensors, no delay"),
    Grade(
        "2^17+noise",
        (("counts_motor", "131072"), ("counts_link", "131072"), *_NOISE),
        "2^17 counts/rev encoders, filtered-difference velocity (500 rad/s), σ_τ = 10 N m",
    ),
    Grade(
        "2^14+noise+delay",
        (("counts_motor", "16384"), ("counts_link", "16384"), *_NOISE, ("delay", "1")),
        "2^14 counts/rev, the same noise, one control period of delay",
    ),
)


@dataclass(frozen=True)
class Entry:
    """A competitor: ``name`` (a zoo name or a plug-in's import path), the overrides that
    select it, its observer (None: no motor-side torsion estimate) and ``plugin``."""

    name: str
    overrides: tuple[tuple[str, str], ...]
    observer: str | None
    plugin: bool = False


@dataclass(frozen=True)
class Case:
    """One scenario under one sensing grade: its base overrides, payloads and seeds."""

    scenario: str
    grade: str
    base: tuple[tuple[str, str], ...]
    payload_key: str
    payloads: tuple[str, ...]
    seeds: int
    entries: tuple[Entry, ...]

    @property
    def id(self) -> str:
        return f"{self.scenario}@{self.grade}"


def _own_entries(prefix: str) -> tuple[Entry, ...]:
    """A multi-joint scenario's own decentralised PD + torsion feedback (none / VTS / encoder)."""
    return tuple(
        Entry(f"{prefix}:{name}", (("torsion_feedback", fb),), "vts" if fb == "vts" else None)
        for name, fb in (("pd", "none"), ("pd+vts", "vts"), ("pd+encoder", "encoder"))
    )


ARM_ENTRIES = _own_entries("arm")
ROBOT_ENTRIES = _own_entries("robot")
#: The robot case: mjcf/arm3 from rest at qpos0 to its "ready" keyframe (a step), named
#: explicitly so that the scores know the target.
ROBOT_BASE = (("posture", "0.6,0.9,-1.2"),)
ROBOT_GRADES = {"full": ("ideal", "2^14+noise+delay"), "quick": ("ideal",)}


def joint_entries(plugins: tuple[str, ...] = ()) -> tuple[Entry, ...]:
    zoo = tuple(
        Entry(name, ((PLUGIN_KEY, spec_of_entry(name)),), OBSERVERS.get(name)) for name in ENTRIES
    )
    extra = tuple(Entry(spec, ((PLUGIN_KEY, spec),), "plug-in", True) for spec in plugins)
    return zoo + extra


def rule_overrides(scenario: str) -> tuple[tuple[str, str], ...]:
    """The scenario's own VTS observer gain set by the tuning rule (L = ω_o)."""
    from flexbed.scenarios import get

    params = get(scenario).defaults
    design = design_of(params, params.dt * params.control_every)
    return (("L", repr(design.model.omega_o)),)


#: Full suite: scenario → grade → (payloads H [kg m²], seeds).
FULL = {
    "vts.hyst_grav": {
        "ideal": (("0.5", "1.0", "2.0"), 1),
        "2^17+noise": (("0.5", "2.0"), 2),
        "2^14+noise+delay": (("0.5", "2.0"), 2),
    },
    "vts.nohyst_grav": {g.name: (("0.5", "2.0"), 1) for g in GRADES},
    "vts.hyst_nograv": {"ideal": (("2.0",), 1), "2^14+noise+delay": (("2.0",), 1)},
    "vts.nohyst_nograv": {"ideal": (("2.0",), 1), "2^14+noise+delay": (("2.0",), 1)},
}
QUICK = {"vts.hyst_grav": {"ideal": (("2.0",), 1), "2^14+noise+delay": (("2.0",), 1)}}
DURATION, QUICK_DURATION = 1.5, 0.3


def suite(quick: bool = False, plugins: tuple[str, ...] = ()) -> tuple[tuple[Case, ...], float]:
    """``(cases, duration)`` of the full suite (``FULL``, 1.5 s runs) or the CI subset
    (``QUICK``: one joint case under the ideal and the worst grade, H = 2, and the arm at one
    payload, 0.3 s runs)."""
    entries = joint_entries(plugins)
    python = (("backend", "python" if quick else "auto"),)
    grades = {g.name: g for g in GRADES}
    cases: list[Case] = []
    for scenario, per_grade in (QUICK if quick else FULL).items():
        for grade, (payloads, seeds) in per_grade.items():
            base = (*python, *rule_overrides(scenario), *grades[grade].overrides)
            cases.append(Case(scenario, grade, base, "H", payloads, seeds, entries))
    arm_payloads = ("2.0",) if quick else ("0.0", "2.0")
    cases.append(
        Case("arm.regulate", "ideal", python, "payload_mass", arm_payloads, 1, ARM_ENTRIES)
    )
    for grade in ROBOT_GRADES["quick" if quick else "full"]:
        base = (*python, *ROBOT_BASE, *grades[grade].overrides)
        cases.append(
            Case("robot.posture", grade, base, "stiffness_scale", ("1.0",), 1, ROBOT_ENTRIES)
        )
    return tuple(cases), (QUICK_DURATION if quick else DURATION)
