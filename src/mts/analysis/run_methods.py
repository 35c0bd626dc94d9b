"""Which methods a series run compared, from its settings.json (written from its method files)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from mts.analysis.run_files import read_json
from mts.core.errors import UserError


@dataclass(frozen=True)
class RunMethodNames:
    names: list[str]  # in the run's order
    labels: dict[str, str]  # name -> label for tables and legends
    reference: str

    @property
    def compared(self) -> list[str]:
        """Every method but the reference, in order. A run of the reference alone (a new model's
        trials next to a baseline run elsewhere) compares it with itself, every Δ zero, so its
        Table 3, figures and summary keep their shape."""
        return [n for n in self.names if n != self.reference] or [self.reference]

    @property
    def studied(self) -> str:
        """The first compared method: the paper's Deep-3DMTS in the default runs."""
        return self.compared[0]


def from_settings(settings: dict, where: str = "settings.json") -> RunMethodNames:
    """The methods a run's settings name, or one line saying what `where` lacks (a run folder
    that someone sent may hold any file under that name)."""
    if not isinstance(settings, dict) or "methods" not in settings:
        raise UserError(f"{where} names no methods: the run was written before method files; rerun it")
    methods = settings["methods"]
    if not (isinstance(methods, list) and methods and all(
            isinstance(m, dict) and isinstance(m.get("name"), str) and isinstance(m.get("label"), str)
            for m in methods)):
        raise UserError(f"{where} is not a run's settings: its methods must be a list of {{name, label}} entries")
    names = [m["name"] for m in methods]
    if settings.get("reference") not in names or len(set(names)) < len(names):
        raise UserError(f"{where} is not a run's settings: its reference {settings.get('reference')!r} must be "
                        f"one of its methods, each named once ({', '.join(names)})")
    return RunMethodNames(names, {m["name"]: m["label"] for m in methods}, settings["reference"])


def read_run_methods(run_dir: Path) -> RunMethodNames:
    path = Path(run_dir) / "settings.json"
    return from_settings(read_json(path), str(path))
