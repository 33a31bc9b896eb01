"""Filters between the raw DRP and its consumers (seam for the paper's Bayesian filter).

A filter takes each raw DRP and returns the DRP the state machine and the
controller see.  :class:`PassThrough` is the paper's behaviour.
"""

from __future__ import annotations

from typing import Protocol

from adroc.types import DRP


class DRPFilter(Protocol):
    """Turns raw DRPs into filtered ones."""

    def update(self, drp: DRP) -> DRP:
        """Take a raw DRP, return the filtered one."""
        ...

    def reset(self) -> None:
        """Forget the filter's state."""
        ...


class PassThrough:
    """No filtering: the paper's ADROC."""

    def update(self, drp: DRP) -> DRP:
        """Return ``drp`` unchanged."""
        return drp

    def reset(self) -> None:
        """Nothing to forget."""
