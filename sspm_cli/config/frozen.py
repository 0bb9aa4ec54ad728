"""What keeps a validated config valid: it is frozen (no attribute can be set), and a copy with changes
is validated again (``FrozenModel.model_copy``); :meth:`~sspm_cli.config.schema.Config.replace` is
the way to change one."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from pydantic import BaseModel

from .validation import validate_model


class FrozenModel(BaseModel):
    """The base of :class:`~sspm_cli.config.schema.Config`: setting an attribute raises ``TypeError``
    naming ``replace``; ``model_copy(update=...)`` validates the changes."""

    @property
    def display_name(self) -> str:
        return getattr(self, "name", None) or "design"

    def __setattr__(self, name: str, value: Any) -> None:
        raise TypeError(f"Config is frozen: {name} cannot be set in place; use cfg.replace({{'{name}': ...}}) for a "
                        f"validated copy")

    def model_copy(self, *, update: Mapping[str, Any] | None = None, deep: bool = False) -> Any:
        """pydantic's copy; with ``update``, validated again like ``Config.replace`` (a NaN or a section of
        the wrong shape raises :class:`~sspm_cli.errors.ConfigError` instead of reaching the model)."""
        if update is not None and not isinstance(update, Mapping):
            raise TypeError(f"update: a mapping of top-level keys, got {type(update).__name__}")
        copied = super().model_copy(update=update, deep=deep)
        if not update:
            return copied
        if all(isinstance(value, BaseModel) for value in update.values()):
            # sections: each validated as a section (a NaN, a wrong type); the checks across sections are
            # left to the studies, which may build a design on the way that is not yet buildable
            for key, value in update.items():
                validate_model(type(value), value.model_dump(exclude_none=True), f"{self.display_name}: {key}")
            return copied
        return validate_model(type(self), copied.model_dump(exclude_none=True), self.display_name)

