"""Seeded edits to the kernel sources for the mutation check (tests/test_mutation.py).

Each mutant is ``(name, file, original text, mutated text)``: one plausible slip in one formula
(a sign, an index, a dropped term or reference). Applied to a temporary copy of the sources,
every one must make at least one reference or differential test fail.
"""

from __future__ import annotations

HK, CK, WI = "hysteresis/kernels.py", "controllers/kernels.py", "flexbed/sim/compiled/wiring.py"
HC = "hysteresis/composite.py"
LO = "flexbed/sim/compiled/loop.py"  # recording and stepping of the compiled and hybrid loops
PK = "flexbed/sim/plant_kernels.py"  # the plant's arithmetic, both backends
SE, FR = "flexbed/sim/sensing.py", "controllers/friction.py"
FI = "flexbed/analysis/identify/fit.py"
MO = "flexbed/sim/models.py"  # the time-step rule every builder applies

MUTANTS: list[tuple[str, str, str, str]] = [
    ("stop_sign", HK, "y = s[STOP_MEM_Y] + p[STOP_STIFFNESS] * (x - s[STOP_MEM_X])",
     "y = s[STOP_MEM_Y] + p[STOP_STIFFNESS] * (x + s[STOP_MEM_X])"),
    ("play_radius", HK, "return max(x - p[PLAY_RADIUS], min(x + p[PLAY_RADIUS], s[PLAY_MEM_Y]))",
     "return max(x - p[PLAY_RADIUS], min(x - p[PLAY_RADIUS], s[PLAY_MEM_Y]))"),
    ("polynomial_cube", HK, "return p[POLY_K] * x + p[POLY_P] * x * x * x",
     "return p[POLY_K] * x + p[POLY_P] * x * x"),
    ("cardano_r", HK, "r = k / (3.0 * p)", "r = k / (2.0 * p)"),
    ("dahl_rate", HK, "return w0 * math.exp(-a * d)", "return w0 * math.exp(-0.5 * a * d)"),
    ("bouc_wen_limit", HK, "z_inf = A / bg", "z_inf = A / (bg + 1.0)"),
    ("pi_weight_index", HK, "w = PI_RADII + 2 + n", "w = PI_RADII + 1 + n"),
    ("maxwell_sum_sign", HK, "return p[MS_STIFFNESS + 2 + 2 * n] * x + total",
     "return p[MS_STIFFNESS + 2 + 2 * n] * x - total"),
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
    ("dahl_power_rate", HK, "base = max(w0**e - e * a * d, 0.0)", "base = max(w0**e - a * d, 0.0)"),
    ("bouc_wen_rk4_weight", HK, "2.0 * k2 + 2.0 * k3 + k4", "2.0 * k2 + k3 + k4"),
    ("bouc_wen_beta_gamma", HK, "(p[BW_BETA] * sg + p[BW_GAMMA]) * abs(zeta)",
     "(p[BW_BETA] + p[BW_GAMMA] * sg) * abs(zeta)"),
    ("maxwell_advance_order", HK,
     "        s[MS_MEM_FORCES + i] = maxwell_slip_force(p, s, x, i)\n    s[MS_MEM_X] = x",
     "        s[MS_MEM_X] = x\n        s[MS_MEM_FORCES + i] = maxwell_slip_force(p, s, x, i)"),
    ("stop_memory_unclipped", HK, "    y = stop_output(p, s, x)\n    s[STOP_MEM_X] = x",
     "    y = s[STOP_MEM_Y] + p[STOP_STIFFNESS] * (x - s[STOP_MEM_X])\n    s[STOP_MEM_X] = x"),
    ("extended_left_line", HK, "return m_l * (v - c_l), LEFT", "return m_l * (v + c_l), LEFT"),
    ("extended_outer_i_slope", HK, "out[EX_C_I - o] = u4 - m_i * v4",
     "out[EX_C_I - o] = u4 - m_s * v4"),
    ("joint_damping_sign", HK, "return h + damping * xdot", "return h - damping * xdot"),
    ("pd_ignores_theta_ref", CK, "    e = p[PD_THETA_REF] - theta\n    return",
     "    e = -theta\n    return"),
    ("vts_ignores_u_ff", CK, "u[0] = p[VTS_U_FF] + p[VTS_KP] * (e + x_fb)",
     "u[0] = p[VTS_KP] * (e + x_fb)"),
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
    ("sine_offset", CK, "return p[f + n] + acc", "return acc"),
    ("chirp_sweep_rate", CK, "0.5 * (f1 - f0) * t * t / p[CH_SWEEP_TIME]",
     "(f1 - f0) * t * t / p[CH_SWEEP_TIME]"),
    ("deadzone_rise_theta", CK, "theta = max(k, (c_r + rho_cr - ve) / f)", "theta = k"),
    ("backlash_fall_margin", CK, "    f = p[BL_RHO_CL] + (rho", "    f = p[BL_RHO_CR] + (rho"),
    ("inverse_sliding_stiffness", CK, "x = cubic_inverse(k, pp, r - f)",
     "x = cubic_inverse(k + ks, pp, r - f)"),
    ("wiring_part_stride", WI, "part_at(cfg, o + PART * i, par, mem)",
     "part_at(cfg, o + i, par, mem)"),
    ("wiring_commit_skips_last_part", WI,
     "        for _ in range(int(cfg[b + J_N_PARTS])):\n            kind,",
     "        for _ in range(int(cfg[b + J_N_PARTS]) - 1):\n            kind,"),
    ("wiring_force_gain", WI, "add_generalized_force(qfrc, dadr, cfg[b + F_GAIN], phi)",
     "add_generalized_force(qfrc, dadr, 1.0, phi)"),
    ("wiring_pd_velocity", WI, "u[0], w[0] = motor_pd(par, y[0], y[1])",
     "u[0], w[0] = motor_pd(par, y[0], 0.0)"),
    ("wiring_actuator_commit", WI, "operator_advance(kind, p, s, ctrl[aid])",
     "operator_advance(kind, p, s, 0.5 * ctrl[aid])"),
    ("loop_record_torque_sign", PK, "out[j] = -qfrc[dofs[j]]", "out[j] = qfrc[dofs[j]]"),
    ("loop_record_pose_world", LO, "pose[i, 7 * b + c] = xpos[3 * (b + 1) + c]",
     "pose[i, 7 * b + c] = xpos[3 * b + c]"),
    ("loop_state_not_kept", LO, "        cstate[:] = new_state\n", ""),
    ("hybrid_state_not_kept", LO, "                state, u, w = new_state, new_u, new_w\n",
     "                u, w = new_u, new_w\n"),
    # one per class of test added for issue 23 (NEW_MUTANTS)
    ("parallel_second_memoried_part_frozen", WI,
     "                operator_advance(kind, p, s, x)\n            o += PART",
     "                operator_advance(kind, p, s, x)\n                break\n"
     "            o += PART"),
    ("link_noise_from_motor_stream", SE, 'source_of = {"motor": 0, "link": 1}',
     'source_of = {"motor": 0, "link": 0}'),
    ("fs_zero_drops_coulomb", FR, "return fc, (fs if fs > 0.0 else fc), B",
     "return fc, (fs if fs > 0.0 else 0.0), B"),
    ("fit_dof_n", FI, "    return max(n - p, 1)", "    return max(n, 1)"),
    ("kernel_literal_offset", CK, "    e = p[VTS_THETA_REF] - theta", "    e = p[12] - theta"),
    ("memory_literal_offset", HK, "    if x >= s[EX_MEM_V]:", "    if x >= s[0]:"),
    ("dt_limit_excluded", MO, "math.isfinite(dt) and 0 < dt <= MAX_DT,",
     "math.isfinite(dt) and 0 < dt < MAX_DT,"),
]  # fmt: skip

