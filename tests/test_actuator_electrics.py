"""Motor electrics of the actuator plant (flexbed.sim.electrics, flexbed.sim.actuator) against
closed forms, scipy and the FFT of the delivered torque."""

from __future__ import annotations

import json
import math
import tomllib

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from actuators import actuator_path
from controllers import SineTorque
from flexbed.sim.actuator import build_actuator_plant, load_actuator
from flexbed.sim.electrics import MotorElectrics
from flexbed.sim.simulation import ClosedLoop

SENS = "plant/sensors"


def spec_with(tmp_path, motor=None, gear=None, bar="keep"):
    """The Orange file with some keys replaced, written as a new TOML file."""
    data = tomllib.loads(actuator_path("tree_orange_80").read_text(encoding="utf-8"))
    data["motor"].update(motor or {})
    data["gear"].update(gear or {})
    if bar is None:
        data.pop("torsion_bar")
    lines = ['source = "a modified copy of tree_orange_80 (test)"']
    for table in ("motor", "gear", "torsion_bar"):
        if table not in data:
            continue
        lines.append(f"[{table}]")
        for k, v in data[table].items():
            lines.append(f"{k} = {json.dumps(v)}")
    path = tmp_path / "actuator.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return load_actuator(path)


def run(plant, command, steps, amplitude=0.0, frequency=1.0, speed=0.0):
    """``steps`` of the command ``command + amplitude sin(2π frequency t)`` from rest, or with
    the whole chain turning at ``speed`` [rad/s, link side]."""
    plant.data.qvel[0] = speed
    loop = ClosedLoop(plant, SineTorque((amplitude,), (frequency,), offset=command))
    rec = loop.new_recorder()
    with plant.callback_installed():
        loop.start()
        loop.run(steps, rec)
    return rec.trajectory()


#: A rotor held by its static friction (exact stick): the electrics see ω_m = 0.
LOCKED = {"coulomb": 50.0, "static_friction": 50.0}


def test_rl_step_of_a_locked_rotor_is_the_closed_form(tmp_path):
    """V = 2 V on a stuck rotor: N k_t i(t) with i = V/R (1 − e^{−t R/L}), to 1e-9 relative,
    and the rotor angle does not move."""
    spec = spec_with(tmp_path, {**LOCKED, "current_bandwidth": 0.0})
    plant = build_actuator_plant(spec, H=0.5, dt=1e-4)
    tr = run(plant, 2.0, 50)
    m = spec.motor
    t = tr.time[1:] - 1e-4  # row k reports the torque applied over the step before it
    i = 2.0 / m.resistance * (1.0 - np.exp(-t * m.resistance / m.inductance))
    torque = tr.channel(SENS, "motor_torque")[1:]
    np.testing.assert_allclose(torque, 80 * m.torque_constant * i, rtol=1e-9, atol=1e-12)
    assert np.all(tr.channel(SENS, "motor_angle") == 0.0)


def test_current_loop_is_first_order_with_the_stated_bandwidth(tmp_path):
    """Locked rotor, i* = 3 A: i = i*(1 − e^{−ω_c t}) (the PI zero cancels L/R), to 1e-9; a sine
    i* at ω_c comes out with gain 1/√2 and phase −45° (within 0.5 %, 0.1°, after the held
    reference's own dt/2 lag): the −3 dB bandwidth is ω_c."""
    wc = 2 * math.pi * 500.0
    spec = spec_with(tmp_path, {**LOCKED, "current_bandwidth": wc})
    kt, N = spec.motor.torque_constant, 80
    step = run(build_actuator_plant(spec, H=0.5, dt=1e-4), 3.0, 40)
    t = step.time[1:] - 1e-4
    i = step.channel(SENS, "motor_torque")[1:] / (N * kt)
    np.testing.assert_allclose(i, 3.0 * (1 - np.exp(-wc * t)), rtol=1e-9, atol=1e-12)
    f = wc / (2 * math.pi)
    sine = run(build_actuator_plant(spec, H=0.5, dt=1e-5), 0.0, 20000, amplitude=1.0, frequency=f)
    t = sine.time[1:] - 1e-5
    i = sine.channel(SENS, "motor_torque")[1:] / (N * kt)
    late = t >= 0.02  # 10 periods: the transient e^{−ω_c t} is gone
    basis = np.column_stack([np.sin(wc * t[late]), np.cos(wc * t[late])])
    a, b = np.linalg.lstsq(basis, i[late], rcond=None)[0]
    assert math.hypot(a, b) == pytest.approx(1 / math.sqrt(2), rel=5e-3)
    # The reference is held over each step (ZOH): it lags its samples by dt/2.
    lag = math.degrees(wc * 1e-5 / 2)
    assert math.degrees(math.atan2(b, a)) == pytest.approx(-45.0 - lag, abs=0.1)


