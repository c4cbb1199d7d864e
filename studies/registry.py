"""The one list of studies: each one's name, the studies whose results it reads, and what it
answers. `python -m studies`, the report (report/__main__.py) and the Makefile (through
`python3 studies/registry.py make`, stdlib only) read it. A study is the module studies/<name>.py
with compute(outdir, mode, scheduler) -> Dataset, its plot*(ds) -> Figure functions, and its
report text: section(ds, findings, sections, studies) and matrix(ds) -> [studies.verdicts.Cell]; a
study whose compute reads runs lists them in runs(mode) -> [studies.sweep.Job] (studies.prefetch
computes the report's runs in one sweep from these lists)."""
from __future__ import annotations

import sys
from dataclasses import dataclass


@dataclass(frozen=True)
class Study:
    name: str
    summary: str
    needs: tuple[str, ...] = ()
    last: bool = False  # it times runs of its own (studies.paired): made after every other study, beside no other work


STUDIES = (
    Study("paper", "the paper's figures 4 and 5, head-wave, focusing and surface-strain verdicts", needs=("claims",)),
    Study("claims", "the paper's head-wave, focusing and surface-strain claims on ladders for every method"),
    Study("pickers", "head-wave pickers against the head-wave line", needs=("claims",)),
    Study("convergence", "error against resolution for MPS and FDM on the plate, S0 strip, Lamb and plane wave"),
    Study("lamb", "Lamb's problem on the half block against the exact solution"),
    Study("crack", "the cracked plates: scattered wave and strain beyond the tips"),
    Study("layouts", "the node against the cell particle layout"),
    Study("speed_error", "cost against error and the cost of 10, 3 and 1 % error", needs=("convergence", "lamb"), last=True),
    Study("stability", "hard cases: long runs, Poisson's ratio near 1/2, time steps beyond the limit"),
    Study("mps_variants", "every MPS variant on the paper plate", needs=("claims",)),
    Study("error_budget", "where the MPS error comes from"),
    Study("absorbing", "reflection of the MPS sponge and the FDM's CPML"),
)
NAMES = tuple(s.name for s in STUDIES)


def make_rules() -> str:
    """The Makefile's study list and the dependencies between study results (a study that reads
    another's reference run needs it first, so that the run cache computes it once; a `last` one
    follows all the others)."""
    lines = ["STUDIES := " + " ".join(NAMES)]
    after = {s.name: [o.name for o in STUDIES if o.name != s.name] if s.last else list(s.needs) for s in STUDIES}
    lines += [f"$(RESULTS)/{name}/result.nc: " + " ".join(f"$(RESULTS)/{n}/result.nc" for n in needs)
              for name, needs in after.items() if needs]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    if sys.argv[1:] == ["make"]:
        sys.stdout.write(make_rules())
    else:
        sys.stdout.write("\n".join(NAMES) + "\n")
