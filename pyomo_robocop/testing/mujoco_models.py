"""MJCF models of the examples' systems, built from the problem classes' own parameters.

``cartpole_mjcf(problem)`` is :class:`~pyomo_robocop.testing.smooth.CartPole`: a cart of mass ``m_c`` on a
frictionless slide along x, a massless rod of length ``l`` with a point mass ``m_p`` at its end (a sphere of
radius 1 cm: its own inertia, 4e-5 kg·m², is 1e-4 of m_p·l²), gravity ``g``, no damping, no contacts, a motor
on the slide (the force ``f`` in N).  The hinge turns about −y so that θ > 0 moves the mass towards +x, as
in the class's equations; θ = 0 hangs down.  RK4 at 1 ms.
"""

from __future__ import annotations

import numpy as np


def cartpole_mjcf(problem, timestep: float = 0.001, force_limit: float = 20.0) -> str:
    m_c, m_p, l, g = problem.m_c, problem.m_p, problem.l, problem.g
    return f"""
<mujoco model="cartpole">
  <option timestep="{timestep}" gravity="0 0 {-g}" integrator="RK4"/>
  <default><geom contype="0" conaffinity="0"/></default>
  <worldbody>
    <body name="cart">
      <joint name="slide" type="slide" axis="1 0 0" damping="0"/>
      <geom name="cart" type="box" size="0.1 0.05 0.05" mass="{m_c}"/>
      <body name="pole">
        <joint name="hinge" type="hinge" axis="0 -1 0" damping="0"/>
        <geom name="rod" type="capsule" fromto="0 0 0 0 0 {-l}" size="0.005" mass="0"/>
        <geom name="mass" type="sphere" pos="0 0 {-l}" size="0.01" mass="{m_p}"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="force" joint="slide" gear="1" ctrllimited="true" ctrlrange="{-force_limit} {force_limit}"/>
  </actuator>
</mujoco>
"""


def cartpole_maps():
    """(to_mujoco, from_mujoco) for the cart-pole: x = (p, θ, ṗ, θ̇) ↔ qpos = (p, θ), qvel = (ṗ, θ̇)."""

    def to_mujoco(x):
        return np.array([x[0], x[1]]), np.array([x[2], x[3]])

    def from_mujoco(qpos, qvel):
        return np.array([qpos[0], qpos[1], qvel[0], qvel[1]])

    return to_mujoco, from_mujoco


# -- the pusher–slider ---------------------------------------------------------------------------------------
SLIDER_MASS = 0.5  # kg
TABLE_FRICTION = 0.35  # slider feet – table
FEET = 5  # a FEET × FEET grid of contact points under the slider
SLIDER_HALF_HEIGHT = 0.01  # m
FOOT_RADIUS = 0.002  # m
PUSHER_RADIUS = 0.01  # m
PUSHER_MASS = 0.05  # kg
PUSHER_KP = 1000.0  # N/m, the pusher's position servo on its integrated velocity command
PUSHER_KV = 10.0  # N·s/m, its damping (≈ 2√(kp m): no overshoot)
# the pusher is free to follow the slider's µm-sized vertical motion on its soft feet (weightless, a weak
# spring): held at a fixed height, the contact's friction would spend its whole cone on that vertical slip
# and leave none along the face (measured: f_z = μ f_n, the contact sliding at any tangential force)
PUSHER_Z_STIFFNESS = 10.0  # N/m


def _feet(hl: float) -> list[tuple[float, float]]:
    """Cell centres of a FEET × FEET grid over the square: equal load on each, i.e. uniform pressure."""
    c = [(i + 0.5) / FEET * 2 * hl - hl for i in range(FEET)]
    return [(x, y) for x in c for y in c]


