"""Whether two study outputs hold the same numbers (``curvitrack study compare BASE NEW``).

Every ``*.json`` file below ``BASE`` (e.g. a ``reproduce --out`` folder) is compared with the
file of the same relative path below ``NEW``, value by value: dicts key by key, lists element by
element, numbers exactly (NaN equals NaN). Keys named in ``ignored`` (by default ``config``, the
study's own settings, whose layout may change while its results must not) and keys that hold a
wall-clock time (their name contains ``wall``) are skipped. A refactor that claims to change no
result shows 0 differences here.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from curvitrack.errors import InputError
from curvitrack.io.markdown import markdown_table

#: the keys skipped by default: the study's echo of its own settings
IGNORED_KEYS = ("config",)
#: the differences listed per file (the count is always complete)
SHOWN_DIFFERENCES = 10


@dataclass(frozen=True)
class FileComparison:
    """One JSON file of the two outputs: ``status`` "byte-identical", "equal" (every compared
    value equal, the bytes not), "different", "only in base" or "only in new";
    ``differences`` the paths and values that differ."""

    path: Path
    status: str
    differences: list[str] = field(default_factory=list)


def _same_number(a: Any, b: Any) -> bool:
    both_nan = isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b)
    return bool(a == b) or both_nan


def json_differences(a: Any, b: Any, ignored: Iterable[str] = IGNORED_KEYS) -> list[str]:
    """Where the JSON values ``a`` and ``b`` differ, as ``/key[index]: a vs b`` lines."""
    skipped = set(ignored)
    found: list[str] = []

    def walk(x: Any, y: Any, where: str) -> None:
        if isinstance(x, dict) and isinstance(y, dict):
            for key in sorted(set(x) | set(y)):
                if key in skipped or "wall" in key.lower():
                    continue
                if key not in x or key not in y:
                    found.append(f"{where}/{key}: only in {'new' if key in y else 'base'}")
                else:
                    walk(x[key], y[key], f"{where}/{key}")
        elif isinstance(x, list) and isinstance(y, list):
            if len(x) != len(y):
                found.append(f"{where}: {len(x)} vs {len(y)} entries")
                return
            for index, (u, v) in enumerate(zip(x, y, strict=True)):
                walk(u, v, f"{where}[{index}]")
        elif type(x) is not type(y) and not (_is_number(x) and _is_number(y)):
            found.append(f"{where}: {x!r} vs {y!r}")
        elif not _same_number(x, y):
            found.append(f"{where}: {x!r} vs {y!r}")

    walk(a, b, "")
    return found


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _read(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise InputError(f"{path}: not a readable JSON file: {error}") from None


def compare_outputs(
    base: str | Path, new: str | Path, ignored: Iterable[str] = IGNORED_KEYS
) -> list[FileComparison]:
    """Every JSON file of the two output folders compared (module docstring), in path order.

    Raises:
        InputError: a folder that does not exist, or no JSON file in either.
    """
    folders = Path(base), Path(new)
    for folder in folders:
        if not folder.is_dir():
            raise InputError(f"{folder}: not a folder")
    found = [{p.relative_to(f) for p in f.rglob("*.json")} for f in folders]
    if not found[0] | found[1]:
        raise InputError(f"no JSON file in {folders[0]} or {folders[1]}")
    keys = tuple(ignored)
    results = []
    for path in sorted(found[0] | found[1]):
        if path not in found[1]:
            results.append(FileComparison(path, "only in base"))
            continue
        if path not in found[0]:
            results.append(FileComparison(path, "only in new"))
            continue
        a, b = (folder / path for folder in folders)
        if a.read_bytes() == b.read_bytes():
            results.append(FileComparison(path, "byte-identical"))
            continue
        differences = json_differences(_read(a), _read(b), keys)
        results.append(FileComparison(path, "different" if differences else "equal", differences))
    return results


def all_equal(results: Iterable[FileComparison]) -> bool:
    """Whether every file is in both outputs with every compared value equal."""
    return all(r.status in ("byte-identical", "equal") for r in results)


def comparison_markdown(results: list[FileComparison], ignored: Iterable[str]) -> str:
    """The table of the files and their status, then the first differences of each file."""
    skipped = ", ".join(f"`{key}`" for key in ignored) or "none"
    rows = [(f"`{r.path}`", r.status, str(len(r.differences))) for r in results]
    lines = [
        markdown_table(("file", "status", "differences"), rows),
        "",
        f"{len(results)} JSON files, {sum(len(r.differences) for r in results)} differences "
        f"(skipped: keys {skipped} and wall-clock times).",
    ]
    for r in results:
        if r.differences:
            lines += ["", f"`{r.path}`:", *(f"- {d}" for d in r.differences[:SHOWN_DIFFERENCES])]
            if len(r.differences) > SHOWN_DIFFERENCES:
                lines.append(f"- ... {len(r.differences) - SHOWN_DIFFERENCES} more")
    return "\n".join(lines)
