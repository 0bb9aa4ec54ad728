"""Validating raw config data against a pydantic model: the first problem as one line that names the
source, the key and what is allowed (:class:`~sspm_cli.errors.ConfigError`).
"""

from __future__ import annotations

import difflib
import typing
from typing import Any

from pydantic import BaseModel, ValidationError

from ..errors import ConfigError
from .text import shorten, shown as _shown


class KeyedError(ValueError):
    """Raised inside validators to point at a key other than the one being validated."""

    def __init__(self, key: str, message: str):
        super().__init__(message)
        self.key = key
        self.message = message


def _section_model(annotation):
    """The model of a section field, also inside an optional one (``Perturbation | None``)."""
    for candidate in typing.get_args(annotation) or (annotation,):
        if isinstance(candidate, type) and issubclass(candidate, BaseModel):
            return candidate
    return None


def _allowed_keys(model: type[BaseModel], loc: tuple) -> list[str]:
    for part in loc[:-1]:
        field = model.model_fields.get(part) if isinstance(part, str) else None
        annotation = _section_model(getattr(field, "annotation", None))
        if annotation is not None:
            model = annotation
        else:
            return []
    return list(model.model_fields)


def _field_description(model: type[BaseModel], loc: tuple) -> str | None:
    for part in loc:
        field = model.model_fields.get(part) if isinstance(part, str) else None
        if field is None:
            return None
        annotation = _section_model(field.annotation)
        if annotation is not None and part != loc[-1]:
            model = annotation
    return field.description


def _describe(error: dict, source: str, model: type[BaseModel]) -> str:
    loc = tuple(error["loc"])
    kind = error["type"]
    key = shorten(".".join(str(part) for part in loc) or "(top level)", 80)
    if kind == "extra_forbidden":
        allowed = _allowed_keys(model, loc)
        close = difflib.get_close_matches(shorten(loc[-1], 80), allowed, n=1, cutoff=0.5)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        return f"{source}: {key}: unknown key{hint} (allowed here: {', '.join(allowed)})"
    if kind == "missing":
        described = _field_description(model, loc)
        return f"{source}: {key}: missing key" + (f" ({described})" if described else "")
    ctx = error.get("ctx") or {}
    inner = ctx.get("error")
    if isinstance(inner, KeyedError):
        return f"{source}: {inner.key}: {inner.message}"
    message = error["msg"]
    got = error.get("input")
    shown = "" if isinstance(got, dict) else " (it is empty)" if got is None else f", got {_shown(got)}"
    if kind == "value_error":
        message, shown = message.removeprefix("Value error, "), ""
    elif kind in ("model_type", "model_attributes_type", "dict_type"):
        message = f"must be a mapping of keys ({', '.join(_allowed_keys(model, loc + ('',)))})"
    # pydantic's phrasing ("Input should be ...", "List should have ... after validation") in the
    # words of the other messages
    message = (message.replace("Input should be", "must be").replace("List should have", "must have")
               .replace(" after validation", ""))
    return f"{source}: {key}: {message}{shown}"


def _kind_of(value: Any) -> str:
    """What a YAML value is, for a message: "a list", "a string", ..."""
    names = {list: "a list", str: "a string", int: "a number", float: "a number", bool: "true or false"}
    return names.get(type(value), type(value).__name__)



def validate_model(model: type[BaseModel], raw: Any, source: str) -> Any:
    """Validate raw YAML data into ``model``; the first problem becomes a one-line :class:`ConfigError`."""
    if not isinstance(raw, dict):
        problem = "the file is empty" if raw is None else f"it holds {_kind_of(raw)}"
        raise ConfigError(f"{source}: {problem}; a config is a YAML mapping of keys ({', '.join(model.model_fields)})")
    try:
        return model.model_validate(raw)
    except ValidationError as exc:
        # a misspelt key also makes its correct spelling "missing": report the misspelling first
        errors = sorted(exc.errors(), key=lambda error: error["type"] != "extra_forbidden")
        raise ConfigError(_describe(errors[0], source, model)) from None
    except KeyedError as exc:  # raised outside pydantic's wrapping
        raise ConfigError(f"{source}: {exc.key}: {exc.message}") from None
