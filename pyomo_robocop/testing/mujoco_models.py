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
