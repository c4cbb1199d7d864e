"""The cached runs' code tag (studies.common.code_tag) covers every module a run can load."""
import json
import subprocess
import sys

import pytest

from studies.common import ROOT, package_modules


@pytest.mark.parametrize("package", ["mps", "fdm"])
def test_the_tag_covers_every_module_importing_the_solver_loads(package):
    """A fresh interpreter imports the solver package and builds a run of a shipped scene; every
    module of the package it then has loaded is among `package_modules` (which the tag hashes), so
    an edit to any code a run executes changes the tag. The modules left out are loaded by
    nothing a run does (for mps: the strip eigenproblem, the patch check, the numpy reference)."""
    script = (f"import sys, json, {package}; from scene import load_scene; "
              f"{package}.make_run(load_scene('uenishi2009'), {package}.Config(spacing=0.01)).advance(1); "
              f"print(json.dumps(sorted(m for m in sys.modules if m == '{package}' or m.startswith('{package}.'))))")
    loaded = json.loads(subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True,
                                       check=True).stdout.splitlines()[-1])
    covered = {p.stem for p in package_modules(ROOT / package)}
    names = {m.split(".")[1] if "." in m else "__init__" for m in loaded}
    assert names <= covered, sorted(names - covered)
