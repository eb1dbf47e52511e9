"""VTS paper, Section V-C, Table I: the numerical example's values, written once.

Read by the joint plant (:class:`flexbed.scenarios.joint.JointPlantParams`), the VTS scenarios
(:mod:`flexbed.scenarios.vts`: gains, start, gravity, the inertia corners) and the stability
analysis behind ``flexbed stability``
(:class:`flexbed.analysis.stability.StabilityParams`). Importing it costs nothing (no
MuJoCo), so the analysis does not pull in the simulation stack.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["TABLE_I", "VTSTableI"]


@dataclass(frozen=True)
class VTSTableI:
    """Table I (SI units; angles in rad, torques in N·m).

    J: motor inertia [kg m²]; H_min, H_max: bounds of the link inertia H(q) [kg m²] (the time
    runs use H = H_max); D: joint damping [N m s/rad]; k [N m/rad], p [N m/rad³]: stiffness
    h(x) = k x + p x³ (34); c: Coulomb torque of the hysteresis term (39) [N m]; g: constant
    link load of the gravity cases [N m]; Kp [N m/rad], Kd [N m s/rad]: PD gains (12);
    L: observer gain (10) [1/s]; e0: initial regulation error e(0) = θ_r − θ(0) [rad];
    B: motor viscous friction f = B θ̇ [N m s/rad] (not in the table; the paper takes B = 0).
    """

    J: float = 1.0
    H_min: float = 0.5
    H_max: float = 2.0
    D: float = 5.0
    k: float = 1e4
    p: float = 1e4
    c: float = 1e3
    g: float = 2000.0
    Kp: float = 1e4
    Kd: float = 200.0
    L: float = 10.0
    e0: float = 1.0
    B: float = 0.0


#: The values as printed in the paper.
TABLE_I = VTSTableI()
