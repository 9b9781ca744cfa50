"""The pusher–slider in MuJoCo as the plant of :class:`~pyomo_robocop.testing.contacts.PlanarPusherSlipping`.

**The model** (:func:`~pyomo_robocop.testing.mujoco_models.pusher_slider_mjcf`).  The square slider (half side
``hl`` = 0.045 m, as the class) is a 0.5 kg box standing on a 5 × 5 grid of small spheres (its feet), so the
table's friction (μ_s = 0.35, elliptic cones) acts at 25 equally loaded points — a discrete uniform pressure,
whose mean distance from the centre (0.0337 m) is the class's c_m (0.0344 m) to 2 %.  The slider moves on
slide joints x, y, z and a hinge about z: it cannot tip, and the z joint lets gravity load the feet.  The
pusher is a sphere of radius 1 cm on two world slide joints at the slider's mid-height (and a weightless z
joint on a weak spring: held at a fixed height, the contact's elliptic cone went entirely to the µm vertical
slip of the slider on its soft feet — measured f_z = μ f_n — and the pusher slid along the face at any
tangential force); pusher–slider friction μ = 0.3 (the class's), set on an explicit contact pair (MuJoCo
would otherwise take the larger of two geoms' coefficients).

**Quasi-static.**  Table friction decelerates the slider at μ_s g ≈ 3.4 m/s²: from the class's largest speed
(L·f_n,max ≈ 0.083 m/s) it stops within 25 ms and 1 mm, so its motion follows the pusher's with inertia
negligible, as the limit-surface model assumes.

**How a plan drives it: by the pusher's velocity, not its force.**  Against Coulomb friction a force below
μ_s m g moves nothing and one above it accelerates without bound, so the class's forces (which map to a
*velocity* through its limit surface, v = L Jᵀ f) cannot be applied as forces.  Quasi-static pushing is
kinematic: the pusher's motion, the contact's friction and the slider's support decide the slider's motion.
So the command is the pusher velocity the plan implies — its displacement over the element, computed from the
plan's slider pose and contact point (:func:`pusher_command`); MuJoCo's contact then decides whether the pusher
sticks or slips and how the slider turns.  The actuators are ``intvelocity`` (the command integrated into a
position reference, servo kp = 1000 N/m): the pusher lags its reference by force/kp (≤ ~2 mm) but moves at the
commanded velocity.

**Where MuJoCo and the class differ.**  The class's ellipsoidal limit surface with c = c_m turns the slider
much more readily than MuJoCo's 25 Coulomb feet do: the same pusher velocity (the class's twist for f = (0.5,
0) at x3 = −0.3, ω = 0.95 rad/s) turns MuJoCo's slider at 0.31 rad/s, the contact sliding at 0.5/s in x3
instead of sticking.  So the plan's "stick" is often MuJoCo's "slip down" (the pusher slides towards the face's
lower corner while the plan turns the slider); the closed loop corrects through the measured x3 and θ.

**State map.**  x3 is the pusher centre's coordinate along the face in the slider frame over hl; the class's
look-ahead term (p_y = hl (x3 + 0.1 (y2 − y3))) is not measured, so it is dropped (≤ 2.3 mm while slipping).
"""

from __future__ import annotations

import numpy as np

from pyomo_robocop.control.plant import MujocoPlant
from pyomo_robocop.results import Result
from pyomo_robocop.testing.mujoco_models import PUSHER_RADIUS, pusher_slider_maps, pusher_slider_mjcf

SETTLE = 0.05  # s of simulation after a reset: the feet sink into their soft contacts


