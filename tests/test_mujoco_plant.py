"""The MuJoCo plant: the MJCF cart-pole is the class's cart-pole, and a plan's open loop follows the plan as
far as the plan's discretisation is accurate (issue 19)."""

from __future__ import annotations

import numpy as np
import pytest

import pyomo_robocop as prc

mujoco = pytest.importorskip("mujoco")

from pyomo_robocop.control.plant import MujocoPlant, PlantError  # noqa: E402
from pyomo_robocop.testing.mujoco_models import cartpole_maps, cartpole_mjcf  # noqa: E402
from pyomo_robocop.testing.smooth import CartPole  # noqa: E402


def class_acceleration(problem: CartPole, x: np.ndarray, f: float) -> np.ndarray:
    """(p̈, θ̈) from the class's own residuals with ẋ = 0: c = −rhs."""
    c = np.zeros((4, 1), dtype=object)
    problem.constraint(c, 0.0, x, np.zeros(4), [], [f], [])
    return -np.array(c[2:, 0], dtype=float)


def test_mjcf_cartpole_has_the_class_dynamics():
    problem = CartPole()
    plant = MujocoPlant(cartpole_mjcf(problem), *cartpole_maps())
    rng = np.random.default_rng(0)
    for _ in range(20):
        x = rng.uniform([-1, -np.pi, -2, -3], [1, np.pi, 2, 3])
        f = rng.uniform(-20, 20)
        plant.reset(x)
        plant.data.ctrl[:] = f
        mujoco.mj_forward(plant.model, plant.data)
        # the point mass is a 1 cm sphere: its own inertia (4e-5 kg m²) is the only difference
        assert plant.data.qacc == pytest.approx(class_acceleration(problem, x, f), rel=2e-3, abs=2e-3)
    assert plant.reset([0.1, 0.2, 0.3, 0.4]) == pytest.approx([0.1, 0.2, 0.3, 0.4])


def boundary_states(res, times) -> np.ndarray:
    st = res.states[~res.states.index.duplicated()]
    at = np.isclose(st.index.to_numpy()[:, None], times[None, :], rtol=0, atol=1e-12).any(axis=1)
    return st.loc[at, ["x0", "x1", "x2", "x3"]].to_numpy()


def open_loop_error(T: int, horizon: float = 3.3, until: float = 1.0) -> float:
    """Max |MuJoCo − plan| over [0, until] for the swing-up planned with the midpoint rule (Legendre K = 1:
    one control per element, so the zero-order hold is the plan's own control)."""
    dt = horizon / T
    problem = CartPole(T=T, dt=dt)
    res = prc.solve(prc.transcribe(problem, scheme="legendre", ncp=1), {"tol": 1e-9})
    assert res.status == "optimal"
    u = res.controls.groupby("element")["u0"].first().to_numpy()
    plant = MujocoPlant(cartpole_mjcf(problem, timestep=dt / 33), *cartpole_maps())
    sim = plant.simulate(problem.x_init, u, dt)
    plan = boundary_states(res, problem.times)
    k = int(round(until / dt))
    return float(np.abs(sim[: k + 1] - plan[: k + 1]).max())


def test_open_loop_follows_the_plan_to_the_plans_accuracy(ipopt):
    # measured: 8.6e-3 (100 elements), 2.8e-3 (200): about the midpoint rule's second order; beyond ~2 s the
    # open loop of an upright pendulum diverges from any plan (unstable equilibrium), hence feedback (MPC)
    coarse, fine = open_loop_error(100), open_loop_error(200)
    assert coarse < 2e-2
    assert coarse / fine > 2.5


def test_bad_input_is_refused():
    plant = MujocoPlant(cartpole_mjcf(CartPole()), *cartpole_maps())
    plant.reset(np.zeros(4))
    with pytest.raises(PlantError, match="must be 1 finite"):
        plant.step([1.0, 2.0], 0.01)
    with pytest.raises(PlantError, match="whole number"):
        plant.step([1.0], 0.0105)
    with pytest.raises(PlantError, match="must have 2 entries"):
        plant.push([1.0])
    with pytest.raises(PlantError, match="could not load"):
        bad = "<mujoco><worldbody><body><joint type='nonsense'/></body></worldbody></mujoco>"
        MujocoPlant(bad, *cartpole_maps())
