"""Type stubs of the compiled module under the package (python/src/lib.rs); the package's
own functions carry their types in __init__.py."""

from pathlib import Path
from typing import Any, Callable

__version__: str

class InputError(ValueError):
    """Bad input; ``file``, ``line`` and ``key`` say where, when known."""

    file: str | None
    line: int | None
    key: str | None

class OutputError(OSError): ...
class Stopped(Exception): ...

class Run:
    def summary_json(self) -> str: ...
    def table_names(self) -> list[str]: ...
    def table_csv(self, name: str) -> bytes | None: ...
    def film_names(self) -> list[str]: ...
    def film(self, target: str) -> dict[str, list[float] | list[int]] | None: ...
    def resolved_scene(self) -> str: ...
    def save(self, folder: Path) -> None: ...

def check(path: Path, text: str | None, settings: list[str]) -> str: ...
def run(
    path: Path,
    text: str | None,
    settings: list[str],
    droplets: int | None,
    seed: int | None,
    threads: int | None,
    progress: Callable[[int, int], None] | None,
    invocation: str,
    program: str,
) -> tuple[Run, list[str]]: ...
def trace(diameter_um: float, height_m: float, **settings: Any) -> str: ...
def plant(
    crop: str | None, bbch: int | None, table: Path | None, shoots: Path | None, seed: int
) -> tuple[str, str, list[tuple[str, float, float, float]]]: ...
def sweep(
    path: Path,
    settings: list[str],
    factors: list[str],
    grid: bool,
    droplets: int | None,
    seed: int | None,
    threads: int | None,
    progress: Callable[[int, int], None] | None,
) -> tuple[bytes, bytes]: ...
