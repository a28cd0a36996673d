"""Benchmark: inverse kinematics, frames per second, three ways in one run.

1. ``torch``: ``workbench.mocap.ik.solve_ik``, all frames in one batch (Levenberg–Marquardt
   on autograd Jacobians through the PyTorch kinematics), offsets held at the table's;
2. ``mujoco-jacobian``: per frame, ``scipy.optimize.least_squares`` (trust region, joint
   limits as bounds) with analytic Jacobians from ``mujoco.mj_jac``, warm-started from the
   previous frame;
3. ``finite-differences``: the same, with the Jacobian by finite differences of MuJoCo's
   forward kinematics (the approach the paper rejected as too slow).

Same markers for all (synthetic, 5 mm noise, none missing), same neck prior, same offsets;
each method's marker RMSE and leg-joint RMSE against the truth are printed beside its speed,
so speeds compare at the accuracy each reaches. Ratios are against ``finite-differences``.
Run: python benchmarks/ik_speed.py [--frames 40 --clips 0047,0061,0026]
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np


def _per_frame(model, markers, observed, first, analytic: bool, neck_weight: float):
    from scipy.optimize import least_squares

    data = mujoco.MjData(model)
    bodies = [model.body(b).id for b in markers.body]
    local = markers[["pos_x_m", "pos_y_m", "pos_z_m"]].to_numpy(float)
    neck = np.array([model.jnt_qposadr[j] for j in range(model.njnt)
                     if model.joint(j).name.startswith("v")])
    low = np.where(model.jnt_limited, model.jnt_range[:, 0], -np.inf)
    high = np.where(model.jnt_limited, model.jnt_range[:, 1], np.inf)

    def points(q):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        rotations = data.xmat[bodies].reshape(-1, 3, 3)
        return data.xpos[bodies] + np.einsum("kij,kj->ki", rotations, local)

    def residual(q, target):
        return np.concatenate([(points(q) - target).ravel(),
                               neck_weight * (q[neck] - model.qpos0[neck])])

    def jacobian(q, target):
        world = points(q)
        mujoco.mj_comPos(model, data)
        rows = np.zeros((3 * len(bodies) + len(neck), model.nv))
        for k, (body, point) in enumerate(zip(bodies, world)):
            mujoco.mj_jac(model, data, rows[3 * k:3 * k + 3], None, point, body)
        rows[3 * len(bodies) + np.arange(len(neck)), neck] = neck_weight
        return rows

    q, solved = first.copy(), []
    for target in observed:
        fit = least_squares(residual, np.clip(q, low, high), jac=jacobian if analytic else "2-point",
                            bounds=(low, high), args=(target,), x_scale=1.0)
        q = fit.x
        solved.append(q)
    return np.array(solved)


def _errors(model, markers, fitted, observed, truth):
    from workbench.mocap.markers import marker_positions

    marker = np.sqrt(((marker_positions(model, fitted, markers) - observed) ** 2).sum(-1).mean())
    legs = [model.jnt_qposadr[j] for j in range(model.njnt)
            if model.joint(j).name[:2] in ("r_", "l_")]
    joint = np.degrees(np.sqrt(((fitted[:, legs] - truth[:, legs]) ** 2).mean()))
    return float(marker), float(joint)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=40, help="frames per clip")
    parser.add_argument("--clips", default="0047,0061,0026")
    args = parser.parse_args()
    from workbench.build import build_model
    from workbench.clips import load_clip
    from workbench.mocap.ik import IKConfig, first_guess, solve_ik
    from workbench.mocap.markers import load_markers, synthetic_markers

    model, markers = build_model("full"), load_markers()
    truth = [load_clip(n).qpos[:args.frames] for n in args.clips.split(",")]
    observed = [synthetic_markers(model, q, markers, 0.0, 0.005, seed=k)[0]
                for k, q in enumerate(truth)]
    frames = sum(len(q) for q in truth)
    config = IKConfig(offset_prior_m=1e-9)  # offsets fixed at the table's, as per frame
    neck_weight = config.marker_noise_m / config.neck_sigma_rad
    rows = []
    start = time.perf_counter()
    result = solve_ik(model, observed, markers, config)
    seconds = time.perf_counter() - start
    rows.append(("torch (batched LM)", seconds, np.concatenate(result.qpos)))
    for name, analytic in (("mujoco-jacobian", True), ("finite-differences", False)):
        start = time.perf_counter()
        fitted = [_per_frame(model, markers, o, first_guess(model, o[:1], markers)[0], analytic,
                             neck_weight) for o in observed]
        rows.append((name, time.perf_counter() - start, np.concatenate(fitted)))
    every, true_all = np.concatenate(observed), np.concatenate(truth)
    reference = frames / rows[-1][1]
    print(f"{frames} frames ({args.clips}), 5 mm noise, none missing")
    print(f"{'method':22s} {'frames/s':>9s} {'x FD':>6s} {'marker RMSE mm':>15s} "
          f"{'leg RMSE deg':>13s}")
    for name, seconds, fitted in rows:
        marker, joint = _errors(model, markers, fitted, every, true_all)
        print(f"{name:22s} {frames / seconds:9.1f} {frames / seconds / reference:6.2f} "
              f"{marker * 1000:15.2f} {joint:13.2f}")


if __name__ == "__main__":
    main()