#: The mutants of the classes of tests added for issue 23 (tests/test_mutation.py can run
#: them alone: FLEXBED_MUTATION=new).
NEW_MUTANTS = (
    "parallel_second_memoried_part_frozen", "link_noise_from_motor_stream",
    "fs_zero_drops_coulomb", "fit_dof_n", "kernel_literal_offset", "memory_literal_offset",
    "dt_limit_excluded",
)  # fmt: skip

#: Tests that must kill them, cheapest first (pytest stops at the first failure).
KILLERS = (
    "tests/test_kernel_references.py",
    "tests/test_identify_sigma.py",
    "tests/test_layout_by_name.py",
    "tests/test_noise_sources.py",
    "tests/test_parameter_edges.py::test_fs_zero_with_fc_means_no_stribeck_peak",
    "tests/test_hysteresis_elementary.py",
    "tests/test_hysteresis_operators.py",
    "tests/test_hysteresis_dahl_bouc_wen.py",
    "tests/test_hysteresis_prandtl_ishlinskii.py",
    "tests/test_hysteresis_extended.py",
    "tests/test_controller_references.py",
    "tests/test_smc_controllers.py",
    "tests/test_identify_excitation.py::test_chirp_is_a_decaying_linear_sweep",
    "tests/test_vts.py",
    "tests/test_arm.py",
    "tests/test_golden.py",
    "tests/test_differential.py",
    "tests/test_hybrid_loop.py",
    "tests/test_parameter_edges.py::test_the_glossary_range_is_the_builders",
)
