"""User-facing errors: one line that names the place (file and key) and what is wrong."""

from __future__ import annotations


class MoganError(Exception):
    """A mistake in the user's input (a spec, an inventory, a checkpoint, a dataset folder).

    Command-line scripts print ``str(error)`` on one line and exit non-zero; no traceback.
    """

    def __init__(self, where: str, message: str) -> None:
        self.where = where
        self.message = message
        super().__init__(f"{where}: {message}")

    def __reduce__(self):  # a worker process's error reaches the parent as itself (one line, not a broken pool)
        return type(self), (self.where, self.message)


class InventoryError(MoganError):
    """The object inventory cannot be read or asks for an object the builder cannot make."""


class DatasetError(MoganError):
    """A dataset folder is corrupt, or a resume asks for a different configuration."""
