"""Seeded edits to the kernel sources for the mutation check (tests/test_mutation.py).

Each mutant is ``(name, file, original text, mutated text)``: one plausible slip in one formula
(a sign, an index, a dropped term or reference). Applied to a temporary copy of the sources,
every one must make at least one reference or differential test fail.
"""

from __future__ import annotations

HK, CK, WI = "hysteresis/kernels.py", "controllers/kernels.py", "flexbed/sim/compiled/wiring.py"
HC = "hysteresis/composite.py"

MUTANTS: list[tuple[str, str, str, str]] = [
    ("stop_sign", HK, "y = s[1] + p[0] * (x - s[0])", "y = s[1] + p[0] * (x + s[0])"),
    ("play_radius", HK, "return max(x - p[0], min(x + p[0], s[0]))",
     "return max(x - p[0], min(x - p[0], s[0]))"),
    ("polynomial_cube", HK, "return p[0] * x + p[1] * x * x * x", "return p[0] * x + p[1] * x * x"),
    ("cardano_r", HK, "r = k / (3.0 * p)", "r = k / (2.0 * p)"),
    ("dahl_rate", HK, "return w0 * math.exp(-a * d)", "return w0 * math.exp(-0.5 * a * d)"),
    ("bouc_wen_limit", HK, "z_inf = A / bg", "z_inf = A / (bg + 1.0)"),
    ("pi_weight_index", HK, "total += max(x - r, min(x + r, s[i])) * p[2 + n + i]",
     "total += max(x - r, min(x + r, s[i])) * p[1 + n + i]"),
    ("maxwell_sum_sign", HK, "return p[2 + 2 * n] * x + total", "return p[2 + 2 * n] * x - total"),
    ("extended_right_line", HK, "return m_r * (v - c_r), RIGHT", "return m_r * (v + c_r), RIGHT"),
    ("parallel_drops_last_part", HK, "    for i in range(n):\n        total += part_output(",
     "    for i in range(n - 1):\n        total += part_output("),
    ("parallel_first_part_twice", HK,
     "    total = 0.0\n    for i in range(n):\n        total += part",
     "    total = part_output(parts, 0, x)\n    for i in range(n):\n        total += part"),
    ("parallel_one_entry_memory_stale", HC,
     "out = np.empty(self.state_size)\n        for p, s in zip(self.parts, self._slices(), "
     "strict=True):\n            if s.stop > s.start:",
     "out = np.array(state, dtype=float)\n        for p, s in zip(self.parts, self._slices(), "
     "strict=True):\n            if s.stop > s.start + 1:"),
    ("parallel_batch_first_slice", HC, "return ops[i].output_batch(u, states[:, slices[i]])",
     "return ops[i].output_batch(u, states[:, slices[0]])"),
    ("pd_ignores_theta_ref", CK, "    e = p[2] - theta\n    return", "    e = -theta\n    return"),
    ("vts_ignores_u_ff", CK, "u[0] = p[13] + p[0] * (e + x_fb)", "u[0] = p[0] * (e + x_fb)"),
    ("observer_gain", CK, "return a * r + (1.0 - a) * tau_mean",
     "return a * r + (1.0 + a) * tau_mean"),
    ("arm_none_uses_x_hat", CK, "            x_fb = theta - y[iy + 3] - x_ff\n        else:\n"
     "            x_fb = 0.0", "            x_fb = theta - y[iy + 3] - x_ff\n        else:\n"
     "            x_fb = x_hat"),
    ("inverse_sliding_sign", CK, "f = math.copysign(c, f)", "f = math.copysign(c, -f)"),
    ("smc_margin", CK, "return rho_c + (rho + r * rho_m * abs(v_e - c)) / den",
     "return rho_c + (rho + r * rho_m * abs(v_e)) / den"),
    ("smc_blend", CK, "v = 0.5 * (1.0 - sigma) * up[0] + 0.5 * (1.0 + sigma) * down[0]",
     "v = 0.5 * (1.0 + sigma) * up[0] + 0.5 * (1.0 - sigma) * down[0]"),
    ("phi_square", CK, "return x2 * x2 * math.cos(x1)", "return x2 * math.cos(x1)"),
    ("sine_offset", CK, "return p[2 + 2 * n] + acc", "return acc"),
    ("wiring_part_stride", WI, "    o += PART * i\n", "    o += i\n"),
    ("wiring_commit_skips_last_part", WI,
     "        for _ in range(int(cfg[b + 4])):\n            ps,",
     "        for _ in range(int(cfg[b + 4]) - 1):\n            ps,"),
    ("wiring_force_gain", WI, "qfrc[dadr] += cfg[b + 2] * phi_term(", "qfrc[dadr] += phi_term("),
    ("wiring_pd_velocity", WI, "u[0], w[0] = motor_pd(par, y[0], y[1])",
     "u[0], w[0] = motor_pd(par, y[0], 0.0)"),
    ("wiring_actuator_commit", WI,
     "operator_advance(int(cfg[b + 1]), par[ps : ps + pl], mem[ms : ms + ml], ctrl[aid])",
     "operator_advance(int(cfg[b + 1]), par[ps : ps + pl], mem[ms : ms + ml], 0.5 * ctrl[aid])"),
]  # fmt: skip

#: Tests that must kill them, cheapest first (pytest stops at the first failure).
KILLERS = (
    "tests/test_hysteresis_elementary.py",
    "tests/test_hysteresis_operators.py",
    "tests/test_hysteresis_dahl_bouc_wen.py",
    "tests/test_hysteresis_prandtl_ishlinskii.py",
    "tests/test_hysteresis_extended.py",
    "tests/test_controller_references.py",
    "tests/test_smc_controllers.py",
    "tests/test_vts.py",
    "tests/test_arm.py",
    "tests/test_golden.py",
    "tests/test_differential.py",
)
