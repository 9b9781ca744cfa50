"""A MuJoCo simulation as the plant of a closed loop: step it with controls, read the state back in the
problem's coordinates.

:class:`MujocoPlant` wraps one ``mujoco.MjModel``/``MjData`` (MJCF text or file).  The problem and MuJoCo
describe the same system in different coordinates, so the plant takes two maps: ``to_mujoco(x) -> (qpos,
qvel)`` and ``from_mujoco(qpos, qvel) -> x``; controls go to ``data.ctrl`` as they are (an MJCF ``motor`` per
control, with the problem's units as gear 1).  :meth:`step` holds the control for ``duration`` seconds
(zero-order hold, ``round(duration / timestep)`` MuJoCo steps); :meth:`push` applies a disturbance — an
impulse, as a change of the generalised velocities.  ``mujoco`` is an optional dependency (``pip install
'pyomo-robocop[sim]'``).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from pyomo_robocop.errors import RobocopError


class PlantError(RobocopError, ValueError):
    """A plant that cannot be built or stepped as asked; the message says what and why."""


def _mujoco():
    try:
        import mujoco
    except ImportError:
        raise PlantError("the MuJoCo plant needs the mujoco package: pip install 'pyomo-robocop[sim]'") from None
    return mujoco


class MujocoPlant:
    """``MujocoPlant(mjcf, to_mujoco, from_mujoco)``: ``mjcf`` an MJCF string or a path to an MJCF file."""

    def __init__(
        self,
        mjcf: str | Path,
        to_mujoco: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
        from_mujoco: Callable[[np.ndarray, np.ndarray], np.ndarray],
    ):
        mujoco = _mujoco()
        try:
            if isinstance(mjcf, Path) or (isinstance(mjcf, str) and not mjcf.lstrip().startswith("<")):
                self.model = mujoco.MjModel.from_xml_path(str(mjcf))
            else:
                self.model = mujoco.MjModel.from_xml_string(mjcf)
        except Exception as err:  # MuJoCo's own parser message says where
            raise PlantError(f"MuJoCo could not load the model: {err}") from None
        self.data = mujoco.MjData(self.model)
        self._mj = mujoco
        self.to_mujoco, self.from_mujoco = to_mujoco, from_mujoco
        self.timestep = float(self.model.opt.timestep)

    @property
    def time(self) -> float:
        return float(self.data.time)

    def reset(self, x: Any) -> np.ndarray:
        """Put the simulation at state ``x`` (problem coordinates), time 0, controls 0; returns the state."""
        self._mj.mj_resetData(self.model, self.data)
        qpos, qvel = self.to_mujoco(np.asarray(x, dtype=float))
        self.data.qpos[:] = qpos
        self.data.qvel[:] = qvel
        self._mj.mj_forward(self.model, self.data)
        return self.state()

    def state(self) -> np.ndarray:
        """The current state in the problem's coordinates."""
        return np.asarray(self.from_mujoco(self.data.qpos.copy(), self.data.qvel.copy()), dtype=float)

    def step(self, u: Any, duration: float) -> np.ndarray:
        """Hold control ``u`` for ``duration`` seconds; returns the state at the end."""
        u = np.atleast_1d(np.asarray(u, dtype=float))
        if u.shape != (self.model.nu,) or not np.isfinite(u).all():
            raise PlantError(f"control {u.tolist()} must be {self.model.nu} finite numbers")
        steps = int(round(duration / self.timestep))
        if steps < 1 or abs(steps * self.timestep - duration) > 1e-9 * max(1.0, duration):
            raise PlantError(
                f"duration {duration} s is not a whole number (≥ 1) of MuJoCo steps of {self.timestep} s"
            )
        self.data.ctrl[:] = u
        for _ in range(steps):
            self._mj.mj_step(self.model, self.data)
        return self.state()

    def push(self, dqvel: Any) -> np.ndarray:
        """A disturbance: add ``dqvel`` to the generalised velocities (an impulse divided by the mass matrix,
        as the user states it per degree of freedom); returns the state after it."""
        dqvel = np.asarray(dqvel, dtype=float)
        if dqvel.shape != (self.model.nv,):
            raise PlantError(f"push: {dqvel.tolist()} must have {self.model.nv} entries (one per DoF)")
        self.data.qvel[:] += dqvel
        self._mj.mj_forward(self.model, self.data)
        return self.state()

    def simulate(self, x0: Any, controls: Any, dt: float) -> np.ndarray:
        """Open loop from ``x0`` under ``controls`` (one row per interval of ``dt`` s, zero-order hold): the
        states at the interval boundaries, shape (len(controls) + 1, n_x)."""
        states = [self.reset(x0)]
        for u in np.asarray(controls, dtype=float).reshape(len(controls), -1):
            states.append(self.step(u, dt))
        return np.array(states)
