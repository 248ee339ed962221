"""Contacts whose forces are unknowns of the problem: a foot flat on the ground (6-D, the contact
wrench cone of a rectangle) and a point in a friction pyramid (3-D). Each holds
``J_c q̈ = −J̇_c q̇`` in its own axes, contributes its reaction ``J_cᵀ λ`` to the dynamics, and
keeps ``λ`` in its cone; the problem eliminates ``λ`` (:func:`gaussqp.qp.build`), so
the wrench is an affine function of the motor commands. A contact can be made and broken at run
time with its force ramped (:class:`~gaussqp.stack.ContactSet`).
"""

from .base import Contact
from .point import PointContact
from .sole import SoleContact, wrench_cone

__all__ = ["Contact", "PointContact", "SoleContact", "wrench_cone"]
