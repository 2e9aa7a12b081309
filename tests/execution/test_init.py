"""The executor's choices are had without importing the executor."""

from __future__ import annotations

import subprocess
import sys


def test_the_choices_are_had_without_the_executor() -> None:
    script = (
        "import sys\n"
        "from cokitting.execution import HumanRemaining, Mode, PlanDurations\n"
        "print(' '.join(m for m in ('numpy', 'pydantic', 'cokitting.execution.executor') "
        "if m in sys.modules))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True, timeout=120
    )
    assert done.stdout.strip() == ""