class PusherSliderPlant(MujocoPlant):
    """MuJoCo's pusher–slider; ``step(v, duration)`` with ``v`` the pusher's world velocity (m/s).  After each
    step ``slip`` holds the step's mean sliding velocity of the pusher along the face, over ``hl`` (the units
    of the class's y2 − y3), ``in_contact`` whether they touched and ``contact_fraction`` for how much of it."""

    def __init__(self, problem, **mjcf):
        super().__init__(pusher_slider_mjcf(problem, **mjcf), *pusher_slider_maps(problem))
        self.problem = problem
        self.slip, self.in_contact, self.contact_fraction = 0.0, False, 0.0
        self._slider = self.model.body("slider").id
        self._pair = (self.model.geom("pusher").id, self.model.geom("slider").id)

    def reset(self, x) -> np.ndarray:
        super().reset(x)
        self.data.act[:] = self.data.qpos[4:6]  # the servo's reference starts where the pusher is
        self.data.ctrl[:] = 0.0
        for _ in range(int(round(SETTLE / self.timestep))):
            self._mj.mj_step(self.model, self.data)
        self.data.time = 0.0
        return self.state()

    def step(self, u, duration: float) -> np.ndarray:
        before = self.state()
        steps, touching = int(round(duration / self.timestep)), 0
        super().step(u, self.timestep)  # checks u, holds it
        touching += self.contact_slip()[1]
        for _ in range(steps - 1):
            self._mj.mj_step(self.model, self.data)
            touching += self.contact_slip()[1]
        after = self.state()
        # sliding displacement along the face over the step: the contact point's move in the slider frame,
        # less the part due to the sphere's own turning relative to the face (r Δθ); from positions, so a
        # contact that chatters within the step does not bias it
        moved = self.problem.hl * (after[3] - before[3]) - PUSHER_RADIUS * (after[2] - before[2])
        self.slip = moved / (self.problem.hl * duration)
        self.in_contact = touching > 0
        self.contact_fraction = touching / steps
        return after

    def contact_slip(self) -> tuple[float, bool]:
        """(tangential velocity of the pusher relative to the slider at their contact, over hl; touching)."""
        d, hl = self.data, self.problem.hl
        touching = any({int(c.geom1), int(c.geom2)} == set(self._pair) for c in d.contact[: d.ncon])
        theta = d.qpos[3]
        c, s = np.cos(theta), np.sin(theta)
        rel = d.qpos[4:6] - d.qpos[0:2]  # pusher centre from the slider centre, world
        contact_point = rel + PUSHER_RADIUS * np.array([c, s])  # on the face (x = −hl in the slider frame)
        v_slider = d.qvel[0:2] + d.qvel[3] * np.array([-contact_point[1], contact_point[0]])
        v_rel = d.qvel[4:6] - v_slider
        return float(np.array([-s, c]) @ v_rel) / hl, touching


def pusher_position(problem, x, y2_minus_y3: float = 0.0) -> np.ndarray:
    """World position of the pusher's centre at the class state ``x`` = (x, y, θ, x3)."""
    del y2_minus_y3  # the look-ahead is not part of the measured contact point (module docstring)
    c, s = np.cos(x[2]), np.sin(x[2])
    local = np.array([-problem.hl - PUSHER_RADIUS, problem.hl * x[3]])
    return np.array([x[0], x[1]]) + np.array([[c, -s], [s, c]]) @ local


def pusher_command(problem):
    """``command(plan, offset, h) -> v``: the pusher velocity (m/s, world) that moves it over the plan's
    element from ``offset`` to ``offset + h`` as the plan's slider pose and contact point move."""

    def command(plan: Result, offset: float, h: float) -> np.ndarray:
        states = plan.states[~plan.states.index.duplicated(keep="last")].sort_index()
        times = states.index.to_numpy(dtype=float)
        names = plan.names["x"]

        def at(t):
            return np.array([np.interp(t, times, states[n].to_numpy(dtype=float)) for n in names])

        return (pusher_position(problem, at(offset + h)) - pusher_position(problem, at(offset))) / h

    return command


# -- contact modes: the plan's and MuJoCo's ------------------------------------------------------------------
MODES = ("stick", "slip up", "slip down", "no force")
SLIP_THRESHOLD = 0.02  # 1/s of x3 (0.9 mm/s at the contact): below it MuJoCo's contact sticks
NO_FORCE = 1e-3  # f_n below it: both cone slacks sit at 0 and the pairs say nothing about the mode


