"""Writes notebooks/figures.ipynb (unexecuted): the study's ten figures drawn from a store,
with what each shows and what the study found. Run: python tools/make_notebooks.py"""

from __future__ import annotations

from pathlib import Path

import nbformat as nbf

SETUP = '''import os
from pathlib import Path

from IPython.display import Image, display

from forcehet import figures
from forcehet.figures import StudyData
from forcehet.study.reproduce import STORE_NAME, compute
from forcehet.store import Store

# The store to draw from: FORCEHET_STORE, or results/study.h5 (made by
# `forcehet reproduce --scale quick`). If it does not exist it is computed here at the scale
# FORCEHET_SCALE (default "tiny": seconds, for a first look; "quick" for the README's run).
store_path = Path(os.environ.get("FORCEHET_STORE", Path("results") / STORE_NAME))
if not store_path.exists():
    store_path.parent.mkdir(parents=True, exist_ok=True)
    compute(store_path, os.environ.get("FORCEHET_SCALE", "tiny"), quiet=True)
out = Path(os.environ.get("FORCEHET_FIGURES", store_path.parent / "notebook_figures"))
store = Store(store_path, mode="r")
data = StudyData(store)
print(store_path, len(data.keys), "configurations")


def show(paths):
    """Display the PNG of a figure function's output."""
    for p in paths:
        if str(p).endswith(".png"):
            display(Image(filename=str(p)))'''

FIGURES = [
    (
        "fig1",
        "Figure 1: P(z), protocol (i)",
        "The coordination number distribution over non-rattlers for C1 to C12 and the amorphous "
        "A1 and A2. The crystal's delta function at z = 12 spreads as soon as a few particles "
        "are removed, while the mean stays close to 12 for weak disorder; the amorphous packings "
        "sit far lower (A2 near the isostatic 6).",
    ),
    (
        "fig2",
        "Figure 2: delta z against delta N",
        "delta z = 12 - z grows in proportion to the removed fraction over C1 to C7: the study's "
        "weakly disordered regime (its Eq. 2). The dashed line is the fit through zero; its "
        "slope and R^2 are in summary.md.",
    ),
    (
        "fig3",
        "Figure 3: P(theta)",
        "Angles between pairs of contacts of a particle. The fcc peaks at 60, 90, 120 and 180 "
        "degrees survive; even at C11 many collinear triplets (180 degrees) remain, which are "
        "rare in amorphous packings.",
    ),
    (
        "fig4",
        "Figure 4: stress maps",
        "The local pressure relative to the crystal's, averaged through z and over "
        "realisations, for C2 and C11 on one colour scale: the stress field turns heterogeneous "
        "as disorder grows.",
    ),
    (
        "fig5",
        "Figure 5: P(f), protocol (i)",
        "Normal contact forces f = F/<F>. Up to about C6 the crystal's delta peak broadens into "
        "a Gaussian whose width s grows as its position f_peak moves below 1 (inset); with more "
        "disorder small forces multiply and the tail turns exponential, and C12 approaches the "
        "amorphous A1.",
    ),
    (
        "fig6",
        "Figure 6: protocol (ii), bidisperse",
        "Shrinking particles by 10% instead of removing them gives the same trends as protocol "
        "(i), with a more gradual change of structure at strong disorder.",
    ),
    (
        "fig7",
        "Figure 7: protocol (iii), sedimented",
        "Packings relaxed under gravity on a flat base adjust their density: the depth-averaged "
        "phi falls with the removed fraction. P(z) and P(f) broaden as in the periodic "
        "packings; GA is the amorphous sedimented packing near phi = 0.64.",
    ),
    (
        "fig8",
        "Figure 8: glass against partially melted crystal",
        "Two jammed states at phi = 0.742 with different histories: their P(f) agree while g(r) "
        "and P(theta) show that the partially melted crystal keeps far more order.",
    ),
    (
        "fig9",
        "Figure 9: low-frequency density of states",
        "D(omega) of the lowest modes of the Hessian: disorder adds low-frequency modes relative "
        "to the crystal.",
    ),
    (
        "fig10",
        "Figure 10: relative to the crystal",
        "The lowest mode frequency, the pressure and the contact energy relative to the fcc "
        "crystal at the same phi, against delta z, with power laws of exponents 1 and 2: in the "
        "weak regime the lowest mode changes about linearly with delta z.",
    ),
]


NETWORK_TITLE = "A look at one packing: its force network"
NETWORK_PROSE = (
    "One stored packing (the first key of the store) with its contacts: a slab through the "
    "middle of the box, contacts coloured and widened by force, rattlers ringed in red "
    "(`forcehet.figures.network.draw_force_network`), then an interactive 3D view "
    "(`forcehet.interop.widget`, k3d; it needs a live Jupyter front end to be seen)."
)
NETWORK = """import forcehet as fh
from forcehet.figures.network import draw_force_network
from forcehet.interop import widget

key = data.keys[0]
packing = store.read(key).packing
network = fh.contacts(packing)
show([draw_force_network(packing, network, out / "network.png", title=key)])
widget(packing, network)"""


def main():
    nb = nbf.v4.new_notebook()
    nb.metadata["kernelspec"] = {
        "name": "python3",
        "display_name": "Python 3",
        "language": "python",
    }
    cells = [
        nbf.v4.new_markdown_cell(
            "# forcehet: the figures of *Force heterogeneities in particle assemblies*\n\n"
            "Each figure is drawn from the HDF5 store alone; nothing is recomputed. The numbers "
            "behind them are in `summary.md` of the same run."
        ),
        nbf.v4.new_code_cell(SETUP),
    ]
    for name, title, prose in FIGURES:
        cells.append(nbf.v4.new_markdown_cell(f"## {title}\n\n{prose}"))
        call = f"figures.{name}(data, out)"
        if name == "fig10":
            cells.append(nbf.v4.new_code_cell(f"paths, fits = {call}\nshow(paths)\nfits"))
        else:
            cells.append(nbf.v4.new_code_cell(f"show({call})"))
    cells.append(nbf.v4.new_markdown_cell(f"## {NETWORK_TITLE}\n\n{NETWORK_PROSE}"))
    cells.append(nbf.v4.new_code_cell(NETWORK))
    cells.append(nbf.v4.new_code_cell("store.close()"))
    nb.cells = cells
    path = Path(__file__).resolve().parent.parent / "notebooks" / "figures.ipynb"
    nbf.write(nb, path)
    print(path)


if __name__ == "__main__":
    main()
