"""gaussqp — every robot controller as "meet the task exactly with the least motor effort under a metric N".

Peters, Mistry, Udwadia, Cory, Nakanishi & Schaal, *A unifying methodology for the control of
robotic systems* (2005): ``u = u1 + L (A M⁻¹ D L)⁺ (b − A M⁻¹ (F + D u1))`` with ``L Lᵀ = N⁻¹``.

Every public name is imported on first use (``lazy_loader``, from the stub ``__init__.pyi``,
which also gives type checkers the package's interface): ``import gaussqp`` loads neither
Pinocchio nor the compiled kernels, so ``gaussqp --help`` and a script's start pay only for what
they touch.
"""

import lazy_loader as _lazy

__getattr__, __dir__, __all__ = _lazy.attach_stub(__name__, __file__)

__version__ = "0.1.0"
