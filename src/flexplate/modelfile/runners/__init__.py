"""One module per kind of analysis block.

The plate-only blocks are functions in :mod:`.plate` (``modelfile.run.RUNNERS``); the blocks
of a file with rigid bodies and joints, and every dynamic block, have a :class:`BlockRunner`
(:class:`~.dynamic.DynamicRunner`, :class:`~.multibody.MultibodyBlock`)."""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable


@runtime_checkable
class BlockRunner(Protocol):
    """What ``modelfile.build`` and ``modelfile.run`` call on a block's own runner."""

    def check(self, spec, a) -> None:
        """The model-level checks of block ``a`` (before anything is computed)."""

    def __call__(self, spec, a, out, progress) -> Any:
        """Run block ``a``: its summary (with a ``"files"`` list), or ``(summary, lines)``."""


@runtime_checkable
class HookRunner(BlockRunner, Protocol):
    """What ``modelfile.document.dynamics_hook`` returns: the runner of the dynamic blocks, which
    also gives the other blocks of a file with rigid bodies and joints theirs."""

    def block(self, src, path, kind, settings, table) -> BlockRunner | None:
        """The runner of a non-dynamic block (None: the plate-only analysis runs it)."""
