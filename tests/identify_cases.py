"""Known laws and excitations for the identification tests: each case simulates its data with
the library's own operator (a different code path from the fitter's: the plant's order for the
joint laws is re-stated here sample by sample)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hysteresis import (
    BoucWen,
    Dahl,
    ExtendedHysteresis,
    JointTorqueLaw,
    MaxwellSlip,
    PrandtlIshlinskii,
)


def excitation(n: int = 400, duration: float = 4.0) -> tuple[np.ndarray, np.ndarray]:
    """Two-tone input with a decaying envelope (major loops, then nested minor loops)."""
    t = np.linspace(0.0, duration, n)
    u = np.exp(-t / 2.5) * (np.sin(2 * np.pi * 1.0 * t) + 0.4 * np.sin(2 * np.pi * 2.7 * t + 1))
    return t, u


@dataclass(frozen=True)
class Case:
    law: str
    true: dict[str, float]
    make: object  # values -> operator or JointTorqueLaw
    input_scale: float = 1.0
    fix: tuple[tuple[str, str], ...] = ()

    @property
    def joint(self) -> bool:
        return self.law in ("linear", "cubic", "hysteretic")

    def data(self, n: int = 400) -> dict[str, np.ndarray]:
        t, u = excitation(n)
        x = self.input_scale * u
        op = self.make(self.true)  # type: ignore[operator]
        if self.joint:
            xd = np.gradient(x, t)
            m, y = op.initial_state(float(x[0])), np.empty_like(x)
            for i in range(len(x)):
                y[i] = op.torque(float(x[i]), float(xd[i]), m)
                m = op.advance(float(x[i]), m)
            return {"t": t, "x": x, "x_velocity": xd, "y": y}
        return {"t": t, "x": x, "y": op.simulate(x)}

    def write(self, path: Path, noise: float = 0.0, seed: int = 0, n: int = 400) -> Path:
        d = self.data(n)
        if noise:
            rng = np.random.default_rng(seed)
            d["y"] = d["y"] + noise * float(np.std(d["y"])) * rng.standard_normal(len(d["y"]))
        np.savez(path, **d)
        return path


_EXT = ExtendedHysteresis()
PI_RADII = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5)

CASES = {
    c.law: c
    for c in (
        Case("linear", {"k": 1e4, "D": 5.0}, lambda v: JointTorqueLaw.linear(**v), 0.1),
        Case("cubic", {"k": 1e4, "p": 1e5, "D": 5.0}, lambda v: JointTorqueLaw.cubic(**v), 0.1),
        Case(
            "hysteretic",
            {"k": 1e4, "p": 1e5, "c": 100.0, "D": 5.0, "k_stick": 2e5},
            lambda v: JointTorqueLaw.hysteretic(**v),
            0.1,
        ),
        Case(
            "bouc_wen",
            {"k": 2.0, "ratio": 0.2, "beta": 3.0, "gamma": 1.0},
            lambda v: BoucWen(A=1.0, n=1.0, **v),
            fix=(("n", "1"),),
        ),
        Case("dahl", {"sigma": 20.0, "fc": 1.5, "alpha": 1.3}, lambda v: Dahl(**v)),
        Case(
            "prandtl_ishlinskii",
            {f"w{i}": w for i, w in enumerate((1.0, 0.5, 0.3, 0.2, 0.1, 0.05))},
            lambda v: PrandtlIshlinskii(PI_RADII, tuple(v[f"w{i}"] for i in range(6))),
            fix=(("radii", ",".join(map(str, PI_RADII))),),
        ),
        Case(
            "maxwell_slip",
            {"k0": 1.0, "k1": 5.0, "f1": 0.5, "k2": 3.0, "f2": 1.2},
            lambda v: MaxwellSlip((v["k1"], v["k2"]), (v["f1"], v["f2"]), v["k0"]),
        ),
        Case(
            "extended",
            {
                "m_r": 5.5,
                "m_l": 7.0,
                "m_t": 0.6,
                "m_b": 0.4,
                "c_t": 1.2,
                "c_r": 0.9,
                "c_b": -0.8,
                "c_l": -1.1,
            },
            lambda v: ExtendedHysteresis(**v),
            2.5,
        ),
        Case(
            "backlash",
            {"slope": 2.0, "c_r": 0.2, "c_l": -0.3},
            lambda v: ExtendedHysteresis.backlash(**v),
        ),
        Case(
            "dead_zone",
            {"m_s": 2.0, "m_i": 1.5, "c_r": 0.2, "c_l": -0.3},
            lambda v: ExtendedHysteresis.dead_zone(**v),
        ),
    )
}