def pusher_slider_mjcf(problem, timestep: float = 0.001, table_friction: float = TABLE_FRICTION) -> str:
    """MJCF of :class:`~pyomo_robocop.testing.contacts.PlanarPusherSlipping`'s system (module docstring of
    :mod:`~pyomo_robocop.testing.pushing_plant`): slider joints (x, y, z, θ), pusher joints (x, y) in the world
    frame (and a free, weightless z), driven by two ``intvelocity`` actuators (ctrl: the pusher's velocity in
    m/s)."""
    hl, hz, rf, r = problem.hl, SLIDER_HALF_HEIGHT, FOOT_RADIUS, PUSHER_RADIUS
    z = hz + rf  # the slider's centre height at rest; the pusher's centre moves in this plane
    feet = "\n".join(
        f'      <geom name="foot{i}" type="sphere" size="{rf}" pos="{x:.6f} {y:.6f} {-hz}" mass="0"/>'
        for i, (x, y) in enumerate(_feet(hl))
    )
    pairs = "\n".join(
        f'    <pair geom1="table" geom2="foot{i}" condim="3" friction="{table_friction} {table_friction}"/>'
        for i in range(FEET * FEET)
    )
    mu = problem.mu
    return f"""
<mujoco model="pusher_slider">
  <option timestep="{timestep}" integrator="implicitfast" cone="elliptic" impratio="10"/>
  <default><geom contype="0" conaffinity="0"/></default>
  <worldbody>
    <geom name="table" type="plane" size="2 2 0.1"/>
    <body name="slider" pos="0 0 {z}">
      <joint name="slider_x" type="slide" axis="1 0 0"/>
      <joint name="slider_y" type="slide" axis="0 1 0"/>
      <joint name="slider_z" type="slide" axis="0 0 1"/>
      <joint name="slider_theta" type="hinge" axis="0 0 1"/>
      <geom name="slider" type="box" size="{hl} {hl} {hz}" mass="{SLIDER_MASS}"/>
{feet}
    </body>
    <body name="pusher" pos="0 0 {z}" gravcomp="1">
      <joint name="pusher_x" type="slide" axis="1 0 0"/>
      <joint name="pusher_y" type="slide" axis="0 1 0"/>
      <joint name="pusher_z" type="slide" axis="0 0 1" stiffness="{PUSHER_Z_STIFFNESS}" damping="0.5"/>
      <geom name="pusher" type="sphere" size="{r}" mass="{PUSHER_MASS}"/>
    </body>
  </worldbody>
  <contact>
{pairs}
    <pair geom1="pusher" geom2="slider" condim="3" friction="{mu} {mu}"/>
  </contact>
  <actuator>
    <intvelocity name="vx" joint="pusher_x" kp="{PUSHER_KP}" kv="{PUSHER_KV}" actrange="-10 10"/>
    <intvelocity name="vy" joint="pusher_y" kp="{PUSHER_KP}" kv="{PUSHER_KV}" actrange="-10 10"/>
  </actuator>
</mujoco>
"""


def pusher_slider_maps(problem):
    """(to_mujoco, from_mujoco) for the pusher–slider: x = (x, y, θ, x3) ↔ qpos = (x, y, z, θ, p_x, p_y, p_z),
    the pusher's centre at (−hl − r, hl·x3) in the slider frame; qvel = 0 (a quasi-static state)."""
    hl, r, z0 = problem.hl, PUSHER_RADIUS, 0.0

    def to_mujoco(x):
        c, s = np.cos(x[2]), np.sin(x[2])
        local = np.array([-hl - r, hl * x[3]])
        pusher = np.array([x[0], x[1]]) + np.array([[c, -s], [s, c]]) @ local
        return np.array([x[0], x[1], z0, x[2], *pusher, z0]), np.zeros(7)

    def from_mujoco(qpos, qvel):
        c, s = np.cos(qpos[3]), np.sin(qpos[3])
        local = np.array([[c, s], [-s, c]]) @ (qpos[4:6] - qpos[0:2])
        return np.array([qpos[0], qpos[1], qpos[3], local[1] / hl])

    return to_mujoco, from_mujoco
