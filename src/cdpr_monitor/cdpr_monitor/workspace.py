"""The reusable workspace of a model: :class:`Data`, built from it (Pinocchio's ``Data(model)``).

A :class:`~cdpr_monitor.model.Model` is immutable; what the certifications of one
model reuse from call to call lives in its :class:`Data`: the model's constants in
the compiled kernel's packed layout (made on first use: the reference backend needs no
numba), the kernel's last preconditioners, the checked configuration arrays and a
counter.  None of it has any bearing on what is certified (the preconditioners only
start Newton's iterations).  One :class:`Data` per model and per user (a tracker owns
one); not thread-safe.
"""

from __future__ import annotations

import numpy as np

from .model import Model

__all__ = ["Data"]

#: Most preconditioners kept (the dictionary is emptied when a new one would exceed it).
MAX_PRECONDITIONERS = 512


class Data:
    """Workspace of ``model``, sized from it.

    * ``model_pack`` (float64, not to be modified): the model's interval constants in the
      compiled kernel's layout (:func:`cdpr_monitor.fastcert.pack_model`), made on first
      use (numba is imported then);
    * ``preconditioners``: per configuration, the float ``J(z)^-1`` (12 x 12, or
      (12 + n) x (12 + n) for n < 6 cables) of its last compiled certification,
      from which the next one's Newton iterations start (at most
      :data:`MAX_PRECONDITIONERS`);
    * ``taut_arrays``: per configuration met so far, its cables as a checked int64 array;
    * ``certifications``: the number of certifications made with this workspace.
    """

    __slots__ = ("_model_pack", "certifications", "model", "n_cables", "preconditioners", "taut_arrays")

    def __init__(self, model: Model) -> None:
        self.model = model
        self.n_cables = model.n_cables
        self._model_pack: np.ndarray | None = None
        self.preconditioners: dict[tuple[int, ...], np.ndarray] = {}
        self.taut_arrays: dict[tuple[int, ...], np.ndarray] = {}
        self.certifications = 0

    @property
    def model_pack(self) -> np.ndarray:
        """The model in the compiled kernel's layout, packed on first use."""
        pack = self._model_pack
        if pack is None:
            from . import fastcert

            pack = self._model_pack = fastcert.pack_model(self.model)
        return pack

    def __repr__(self) -> str:
        return (
            f"Data(model={self.model.name!r}, certifications={self.certifications}, "
            f"preconditioners={len(self.preconditioners)})"
        )
