"""Base for the typed configs and the one loader for user-written config files.

Every tunable number lives in a pydantic model derived from :class:`Config`, with its unit and
source in the field's description. Users override values from TOML files; :func:`load_config`
validates them and turns pydantic's errors into one readable :class:`~curvitrack.errors.InputError`
that names each bad field.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ConfigDict, ValidationError

from curvitrack.errors import InputError
from curvitrack.io.files import read_text

ConfigT = TypeVar("ConfigT", bound="Config")


class Config(BaseModel):
    """Frozen, strict config: unknown fields are errors, NaN and infinities are rejected."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def format_validation_error(error: ValidationError, source: str) -> str:
    """One line per bad field: ``source: field.path: message (got value)``."""
    lines = [f"{source}: invalid configuration"]
    for item in error.errors():
        where = ".".join(str(part) for part in item["loc"]) or "(top level)"
        got = item.get("input")
        shown = "" if isinstance(got, dict) else f" (got {got!r})"
        lines.append(f"  {where}: {item['msg']}{shown}")
    return "\n".join(lines)


def build_config(model: type[ConfigT], values: dict[str, Any], source: str = "config") -> ConfigT:
    """Validate ``values`` into ``model``; raise :class:`InputError` naming every bad field."""
    try:
        return model.model_validate(values)
    except ValidationError as error:
        raise InputError(format_validation_error(error, source)) from None


def read_toml(path: str | Path) -> dict[str, Any]:
    """The tables of a user's TOML file, unvalidated; a missing or malformed file is an error."""
    path = Path(path)
    text = read_text(path, "config")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise InputError(f"{path}: not valid TOML: {error}") from None


def merge_values(base: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """``base`` with ``overrides`` laid over it, nested tables key by key (inputs unchanged)."""
    merged = dict(base)
    for key, value in overrides.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = merge_values(merged[key], value)
        else:
            merged[key] = value
    return merged


def load_config(model: type[ConfigT], path: str | Path) -> ConfigT:
    """Read a TOML file and validate it into ``model``."""
    return build_config(model, read_toml(path), source=str(path))


def require_finite(
    name: str, value: float | str, *, positive: bool = False, non_negative: bool = False
) -> float:
    """Check one number (or its text) given outside a config (e.g. a CLI option); return it as a
    float."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(number):
        raise InputError(f"{name} must be finite, got {number}")
    if positive and number <= 0.0:
        raise InputError(f"{name} must be > 0, got {number}")
    if non_negative and number < 0.0:
        raise InputError(f"{name} must be >= 0, got {number}")
    return number
