"""The report's figures: each study's PNGs embedded with a caption that says what to look for."""
import base64
from pathlib import Path

# what to look for in each figure (study/plot name); a figure without one is captioned by its file name
CAPTIONS = {
    "paper/plot": "The paper's snapshots, MPS beside the FDM. Look at the difference columns (own scale): the MPS "
                  "error grows from the free surfaces and the driven corner and spreads with the head-wave cones.",
    "paper/plot_picks": "Head-wave picks on the curl traces against x/cp + d cos(theta_c)/cs: the FDM follows the "
                        "theory line, the MPS picks fall on the direct P line or are missing.",
    "pickers/plot": "Pick minus the head-wave time along the line five rows below the top face: the envelope "
                    "threshold sits near zero, AIC and STA/LTA pick early on the precursor the schemes carry.",
    "convergence/plot": "Error against spacing with slope-1 and slope-2 guides: the FDM lines run along slope 2, the "
                        "MPS along slope 1.",
    "lamb/plot": "Lamb's problem: worst surface misfit against the exact solution; the FDM converges at second order, "
                 "every MPS scheme at about first order.",
    "lamb/plot_traces": "Surface traces against the exact solution: the large pulse is the Rayleigh wave; the MPS "
                        "pulse is too large and late.",
    "crack/plot": "Cracked plate: L2 error against the finest FDM; the FDM converges at about second order, every MPS "
                  "scheme at first.",
    "crack/plot_scattered": "The scattered wave behind the crack (left) and the strain beyond a crack tip (right) at "
                            "the paper's spacing, against the reference FDM.",
    "layouts/plot": "Node layout (dashed) against cell layout (solid): tiling the body removes the geometric error; "
                    "TLSPH then runs along slope 2, the paper's scheme stays on slope 1.",
    "error_budget/plot": "S0 speed error of the particle strip against Rayleigh-Lamb for the scene's and the filled "
                         "thickness: the first-order term that remains is the surface operator.",
    "speed_error/plot": "Error against cost: lower left is better; for the same error the FDM costs orders of "
                        "magnitude less than the MPS.",
    "stability/plot": "Growth of seeded noise against the time step over the documented limit: each scheme turns "
                      "unstable just above 1.",
    "mps_variants/plot": "Every MPS variant on the paper plate, side by side.",
}


def figures_of(folder: Path) -> list[dict]:
    """The folder's figures, each with its caption (CAPTIONS) for the page and the alt text."""
    return [{"data": base64.b64encode(p.read_bytes()).decode(),
             "caption": CAPTIONS.get(f"{folder.name}/{p.stem}", f"{folder.name}: {p.stem}")}
            for p in sorted(folder.glob("*.png"))]
