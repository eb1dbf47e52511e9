"""Operators built from others: a parallel sum ``y = Σ_i H_i[u]``.

The sum is :func:`hysteresis.kernels.parallel_output`, which the compiled joint program takes
over its part records too; here a part is an operator object, so any operator (one without a
kernel, a user subclass, a nested ``Parallel``) can be a part.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import kernels as K
from .base import HysteresisOperator, require

__all__ = ["Parallel"]


@dataclass(frozen=True)
class Parallel(HysteresisOperator):
    """Sum of operators driven by the same input; the memory is the concatenation of theirs."""

    parts: tuple[HysteresisOperator, ...]

    def __post_init__(self) -> None:
        require(len(self.parts) > 0, "Parallel: need at least one part")
        require(
            all(isinstance(p, HysteresisOperator) for p in self.parts),
            "Parallel: every part must be a HysteresisOperator",
        )
        out, start = [], 0
        for p in self.parts:
            out.append(slice(start, start + p.state_size))
            start += p.state_size
        object.__setattr__(self, "_slice_cache", tuple(out))  # derived from the parameters

    @property
    def rate_independent(self) -> bool:  # type: ignore[override]
        return all(p.rate_independent for p in self.parts)

    @property
    def state_size(self) -> int:
        return sum(p.state_size for p in self.parts)

    @property
    def memory_names(self) -> tuple[str, ...]:
        return part_memory_names(self.parts)

    def _slices(self) -> tuple[slice, ...]:
        return self._slice_cache  # computed once, at construction

    def initial_state(self, u0: float = 0.0) -> np.ndarray:
        return np.concatenate([p.initial_state(u0) for p in self.parts])

    def output(self, u: float, state: np.ndarray) -> float:
        parts = (self.parts, self._slices(), state)
        return K.parallel_output(_part_output, parts, len(self.parts), u)

    def advance(self, u: float, state: np.ndarray) -> np.ndarray:
        out = np.empty(self.state_size)
        for p, s in zip(self.parts, self._slices(), strict=True):
            if s.stop > s.start:  # memoryless parts have nothing to advance
                out[s] = p.advance(u, state[s])
        return out

    def step_knots(self, u: float, state: np.ndarray) -> np.ndarray | None:
        knots = [p.step_knots(u, state[s]) for p, s in zip(self.parts, self._slices(), strict=True)]
        if any(k is None for k in knots):
            return None
        merged = np.unique(np.concatenate(knots))  # ascending; all lie between start and u
        return merged if merged.size == 0 or u > merged[-1] else merged[::-1]

    def output_batch(self, u: np.ndarray, states: np.ndarray) -> np.ndarray:
        states = np.asarray(states, dtype=float).reshape(len(u), self.state_size)
        parts = (self.parts, self._slices(), states)
        return K.parallel_output(_part_output_batch, parts, len(self.parts), u)

    def advance_batch(self, u: np.ndarray, states: np.ndarray) -> np.ndarray:
        states = np.asarray(states, dtype=float).reshape(len(u), self.state_size)
        return np.concatenate(
            [
                p.advance_batch(u, states[:, s])
                for p, s in zip(self.parts, self._slices(), strict=True)
            ],
            axis=1,
        ).reshape(len(u), self.state_size)

    def describe(self) -> dict[str, float | str]:
        out: dict[str, float | str] = {"model": "Parallel"}
        for i, p in enumerate(self.parts):
            for key, value in p.describe().items():
                out[f"part{i}.{key}"] = value
        return out


# Part ``i`` of a Parallel for the kernel: ``parts = (operators, memory slices, memory)``.
def _part_output(parts, i, u):
    ops, slices, state = parts
    return ops[i].output(u, state[slices[i]])


def _part_output_batch(parts, i, u):
    ops, slices, states = parts
    return ops[i].output_batch(u, states[:, slices[i]])


def _snake(name: str) -> str:
    return "".join(f"_{c.lower()}" if c.isupper() and i else c.lower() for i, c in enumerate(name))


def part_memory_names(parts) -> tuple[str, ...]:
    """The memory names of ``parts`` side by side, each prefixed by its part's kind
    (``stop.x``), numbered when two parts with memory share a kind (``stop0.x``, ``stop1.x``)."""
    kinds = [_snake(type(p).__name__) for p in parts]
    memoried = [k for k, p in zip(kinds, parts, strict=True) if p.state_size]
    out: list[str] = []
    seen: dict[str, int] = {}
    for kind, p in zip(kinds, parts, strict=True):
        if not p.state_size:
            continue
        tag = kind
        if memoried.count(kind) > 1:
            tag = f"{kind}{seen.get(kind, 0)}"
            seen[kind] = seen.get(kind, 0) + 1
        out += [f"{tag}.{n}" for n in p.memory_names]
    return tuple(out)
