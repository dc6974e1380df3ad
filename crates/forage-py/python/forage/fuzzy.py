"""The Takagi–Sugeno fuzzy engine the robots run, read from FLL (FuzzyLite Language)."""
from __future__ import annotations

import os

import numpy as np

from . import _forage


class Engine:
    """A fuzzy engine; ``Engine.from_fll("rules/paper.fll").evaluate(x)`` evaluates rows
    of inputs (n, n_inputs) → (n, n_outputs) in Rust, as ``forage fuzzy eval`` does."""

    def __init__(self, core: _forage.Engine):
        self._core = core

    @classmethod
    def from_fll(cls, source: "str | os.PathLike[str]") -> "Engine":
        """From a file path, or from FLL text (any string with a line break is text).
        Raises :class:`forage.ForageError` with the file, line and column of a bad
        rule base, or the missing file's name."""
        if isinstance(source, os.PathLike):
            source = os.fspath(source)
        return cls(_forage.Engine.from_fll(source))

    @property
    def inputs(self) -> list:
        """Input variable names (the columns of ``evaluate``'s argument)."""
        return self._core.inputs

    @property
    def outputs(self) -> list:
        """Output variable names (the columns of its result)."""
        return self._core.outputs

    def to_fll(self) -> str:
        """The engine as FLL text."""
        return self._core.to_fll()

    def evaluate(self, inputs: np.ndarray, *, allow_nan: bool = False, strict: bool = False) -> np.ndarray:
        """Outputs for rows of inputs: (n, n_inputs) → (n, n_outputs); one row (n_inputs,)
        → (n_outputs,). NaN/inf inputs raise unless ``allow_nan`` (then fuzzylite's
        semantics); ``strict`` also refuses inputs outside a variable's range."""
        x = np.ascontiguousarray(inputs, dtype=np.float64)
        if x.ndim == 1:
            return self._core.evaluate(x.reshape(1, -1), allow_nan, strict)[0]
        return self._core.evaluate(x, allow_nan, strict)
