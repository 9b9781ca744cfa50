"""Two of nosnoc's nonsmooth examples stated with :meth:`OCP.switched` (Stewart's form), and an event-detecting
re-simulation of a solution's controls (scipy's ``solve_ivp``) to measure how well a discretisation resolves
the switches.

motor_friction_ocp     a linear motor with guide friction F_R = 2.1 N switching on the slide's velocity v1
                       (nosnoc's ``motor_with_friction_ocp``): x = (x1, v1, x2, v2, I), |u| ≤ 5 V, min ∫u²,
                       x(0) = 0, x(t_f) = (0.01, 0, 0.01, 0, 0), t_f = 0.08 s
cartpole_friction_ocp  a cart-pole with Coulomb friction F = 2 N on the cart (nosnoc's
                       ``cart_pole_with_friction``): from (1, 0, 0, 0) to upright, |u| ≤ 30 N, |p| ≤ 5 m,
                       quadratic running and terminal costs, t_f = 5 s
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from pyomo_robocop.ocp import OCP

# motor: slide mass, load mass, spring, coil resistance and inductance, force and back-EMF constants, friction
MOTOR = {"m1": 1.03, "m2": 0.56, "k": 2.4e3, "R": 2.0, "L": 2e-3, "K_F": 12.0, "K_S": 12.0, "F_R": 2.1}
MOTOR_TARGET = (0.01, 0.0, 0.01, 0.0, 0.0)
MOTOR_STATES = ("x1", "v1", "x2", "v2", "I")
# cart-pole: cart and pole masses, pole length, gravity, friction force; weights of nosnoc's example
CARTPOLE = {"m1": 1.0, "m2": 0.1, "l": 1.0, "g": 9.81, "F": 2.0}
CARTPOLE_STATES = ("p", "theta", "v", "omega")
CARTPOLE_REF = (0.0, np.pi, 0.0, 0.0)
CARTPOLE_Q = (10.0, 100.0, 1.0, 1.0)
CARTPOLE_Q_TERMINAL = (500.0, 100.0, 10.0, 10.0)
# start points: "default" (states 0, OCP.switched's default start: "balanced", θ = ½, λ = 2, μ = −2); "zero"
# (θ = λ = μ = 0, states 0: the defaults before session 12); "nosnoc" (nosnoc's own: every state at x(0),
# θ = λ = ½, μ = 1); "uniform" (θ = λ = ½, μ = 1, states 0) — the name maps to OCP.switched's start
GUESSES = {"default": None, "zero": "zero", "nosnoc": "uniform", "uniform": "uniform"}


def motor_rhs(x: Any, u: Any, sign: float) -> list:
    """ẋ of the motor in the mode where the friction force is ``-sign·F_R`` on the slide (sign = +1: v1 > 0)."""
    c = MOTOR
    x1, v1, x2, v2, current = x
    return [
        v1,
        (-c["k"] * x1 + c["k"] * x2 + c["K_F"] * current - sign * c["F_R"]) / c["m1"],
        v2,
        (c["k"] * x1 - c["k"] * x2) / c["m2"],
        (-c["K_S"] * v1 - c["R"] * current + u) / c["L"],
    ]


def motor_friction_ocp(
    stages: int = 30, elements_per_stage: int = 2, tf: float = 0.08, guess: str = "default"
) -> OCP:
    """The motor with friction on ``stages × elements_per_stage`` elements over [0, tf], u constant per stage;
    ``guess`` the start point (:data:`GUESSES`)."""
    ocp = OCP(T=stages * elements_per_stage, tf=tf)
    for name, end in zip(MOTOR_STATES, MOTOR_TARGET):
        ocp.state(name, start=0.0, end=end)
    ocp.control("u", lb=-5.0, ub=5.0, hold=elements_per_stage)

    def rhs(i: int, sign: float):
        return lambda v: motor_rhs([getattr(v, s) for s in MOTOR_STATES], v.u, sign)[i]

    for i in (0, 2, 3):  # the smooth rows
        ocp.set_der(MOTOR_STATES[i], rhs(i, 0.0))
    ocp.switched(
        "friction",
        switching=lambda v: [v.v1],
        signs=[[1], [-1]],
        start=GUESSES[guess],
        dynamics={MOTOR_STATES[i]: [rhs(i, 1.0), rhs(i, -1.0)] for i in (1, 4)},
    )
    ocp.add_objective(running=lambda v: v.u**2)
    return ocp


def cartpole_rhs(x: Any, u: Any, sign: float, cos: Any = np.cos, sin: Any = np.sin) -> list:
    """ẋ of the cart-pole with the friction force ``-sign·F`` on the cart (sign = +1: v > 0); M⁻¹ written out."""
    c = CARTPOLE
    _, theta, v, omega = x
    m1, m2, ell = c["m1"], c["m2"], c["l"]
    a, b, d = m1 + m2, m2 * ell * cos(theta), m2 * ell**2
    f1 = u + m2 * ell * omega**2 * sin(theta) - sign * c["F"]  # generalised forces: −C q̇ + control + friction
    f2 = -m2 * c["g"] * ell * sin(theta)
    det = a * d - b * b
    return [v, omega, (d * f1 - b * f2) / det, (a * f2 - b * f1) / det]


def cartpole_friction_ocp(
    stages: int = 20, elements_per_stage: int = 2, tf: float = 5.0, guess: str = "default"
) -> OCP:
    """The cart-pole with friction on ``stages × elements_per_stage`` elements, u constant per stage; ``guess``
    the start point (:data:`GUESSES`)."""
    ocp = OCP(T=stages * elements_per_stage, tf=tf)
    for name, x0 in zip(CARTPOLE_STATES, (1.0, 0.0, 0.0, 0.0)):
        bound = 5.0 if name == "p" else np.inf
        ocp.state(name, lb=-bound, ub=bound, start=x0, init=x0 if guess == "nosnoc" else 0.0)
    ocp.control("u", lb=-30.0, ub=30.0, hold=elements_per_stage)

    def rhs(i: int, sign: float):
        return lambda v: cartpole_rhs([getattr(v, s) for s in CARTPOLE_STATES], v.u, sign)[i]

    ocp.set_der("p", rhs(0, 0.0))
    ocp.set_der("theta", rhs(1, 0.0))
    ocp.switched(
        "friction",
        switching=lambda v: [v.v],
        signs=[[1], [-1]],
        start=GUESSES[guess],
        dynamics={s: [rhs(i, 1.0), rhs(i, -1.0)] for i, s in ((2, "v"), (3, "omega"))},
    )

    def deviation(v: Any, weights: tuple) -> Any:
        return sum(w * (getattr(v, s) - r) ** 2 for w, s, r in zip(weights, CARTPOLE_STATES, CARTPOLE_REF))

    ocp.add_objective(
        running=lambda v: deviation(v, CARTPOLE_Q) + v.u**2,
        terminal=lambda v: deviation(v, CARTPOLE_Q_TERMINAL),
    )
    return ocp


# -- re-simulation with an event-detecting integrator ---------------------------------------------------------
@dataclass
class Resimulation:
    """The Filippov system integrated under a solution's piecewise-constant controls.

    ``times`` the requested times, ``states`` (len(times), n_x) there; ``switches`` the times the mode changed
    (``modes[k]`` the mode from ``switches[k]`` on: +1, −1, or 0 sliding on c = 0)."""

    times: np.ndarray
    states: np.ndarray
    switches: list[float]
    modes: list[int]


def _mode_at_surface(a: float, b: float) -> int:
    """The mode entered on c = 0 where ċ = a in mode +1 and b in mode −1 (b ≥ a): leave upwards, downwards, or
    slide (Filippov's convex combination holds ċ = 0)."""
    if a > 0:
        return 1
    if b < 0:
        return -1
    return 0


def resimulate(
    rhs: Any,
    x0: Any,
    stage_times: Any,
    u: Any,
    index: int,
    times: Any,
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> Resimulation:
    """Integrate ẋ = rhs(x, u_s, sign) on each stage [stage_times[s], stage_times[s+1]) with control ``u[s]``
    (scipy's ``solve_ivp``, Radau, events on the switching function c = x[index] and, sliding, on the ends of
    the sliding region); ``rhs(x, u, ±1)`` the two modes' right-hand sides.  Returns a :class:`Resimulation`
    sampled at ``times``."""
    from scipy.integrate import solve_ivp

    times = np.asarray(times, dtype=float)
    x = np.asarray(x0, dtype=float)
    t = float(stage_times[0])
    rates = lambda x, u_s: (np.asarray(rhs(x, u_s, 1.0)), np.asarray(rhs(x, u_s, -1.0)))  # noqa: E731
    a, b = (r[index] for r in rates(x, u[0]))
    mode = int(np.sign(x[index])) or _mode_at_surface(a, b)
    switches, modes, pieces = [], [mode], []
    for s, u_s in enumerate(u):
        end = float(stage_times[s + 1])
        if mode == 0 and _mode_at_surface(*(r[index] for r in rates(x, u_s))) != 0:  # the new control breaks loose
            mode = _mode_at_surface(*(r[index] for r in rates(x, u_s)))
            switches.append(t)
            modes.append(mode)
        while t < end - 1e-14:
            f, events = _mode_system(rates, u_s, index, mode)
            sol = solve_ivp(f, (t, end), x, method="Radau", rtol=rtol, atol=atol, events=events, dense_output=True)
            pieces.append((t, sol.t[-1], sol.sol))
            t, x = float(sol.t[-1]), sol.y[:, -1].copy()
            if sol.status == 1:  # an event: decide the next mode on the surface
                a, b = (r[index] for r in rates(x, u_s))
                if mode == 0:
                    new = 1 if sol.t_events[0].size else -1
                else:
                    x[index] = 0.0
                    new = _mode_at_surface(a, b)
                    new = 0 if new == mode else new
                switches.append(t)
                modes.append(new)
                mode = new
    states = np.array([_sample(pieces, tk) for tk in times])
    return Resimulation(times, states, switches, modes)


def _mode_system(rates: Any, u_s: float, index: int, mode: int) -> tuple[Any, list]:
    """(f, events) of one mode: ±1 the mode's field and the crossing of c = 0; 0 the sliding field and the
    two ends of the sliding region (ċ in mode +1 rising through 0, in mode −1 falling through 0)."""

    def sliding(t, x):
        fp, fm = rates(x, u_s)
        theta = fm[index] / (fm[index] - fp[index])
        return theta * fp + (1.0 - theta) * fm

    def field(t, x):
        return rates(x, u_s)[0 if mode > 0 else 1]

    def crossing(t, x):
        return x[index]

    def leave_up(t, x):
        return rates(x, u_s)[0][index]

    def leave_down(t, x):
        return rates(x, u_s)[1][index]

    if mode == 0:
        events = [leave_up, leave_down]
        leave_up.direction, leave_down.direction = 1.0, -1.0
        for e in events:
            e.terminal = True
        return sliding, events
    crossing.terminal, crossing.direction = True, -float(mode)
    return field, [crossing]


def _sample(pieces: list, t: float) -> np.ndarray:
    for start, end, dense in pieces:
        if start - 1e-12 <= t <= end + 1e-12:
            return dense(min(max(t, start), end))
    raise ValueError(f"t = {t} lies outside the simulated interval")


def stage_controls(res: Any, name: str, elements_per_stage: int) -> np.ndarray:
    """One value per control stage of a held control (its value at the stage's first collocation point)."""
    values = res.controls[name].to_numpy()
    per_element = len(values) // int(res.controls["element"].max() + 1)
    return values[:: per_element * elements_per_stage]


def mode_switches(res: Any, theta: str, boundaries: Any) -> list[float]:
    """:func:`solution_switches` of a result: ``theta`` the mode weight's column, averaged per element."""
    return solution_switches(res.algebraic.groupby("element")[theta].mean().to_numpy(), boundaries)


def solution_switches(theta: Any, boundaries: Any, clear: float = 0.1) -> list[float]:
    """Times where a solution's velocity changes sign: the boundary (``boundaries``: t_0 … t_T) between
    elements whose mode weight θ₊ (one value per element) is clearly 1 and clearly 0 (within ``clear``);
    elements in between (sliding, or at rest at the end) are not a mode."""
    modes = [(e, 1 if value > 1 - clear else -1) for e, value in enumerate(theta) if min(value, 1 - value) < clear]
    return [float(boundaries[e + 1]) for (e, a), (_, b) in zip(modes, modes[1:]) if a != b]


def sign_changes(sim: Resimulation) -> list[float]:
    """The re-simulation's switches from one moving mode to the other (sticking and breaking loose are not
    sign changes)."""
    return [t for t, a, b in zip(sim.switches, sim.modes[:-1], sim.modes[1:]) if a * b < 0]


def switch_error(found: Any, simulated: Any) -> float:
    """max |found − simulated| over switching times listed in the same order; inf when the counts differ."""
    found, simulated = np.asarray(found, dtype=float), np.asarray(simulated, dtype=float)
    return float(np.abs(found - simulated).max()) if found.shape == simulated.shape and found.size else np.inf


def boundary_states(res: Any, names: Any) -> Any:
    """The states at t_0 and at every element's end (its last point), indexed by time."""
    frame = res.states
    last = frame.groupby("element")["point"].transform("max")
    keep = (frame["point"] == last) | (np.arange(len(frame)) == 0)
    return frame.loc[keep.to_numpy(), list(names)]