def test_bus_voltage_and_current_limits_hold():
    e = MotorElectrics(0.078, 0.318, 2e-4, bandwidth=6000.0, bus_voltage=10.0, current_limit=4.0)
    state = e.initial_state()
    for _ in range(2000):
        assert abs(e.voltage(100.0, state)) <= 10.0
        state = e.advance(100.0, 0.0, state, 1e-5)
    assert state[0] == pytest.approx(4.0, rel=1e-6)  # i* clipped to the current limit
    volt = MotorElectrics(0.078, 0.318, 2e-4, bus_voltage=10.0)
    assert volt.voltage(48.0, volt.initial_state()) == 10.0


def test_dc_motor_speed_step_against_scipy(tmp_path):
    """Voltage step 24 V on the whole chain (rotor, gearbox, gear, bar, link; all linear, no
    dry friction) against solve_ivp of the same 7 equations written out here. The plant holds
    the current over each step (error O(dt)): at dt = 2e-5 the link speed agrees within 0.3 %
    of its final value, the current within 1 %."""
    spec = spec_with(tmp_path, {"coulomb": 0.0, "static_friction": 0.0, "current_bandwidth": 0.0})
    H, dt, T = 0.5, 2e-5, 0.05
    tr = run(build_actuator_plant(spec, H=H, dt=dt), 24.0, round(T / dt))
    m, gr, bar = spec.motor, spec.gear, spec.torsion_bar
    N, kt, R, L = gr.ratio, m.torque_constant, m.resistance, m.inductance
    J, B, Ig, Hl = m.inertia * N**2, m.viscous * N**2, gr.inertia, H + bar.inertia

    def rhs(t, s):
        i, th, w, thg, wg, q, wq = s
        tg = gr.stiffness * (th - thg) + gr.damping * (w - wg)
        tb = bar.stiffness * (thg - q) + bar.damping * (wg - wq)
        return [(24.0 - R * i - kt * N * w) / L, w, (N * kt * i - B * w - tg) / J,
                wg, (tg - tb) / Ig, wq, tb / Hl]  # fmt: skip

    ref = solve_ivp(rhs, (0, T), np.zeros(7), method="LSODA", rtol=1e-10, atol=1e-12,
                    dense_output=True)  # fmt: skip
    s = ref.sol(tr.time)
    wq = tr.channel(SENS, "link_velocity")
    assert np.max(np.abs(wq - s[6])) <= 3e-3 * abs(s[6, -1])
    i = tr.channel(SENS, "motor_torque")[1:] / (N * kt)
    i_ref = ref.sol(tr.time[1:] - dt)[0]
    assert np.max(np.abs(i - i_ref)) <= 1e-2 * np.max(np.abs(i_ref))


def test_ripple_and_cogging_spectrum_matches_the_file(tmp_path):
    """Current-controlled (i* = 2 A) rotor turning steadily (rotor 1e-2 kg m², link 1000 kg m²,
    started at 1 rad/s: speed and back-EMF constant, so i = i*; with the file's 3.6e-5 kg m²
    rotor the ripple shakes the rotor and the back-EMF moves i by 1 %): the torque, resampled on
    a uniform grid of the rotor angle θ_m = N θ over whole revolutions, has the file's
    harmonics (ripple order 6 of relative 0.02 → 0.02 k_t i; cogging orders 12 and 18) within
    1 %, and nothing at an order the file does not have."""
    ripple = [[6.0, 0.02, 0.3]]
    cogging = [[12.0, 0.004, 0.0], [18.0, 0.002, 1.0]]
    motor = {"coulomb": 0.0, "static_friction": 0.0, "ripple": ripple, "cogging": cogging,
             "inertia": 1e-2, "current_bandwidth": 2 * math.pi * 2000}  # fmt: skip
    spec = spec_with(tmp_path, motor)
    tr = run(build_actuator_plant(spec, H=1000.0, dt=2e-5), 2.0, 12000, speed=1.0)
    N, kt = 80, spec.motor.torque_constant
    theta_m = N * tr.channel(SENS, "motor_angle")[:-1]  # the torque in row k+1 acted from row k
    tau_m = tr.channel(SENS, "motor_torque")[1:] / N
    late = tr.time[:-1] >= 0.02  # the current loop has settled
    th, tau = theta_m[late], tau_m[late]
    revs = math.floor((th[-1] - th[0]) / (2 * math.pi))
    assert revs >= 2
    grid = th[0] + np.arange(revs * 512) * (2 * math.pi / 512)
    spectrum = np.abs(np.fft.rfft(np.interp(grid, th, tau))) * 2 / len(grid)
    order = lambda n: spectrum[int(n * revs)]  # noqa: E731
    i_mean = np.mean(tau) / kt
    assert order(6) == pytest.approx(0.02 * kt * i_mean, rel=0.01)
    assert order(12) == pytest.approx(0.004, rel=0.01)
    assert order(18) == pytest.approx(0.002, rel=0.01)
    assert order(9) < 1e-2 * order(18)  # nothing where the file has nothing
