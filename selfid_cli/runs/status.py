"""How a run ended: its status and reason, from the loop's verdict and what was raised."""

from __future__ import annotations

from selfid_cli.core.plant import PlantFault
from selfid_cli.core.records import RunStatus
from selfid_cli.errors import UserError
from selfid_cli.runs import signals


def settle_status(state_status: RunStatus | None, exc: BaseException | None) -> tuple[RunStatus, str]:
    """How a run ended, from the loop's own verdict and what (if anything) was raised."""
    running = state_status in (None, RunStatus.RUNNING)
    if exc is None:
        return (RunStatus.FINISHED if running else state_status), ""  # type: ignore[return-value]
    signum = signals.signum_of(exc)
    if signum is not None:
        return RunStatus.INTERRUPTED, ("interrupted by the user (Ctrl-C)" if isinstance(exc, KeyboardInterrupt)
                                       else f"terminated by {signals.name(signum)}")
    if isinstance(exc, SystemExit):
        return RunStatus.INTERRUPTED, f"stopped (exit {exc.code})"
    if isinstance(exc, PlantFault):
        if not running:
            return state_status, str(exc)  # type: ignore[return-value]
        return RunStatus(exc.status), str(exc)
    if isinstance(exc, UserError):
        return RunStatus.FAILED, str(exc)
    return RunStatus.FAILED, f"{type(exc).__name__}: {exc}"
