"""Contacts whose forces are unknowns of the problem: a foot flat on the ground (6-D, the contact
wrench cone of a rectangle), a point in a friction pyramid (3-D), and an arm's frame on a rigid
surface for hybrid force/position control (sliding or sticking). Each holds
``J_c q̈ = −J̇_c q̇`` in its own axes, contributes its reaction ``J_cᵀ λ`` to the dynamics, and
keeps ``λ`` in its cone; the problem eliminates ``λ`` (:func:`gaussqp.qp.build`), so
the wrench is an affine function of the motor commands. A contact can be made and broken at run
time with its force ramped (:class:`~gaussqp.stack.ContactSet`).
"""

from .base import Contact
from .point import PointContact
from .sole import SoleContact, wrench_cone
from .surface import SurfaceContact

__all__ = ["Contact", "PointContact", "SoleContact", "SurfaceContact", "wrench_cone"]