def plan_mode(plan: Result, offset: float, h: float) -> str:
    """The plan's contact mode on its element containing ``offset``: which side of each pair (y1 ⊥ y2,
    y0 ⊥ y3) sits at its bound (the smaller one) — y2 and y3 both: stick; y1 (f_t = μ f_n): slip up (ẋ3 > 0);
    y0 (f_t = −μ f_n): slip down; "no force" when f_n < :data:`NO_FORCE` (the pusher only slides along)."""
    first = [
        frame.groupby("element", sort=True).head(1).set_index("element")
        for frame in (plan.algebraic, plan.controls)
    ]
    element = min(max(int(np.floor(offset / h + 1e-9)), 0), int(first[0].index.max()))
    y0, y1, y2, y3 = first[0].loc[element, ["y0", "y1", "y2", "y3"]].to_numpy(dtype=float)
    if first[1].loc[element, "f_n"] < NO_FORCE:
        return "no force"
    if y1 < y2:
        return "slip up"
    if y0 < y3:
        return "slip down"
    return "stick"


def simulated_mode(slip: float, threshold: float = SLIP_THRESHOLD, touching: bool = True) -> str:
    """MuJoCo's contact mode from the mean relative tangential velocity over hl (``PusherSliderPlant.slip``)."""
    if not touching:
        return "no force"
    if abs(slip) < threshold:
        return "stick"
    return "slip up" if slip > 0 else "slip down"


class ModeLog:
    """A ``command`` for :func:`~pyomo_robocop.control.run_mpc` that also logs, per sample, the plan's mode
    and (after the plant's step) MuJoCo's: ``frame()`` gives time, plan, simulated, slip, in_contact."""

    def __init__(self, problem, plant: PusherSliderPlant):
        self.plant, self._command, self.rows, self._pending = plant, pusher_command(problem), [], None

    def __call__(self, plan: Result, offset: float, h: float) -> np.ndarray:
        self.flush()
        self._pending = (self.plant.time, plan_mode(plan, offset, h))
        return self._command(plan, offset, h)

    def flush(self) -> None:
        """Complete the last sample's row with the plant's contact after its step."""
        if self._pending is not None:
            p = self.plant
            self.rows.append((*self._pending, simulated_mode(p.slip, touching=p.in_contact), p.slip, p.in_contact))
            self._pending = None

    def frame(self):
        import pandas as pd

        self.flush()
        return pd.DataFrame(self.rows, columns=["time", "plan", "simulated", "slip", "in_contact"])


def run_pushing_mpc(
    goal=(0.3, 0.1, 0.0), duration: float = 8.0, handling: str = "in_run", T: int = 25, on_step=None, **options
):
    """The closed loop: :class:`~pyomo_robocop.testing.mpc_problems.PusherSliderHorizon` re-solved by a
    :class:`~pyomo_robocop.solve.resolver.Resolver` with the pairs handled as ``PAIR_HANDLING[handling]``,
    against :class:`PusherSliderPlant` from the origin; every 0.1 s.  ``options``: Ipopt options over the
    handling's.
    Returns (MpcResult, the :class:`ModeLog` frame)."""
    import pyomo_robocop as prc
    from pyomo_robocop.control import run_mpc
    from pyomo_robocop.solve.resolver import Resolver
    from pyomo_robocop.testing.mpc_problems import PAIR_HANDLING, PusherSliderHorizon

    problem = PusherSliderHorizon(goal, T=T)
    mpcc = dict(PAIR_HANDLING[handling])
    ipopt = {**mpcc.pop("options", {}), **options}
    resolver = Resolver(prc.transcribe(problem, scheme="radau", ncp=1), ipopt, **mpcc)
    plant = PusherSliderPlant(problem)
    log = ModeLog(problem, plant)
    out = run_mpc(resolver, plant, np.zeros(4), duration, on_step=on_step, command=log)
    return out, log.frame()


def pose_error(trajectory, goal) -> np.ndarray:
    """Per row of a closed-loop trajectory: (position error in m, |θ − θ_goal| in rad)."""
    dp = np.hypot(trajectory["x"] - goal[0], trajectory["y"] - goal[1]).to_numpy()
    return np.column_stack([dp, np.abs(trajectory["theta"].to_numpy() - goal[2])])


def mode_agreement(modes) -> float:
    """The fraction of samples in which the plan pushed (f_n ≥ NO_FORCE) whose planned mode MuJoCo showed."""
    pushed = modes[modes["plan"] != "no force"]
    return float((pushed["plan"] == pushed["simulated"]).mean()) if len(pushed) else float("nan")
