"""The command line's consoles (rich), each made at its first use: a command that prints only
plain lines -- a trace's summary under -q -- does not import rich (about 30 ms of its start)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, cast

if TYPE_CHECKING:
    from rich.console import Console


class _OnFirstUse:
    def __init__(self, options: dict[str, Any]):
        self._options = options
        self._console: Console | None = None

    def _made(self) -> Console:
        if self._console is None:
            from rich.console import Console
            self._console = Console(**self._options)
        return self._console

    def __getattr__(self, name: str) -> Any:  # only for what is not set in __init__
        if name.startswith("__") or name in ("_options", "_console"):  # copy/pickle probing a bare instance
            raise AttributeError(name)
        return getattr(self._made(), name)

    # special methods are looked up on the type, never through __getattr__: rich's Live (a
    # sweep's progress bar) enters its console
    def __enter__(self) -> Console:
        return self._made().__enter__()

    def __exit__(self, *exc: Any) -> None:
        self._made().__exit__(*exc)


def console(**options: Any) -> Console:
    """A rich ``Console(**options)``, made when first used."""
    return cast("Console", _OnFirstUse(options))
