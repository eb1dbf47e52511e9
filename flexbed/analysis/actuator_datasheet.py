"""``flexbed actuator FILE``: the datasheet of an actuator file and its linearised Bode plots.

Figures (link side unless stated; ratio N, rotor inertia J_m, output inertias I_g, I_b):

* reflected inertia = inertia × ratio² (``J = J_m N²``), electrical time constant τ_e = L/R;
* natural frequencies of the undamped linearised chain (dry friction and ripple left out):
  *locked output* (the link held, q ≡ 0) and *free* (nothing attached to the output: only the
  bar's own inertia I_b beyond it), the square roots of the eigenvalues of M⁻¹K with
  M = diag(J, I_g[, I_b]) and K the chain's spring matrix (k_g, k_b);
* peak / continuous torque N k_t i_peak / N k_t i_cont; no-load speed V/(k_t N); stall torque
  N k_t V/R; the torque–speed curve ``τ(ω) = min(τ_peak, N k_t (V − k_t N ω)/R)``;
* Bode plots (python-control) of the linearised chain from the motor current i to the link
  angle q (link inertia ``--link-inertia`` H added to the output) and to the joint torque
  (the torque of the last compliance, output locked).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flexbed.sim.actuator import ActuatorSpec, load_actuator

__all__ = ["Datasheet", "add_parser", "chain_matrices", "datasheet", "run", "state_space"]


def chain_matrices(spec: ActuatorSpec, output: str, H: float = 0.0):
    """``(M, D, K, names)`` of the linearised chain; ``output``: ``locked`` | ``free`` | ``load``
    (the link inertia H added to the output)."""
    g, bar = spec.gear, spec.torsion_bar
    J, B = spec.reflected_inertia, spec.reflected_friction().B
    kg, dg = g.linear_stiffness, g.damping
    if bar is None:  # rotor —k_g— output (gear inertia on the output)
        if output == "locked":
            return np.diag([J]), np.diag([B + dg]), np.diag([kg]), ("motor",)
        m_out = g.inertia + (H if output == "load" else 0.0)
        M = np.diag([J, m_out])
        K = kg * np.array([[1.0, -1.0], [-1.0, 1.0]])
        Dm = dg * np.array([[1.0, -1.0], [-1.0, 1.0]]) + np.diag([B, 0.0])
        return M, Dm, K, ("motor", "link")
    kb, db = bar.stiffness, bar.damping
    if output == "locked":
        M = np.diag([J, g.inertia])
        K = np.array([[kg, -kg], [-kg, kg + kb]])
        Dm = np.array([[B + dg, -dg], [-dg, dg + db]])
        return M, Dm, K, ("motor", "gear")
    m_out = bar.inertia + (H if output == "load" else 0.0)
    M = np.diag([J, g.inertia, m_out])
    K = np.array([[kg, -kg, 0.0], [-kg, kg + kb, -kb], [0.0, -kb, kb]])
    Dm = np.array([[B + dg, -dg, 0.0], [-dg, dg + db, -db], [0.0, -db, db]])
    return M, Dm, K, ("motor", "gear", "link")


def natural_frequencies(spec: ActuatorSpec, output: str) -> np.ndarray:
    """Undamped natural frequencies [rad/s] (rigid-body modes left out), ascending."""
    M, _, K, _ = chain_matrices(spec, output)
    w2 = np.sort(np.real(np.linalg.eigvals(np.linalg.solve(M, K))))
    return np.sqrt(w2[w2 > 1e-9 * max(w2.max(), 1.0)])


def state_space(spec: ActuatorSpec, output: str, H: float = 0.0):
    """``(A, B, C)`` with state (angles, velocities), input the motor current i [A]; outputs
    the link angle (last coordinate; ``load``/``free``) and the torque of the last compliance."""
    M, Dm, K, names = chain_matrices(spec, output, H)
    n = len(names)
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ Dm]])
    b = np.zeros(n)
    b[0] = spec.gear.ratio * spec.motor.torque_constant
    Bm = np.concatenate([np.zeros(n), Minv @ b]).reshape(-1, 1)
    kl, dl = (
        (spec.torsion_bar.stiffness, spec.torsion_bar.damping)
        if spec.torsion_bar
        else (spec.gear.linear_stiffness, spec.gear.damping)
    )
    angle = np.zeros(2 * n)
    angle[n - 1] = 1.0
    torque = np.zeros(2 * n)  # τ = k_l (φ_{n−2} − φ_{n−1}) + d_l (…); locked: k_l φ_{n−1}
    if output == "locked":
        torque[n - 1], torque[2 * n - 1] = kl, dl
    else:
        torque[n - 2], torque[n - 1] = kl, -kl
        torque[2 * n - 2], torque[2 * n - 1] = dl, -dl
    return A, Bm, np.vstack([angle, torque])


@dataclass(frozen=True)
class Datasheet:
    spec: ActuatorSpec
    reflected_inertia: float
    electrical_time_constant: float
    locked_frequencies: np.ndarray
    free_frequencies: np.ndarray
    peak_torque: float
    continuous_torque: float
    no_load_speed: float
    stall_torque: float
    curve_speed: np.ndarray
    curve_torque: np.ndarray


def torque_speed_curve(spec: ActuatorSpec, points: int = 11) -> tuple[np.ndarray, np.ndarray]:
    """Output torque available at the bus voltage over [0, no-load speed], capped at the peak."""
    m, N = spec.motor, spec.gear.ratio
    w = np.linspace(0.0, spec.no_load_speed, points)
    tau = N * m.torque_constant * (m.bus_voltage - m.torque_constant * N * w) / m.resistance
    if spec.peak_torque > 0:
        tau = np.minimum(tau, spec.peak_torque)
    return w, tau


def datasheet(spec: ActuatorSpec) -> Datasheet:
    w, tau = torque_speed_curve(spec)
    return Datasheet(
        spec, spec.reflected_inertia, spec.motor.electrics().time_constant,
        natural_frequencies(spec, "locked"), natural_frequencies(spec, "free"),
        spec.peak_torque, spec.continuous_torque, spec.no_load_speed, spec.stall_torque, w, tau,
    )  # fmt: skip


def _hz(w: np.ndarray) -> str:
    return ", ".join(f"{x / (2 * np.pi):.1f} Hz" for x in w) or "none"


def format_datasheet(d: Datasheet) -> str:
    s = d.spec
    lines = [
        f"actuator: {s.name}  ({s.path})",
        f"source: {' '.join(s.source.split())}",
        f"assumed: {'; '.join(s.assumed) or 'nothing'}",
        f"ratio N: {s.gear.ratio:g}   torsion bar: {'yes' if s.torsion_bar else 'no'}",
        f"reflected inertia = inertia × ratio² = {s.motor.inertia:.4g} × {s.gear.ratio:g}² = "
        f"{d.reflected_inertia:.4g} kg m²",
        f"electrical time constant L/R = {d.electrical_time_constant * 1e3:.4g} ms",
        f"natural frequencies, output locked: {_hz(d.locked_frequencies)}",
        f"natural frequencies, output free:   {_hz(d.free_frequencies)}",
        f"peak torque: {d.peak_torque:.4g} N m   continuous torque: {d.continuous_torque:.4g} N m",
        f"no-load speed V/(k_t N): {d.no_load_speed:.4g} rad/s   stall torque N k_t V/R: "
        f"{d.stall_torque:.4g} N m"
        + (
            f"   file's max output speed: {s.max_output_speed:g} rad/s"
            if s.max_output_speed
            else ""
        ),
        "torque-speed curve (bus voltage, capped at the peak torque):",
        "  speed [rad/s]   torque [N m]",
    ]
    lines += [
        f"  {w:13.4g}   {t:12.4g}" for w, t in zip(d.curve_speed, d.curve_torque, strict=True)
    ]
    return "\n".join(lines)


#: The files ``flexbed actuator --out DIR`` writes (and may replace with ``--overwrite``).
BODE_FILES = ("bode_link_angle.png", "bode_joint_torque.png")


def write_bode(spec: ActuatorSpec, out: Path, H: float) -> list[Path]:
    """Bode plots of current → link angle (load H) and current → joint torque (locked)."""
    import control
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for tag, output, row, title in (
        ("link_angle", "load", 0, f"motor current → link angle (link inertia {H:g} kg m²)"),
        ("joint_torque", "locked", 1, "motor current → joint torque (output locked)"),
    ):
        A, B, C = state_space(spec, output, H)
        sys = control.ss(A, B, C[row : row + 1], np.zeros((1, 1)))
        w = np.logspace(0, 5, 800)
        mag, phase, w = control.frequency_response(sys, w)
        fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
        ax1.semilogx(w / (2 * np.pi), 20 * np.log10(np.abs(np.squeeze(mag))))
        ax1.set_ylabel("magnitude [dB]")
        ax2.semilogx(w / (2 * np.pi), np.degrees(np.unwrap(np.squeeze(phase))))
        ax2.set_ylabel("phase [deg]")
        ax2.set_xlabel("frequency [Hz]")
        ax1.set_title(f"{spec.name}: {title}", fontsize=9)
        path = out / f"bode_{tag}.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        paths.append(path)
    return paths


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("actuator", help="print an actuator file's datasheet and write Bode plots")
    p.add_argument("file", help="an actuator file: a shipped name (tree_orange_80) or a path")
    p.add_argument("--out", default="actuator_datasheet", help="directory for the Bode plots")
    p.add_argument(
        "--overwrite", action="store_true", help="replace an earlier datasheet in --out"
    )
    p.add_argument(
        "--link-inertia", type=float, default=1.0,
        help="link inertia H [kg m²] on the output for current → link angle (default 1)",
    )  # fmt: skip


def run(args: argparse.Namespace) -> int:
    from flexbed.errors import InvalidParameterError

    if not args.link_inertia > 0:
        raise InvalidParameterError(f"need --link-inertia > 0 kg m², got {args.link_inertia}")
    from flexbed.traces.rundir import claim_output_dir, files_named

    spec = load_actuator(args.file)
    print(format_datasheet(datasheet(spec)))
    out = Path(args.out)
    # the run-directory rule: a directory holding files is refused unless --overwrite, and
    # then only this command's own files (the Bode plots) are replaced
    held, _ = claim_output_dir(out, args.overwrite, "datasheet", files_named(*BODE_FILES))
    try:
        paths = write_bode(spec, out, args.link_inertia)
    finally:
        held.release()
    for path in paths:
        print(f"wrote {path}")
    return 0
