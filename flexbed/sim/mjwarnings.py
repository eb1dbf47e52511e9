"""MuJoCo warnings that mean a step did not simulate what it was told, as exceptions.

MuJoCo counts warnings in ``mjData.warning`` and carries on: it zeroes every control when one
is NaN, Inf or larger than 1e10 (``mjWARN_BADCTRL``), drops contacts and constraints when its
buffers are full, and regularises a near-singular inertia. A run that continues after any of
these reports a trajectory that was not the one asked for, so the runner checks the counters
after every chunk of steps on every backend (they live in ``mjData``, whoever steps it) and
fails the run with the first warning's text.
"""

from __future__ import annotations

import mujoco

from flexbed.errors import DivergenceError, MuJoCoWarningError
from flexbed.sim.plant import BAD_WARNING_INDICES

__all__ = ["FATAL_WARNINGS", "raise_on_warnings"]

W = mujoco.mjtWarning
#: Every MuJoCo 4 warning, with what it means for the run and what to change.
FATAL_WARNINGS: dict[int, str] = {
    int(W.mjWARN_BADCTRL): "MuJoCo zeroed every control because one was NaN, Inf or larger "
    "than 1e10, so the commands were not applied: lower the gains or bound the command",
    int(W.mjWARN_CONTACTFULL): "MuJoCo's contact buffer was full and contacts were dropped: "
    "raise <size nconmax> in the MJCF",
    int(W.mjWARN_CNSTRFULL): "MuJoCo's constraint buffer was full and constraints were "
    "dropped: raise <size njmax> in the MJCF",
    int(W.mjWARN_INERTIA): "the mass matrix is too close to singular to simulate: check the "
    "inertias",
}
_DIVERGED = BAD_WARNING_INDICES  # the plant's divergence rule


def raise_on_warnings(model: mujoco.MjModel, data: mujoco.MjData, texts: list[str]) -> None:
    """Raise if ``data`` counted a warning since its counters were last cleared.

    ``texts`` are MuJoCo's captured warning messages (the first of each kind, with the time
    it happened). Divergence warnings raise :class:`DivergenceError`, the others
    :class:`MuJoCoWarningError`; both carry the time and step at which the check ran.
    """
    counted = [i for i in range(int(W.mjNWARNING)) if data.warning[i].number]
    if not counted:
        return
    t = float(data.time)
    step = round(t / model.opt.timestep)
    first = texts[0].split(". The simulation")[0] if texts else f"warning {counted[0]}"
    seen = next((x for x in texts if "Time = " in x), "")
    when = f"t={seen.rsplit('Time = ', 1)[1].rstrip('.')} s" if seen else f"before t={t:.6g} s"
    for i in counted:
        if i in _DIVERGED:
            raise DivergenceError(
                f"simulation diverged ({first}, first at {when}): reduce dt, switch to "
                "integrator=implicitfast or rk4, or lower the gains",
                time=t,
                step=step,
            )
    raise MuJoCoWarningError(
        f"{FATAL_WARNINGS[counted[0]]} ({first}, first at {when}, "
        f"{data.warning[counted[0]].number} times by t={t:.6g} s)",
        time=t,
        step=step,
    )
