"""Analyses used by the sweep tests (importable by the subprocess of the resume test)."""

import os
import time
from dataclasses import dataclass
from typing import ClassVar

from geardyn.analyses import Mesh


@dataclass(frozen=True)
class SlowMesh(Mesh):
    """The Mesh analysis, slowed down, logging each computed point to $GEARDYN_TEST_LOG."""

    name: ClassVar[str] = "slow_mesh"
    delay: float = 0.05

    def compute(self, pairs):
        time.sleep(self.delay)
        res = super().compute(pairs)
        log = os.environ.get("GEARDYN_TEST_LOG")
        if log:
            with open(log, "a") as fh:
                for p in pairs:
                    fh.write(f"{p.contact_ratio!r} {p.speed_rpm!r}\n")
        return res


@dataclass(frozen=True)
class Fragile(Mesh):
    """The Mesh analysis, raising for pairs above a speed (a bug or breakdown in one point)."""

    name: ClassVar[str] = "fragile"
    max_rpm: float = 5000.0

    def variables(self):
        from geardyn.analyses import Variable

        return {**super().variables(), "status_fragile": Variable(dtype="status")}

    def compute(self, pairs):
        if any(p.speed_rpm > self.max_rpm for p in pairs):
            raise FloatingPointError("breakdown")
        res = super().compute(pairs)
        res["status_fragile"] = ["ok"] * len(pairs)
        return res


@dataclass(frozen=True)
class BrittleMesh(Mesh):
    """The Mesh analysis (no status variable of its own), raising above a speed."""

    name: ClassVar[str] = "brittle"
    max_rpm: float = 5000.0

    def compute(self, pairs):
        if any(p.speed_rpm > self.max_rpm for p in pairs):
            raise ArithmeticError("no mesh")
        return super().compute(pairs)
