"""The rockit-style front end: :class:`OCP` (``verbs.py``), its class-protocol view and free final time
(``adapter.py``), the checks of what a user hands it (``checks.py``)."""

from pyomo_robocop.ocp.verbs import OCP

__all__ = ["OCP"]
