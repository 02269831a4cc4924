"""End-effector controller: damped least squares on the "tcp" site.

`Ik.solve(q0, pos, mat)` returns arm joint targets for a TCP pose, starting from q0. It works on a
scratch MjData so the simulation state is untouched."""

from __future__ import annotations

import mujoco
import numpy as np

from .scene import ARM_JOINTS


def rot_y(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


# TCP orientation with the gripper pointing down and the fingers closing along world y.
R_DOWN = np.array([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]])
# Gripper pointing along +x (horizontal), fingers closing along world z (above/below a bar).
R_FORWARD = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def orientation_error(target: np.ndarray, current: np.ndarray) -> np.ndarray:
    """Axis-angle vector rotating `current` onto `target` (world frame)."""
    qt = np.zeros(4)
    qc = np.zeros(4)
    mujoco.mju_mat2Quat(qt, target.reshape(9))
    mujoco.mju_mat2Quat(qc, current.reshape(9))
    err = np.zeros(3)
    mujoco.mju_subQuat(err, qt, qc)  # expressed in the current (local) frame
    return current @ err


class Ik:
    def __init__(self, model: mujoco.MjModel, damping: float = 0.03):
        self.model = model
        self.data = mujoco.MjData(model)
        self.site = model.site("tcp").id
        self.qadr = np.array([model.joint(j).qposadr[0] for j in ARM_JOINTS])
        self.dadr = np.array([model.joint(j).dofadr[0] for j in ARM_JOINTS])
        self.lo = np.array([model.joint(j).range[0] for j in ARM_JOINTS])
        self.hi = np.array([model.joint(j).range[1] for j in ARM_JOINTS])
        self.damping = damping
        self._jp = np.zeros((3, model.nv))
        self._jr = np.zeros((3, model.nv))

    def fk(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        self.data.qpos[self.qadr] = q
        mujoco.mj_kinematics(self.model, self.data)
        return self.data.site_xpos[self.site].copy(), self.data.site_xmat[self.site].reshape(3, 3).copy()

    def solve(self, q0, pos, mat, iters: int = 30, tol: float = 1e-4) -> tuple[np.ndarray, float]:
        """Returns (q, position error in m)."""
        q = np.array(q0, dtype=float)
        lam2 = self.damping**2
        err_p = np.inf
        for _ in range(iters):
            self.data.qpos[self.qadr] = q
            mujoco.mj_kinematics(self.model, self.data)
            mujoco.mj_comPos(self.model, self.data)
            p = self.data.site_xpos[self.site]
            r = self.data.site_xmat[self.site].reshape(3, 3)
            e = np.concatenate([pos - p, 0.5 * orientation_error(mat, r)])
            err_p = float(np.linalg.norm(e[:3]))
            if err_p < tol and np.linalg.norm(e[3:]) < 5 * tol:
                break
            mujoco.mj_jacSite(self.model, self.data, self._jp, self._jr, self.site)
            jac = np.vstack([self._jp[:, self.dadr], self._jr[:, self.dadr]])
            dq = jac.T @ np.linalg.solve(jac @ jac.T + lam2 * np.eye(6), e)
            n = np.linalg.norm(dq)
            if n > 0.3:
                dq *= 0.3 / n
            q = np.clip(q + dq, self.lo, self.hi)
        return q, err_p
