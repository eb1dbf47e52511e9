"""Stability of the 2-joint flexible arm: per-joint Popov/circle tests at the arm's inertia
bounds, and the coupled arm's linearised closed loop over its workspace.

``flexbed stability --arm --out DIR`` runs :func:`stability_report`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from flexbed.scenarios.arm import PAYLOAD_RANGE, ArmParams
from flexbed.sim.arm_dynamics import (
    JOINTS,
    build_rigid_arm2,
    coupled_closed_loop,
    gravity_stiffness,
    gravity_torque,
    inertia_bounds,
    link_mass_matrix,
    motor_inertias,
)

__all__ = ["coupled_eigen_margin", "stability_report"]


def coupled_eigen_margin(
    params: ArmParams, payloads: Sequence[float], n_grid: int = 13
) -> dict[str, object]:
    """Largest real part of the coupled arm's linearised closed loop over a pose grid.

    At each pose ``q`` (q_1, q_2 over [−π, π], ``n_grid`` points each) and payload, linearise
    at the static equilibrium: ``H(q)`` and ``G = ∂g/∂q`` from the rigid copy, incremental
    stiffness ``k_j + 3 p_j x_j²`` at ``x_j = h_j⁻¹(g_j(q))``, hysteresis element left out (the
    γ-loop linear part). See :func:`flexbed.sim.arm_dynamics.coupled_closed_loop`.
    """
    grid = np.linspace(-math.pi, math.pi, n_grid)
    vec = lambda name: np.array([getattr(params, f"{name}_{j}") for j in JOINTS])  # noqa: E731
    fb = [params.source(j) for j in JOINTS]
    h = [params.elastic(j) for j in JOINTS]
    worst, where = -math.inf, None
    for mass in payloads:
        rigid = build_rigid_arm2(replace(params.arm, payload_mass=mass))
        J = motor_inertias(rigid)
        for q1 in grid:
            for q2 in grid:
                q = (q1, q2)
                g = gravity_torque(rigid, q)
                x = [float(hj.inverse(gj)) for hj, gj in zip(h, g, strict=True)]
                K = np.array([hj.k + 3 * hj.p * xj**2 for hj, xj in zip(h, x, strict=True)])
                A = coupled_closed_loop(
                    link_mass_matrix(rigid, q),
                    gravity_stiffness(rigid, q),
                    J,
                    K,
                    vec("D"),
                    vec("B"),
                    vec("kp"),
                    vec("kd"),
                    vec("L"),
                    fb,
                )
                m = float(np.linalg.eigvals(A).real.max())
                if m > worst:
                    worst, where = m, {"q": [float(q1), float(q2)], "payload_mass": mass}
    return {
        "feedback": fb,
        "max_real_eigenvalue": worst,
        "hurwitz": worst < 0,
        "at": where,
        "n_grid": n_grid,
        "payloads": list(payloads),
    }


def stability_report(
    params: ArmParams,
    out_dir: Path,
    payload_range: tuple[float, float] = PAYLOAD_RANGE,
    points_per_decade: int = 1000,
) -> dict[str, object]:
    """Per-joint Popov/circle analysis
    (:func:`flexbed.analysis.stability.run_stability`) at each joint's
    ``H_min``/``H_max`` over the workspace and payload range, plus the coupled linear check.

    Joint j's linear part uses its own J_j, D_j, Kp_j, Kd_j, k_j, L_j, B_j, p_j; the γ sector
    bound is ``k2 = p_j x_max²`` with ``x_max = h_j⁻¹(u_max,j)`` (the torsion the motor torque
    limit can hold; 0.05 rad if unlimited). Writes ``out_dir/joint_j/`` and
    ``out_dir/arm_stability.json``.
    """
    from flexbed.analysis.stability import run_stability

    out_dir = Path(out_dir)
    bounds = inertia_bounds(params.arm, payload_range)
    J = motor_inertias(build_rigid_arm2(params.arm))
    joints = {}
    for j in JOINTS:
        el = params.elastic(j)
        u_max = getattr(params, f"u_max_{j}")
        x_max = float(el.inverse(u_max)) if u_max > 0 else 0.05
        k2 = max(el.p * x_max**2, 1e-9)
        over = {
            "J": repr(float(J[j - 1])),
            "H": repr(bounds.H_max[j - 1]),
            "H_min": repr(bounds.H_min[j - 1]),
            "H_max": repr(bounds.H_max[j - 1]),
            "D": repr(getattr(params, f"D_{j}")),
            "Kp": repr(getattr(params, f"kp_{j}")),
            "Kd": repr(getattr(params, f"kd_{j}")),
            "k": repr(el.k),
            "L": repr(getattr(params, f"L_{j}")),
            "B": repr(getattr(params, f"B_{j}")),
            "p": repr(el.p),
            "k2_gamma": repr(k2),
            "points_per_decade": str(points_per_decade),
        }
        doc = run_stability(over, out_dir / f"joint_{j}")
        summary = {}
        for end in ("H_min", "H_max"):
            r = doc[end]
            summary[end] = {
                "H": r["params"]["H"],
                "hurwitz": r["hurwitz"],
                "max_real_eigenvalue": r["max_real_eigenvalue"],
                "gamma_loop_G": {
                    k: r["gamma_loop_G"][k] for k in ("k2", "sigma_range", "k2_max", "circle_k2")
                },
                "delta_loop_sG": {
                    k: r["delta_loop_sG"][k]
                    for k in ("sigma_range", "k2_max", "circle_k2", "min_re", "w_min_re")
                },
            }
        summary["x_max"] = x_max
        summary["sG_rhp_H_critical"] = doc["sG_right_half_plane"]["H_critical"]
        joints[f"joint_{j}"] = summary
    lo, hi = payload_range
    coupled = {
        fb: coupled_eigen_margin(replace(params, torsion_feedback=fb), (lo, (lo + hi) / 2, hi))
        for fb in ("none", "vts", "encoder")
    }
    doc = {
        "inertia_bounds": bounds.to_json(),
        "motor_inertia": [float(v) for v in J],
        "per_joint": joints,
        "coupled_linear": coupled,
    }
    (out_dir / "arm_stability.json").write_text(
        json.dumps(doc, indent=2, ensure_ascii=False, default=str) + "\n"
    )
    return doc
