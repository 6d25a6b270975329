"""The force-network picture (figures.network) and the k3d widget (interop.widget)."""

from __future__ import annotations

import numpy as np
import pytest

import forcehet as fh
from forcehet.figures.network import draw_force_network
from forcehet.interop import widget
from forcehet.system.contact_network import contact_segments


@pytest.fixture(scope="module")
def jammed():
    n = 80
    radii = np.where(np.arange(n) % 3 == 0, 0.45, 0.5)
    p = fh.minimize(fh.random_packing(n, 0.66, seed=2, radii=radii)).packing
    p = p.with_positions(p.positions - 0.4 * p.box)  # unwrapped, partly outside the box
    return p, fh.contacts(p)


def test_segments_follow_the_branch_vectors_from_the_wrapped_particle(jammed):
    p, c = jammed
    start, end, force = contact_segments(p, c)
    assert np.all((start >= 0) & (start < p.box))
    assert np.allclose(np.linalg.norm(end - start, axis=1), c.distance, rtol=1e-14)
    # Without the Contacts' branch vectors (a bare tuple), the minimum image gives the same.
    s2, e2, f2 = contact_segments(p, (c.i, c.j, c.force))
    assert np.allclose(e2 - s2, c.branch, rtol=0, atol=1e-12) and np.array_equal(f2, force)


def test_widget_builds_points_and_force_coloured_segments(jammed):
    from k3d.plot import Plot

    p, c = jammed
    plot = widget(p, c)
    assert isinstance(plot, Plot) and len(plot.objects) == 2
    points, lines = plot.objects
    assert np.asarray(points.positions).shape == (p.n, 3)
    assert np.allclose(np.asarray(points.point_sizes), p.diameters, rtol=1e-7)
    grey = np.asarray(points.colors) == 0xB0B0B0
    assert np.array_equal(grey, c.rattlers)
    assert np.asarray(lines.indices).shape == (c.size, 2)
    assert np.allclose(np.asarray(lines.attribute)[0::2], c.force, rtol=1e-7)
    assert len(widget(p).objects) == 1
    with pytest.raises(ValueError, match="rattlers"):
        widget(p, c, rattlers=np.zeros(3, bool))


@pytest.mark.parametrize("view", ["slab", "3d"])
def test_draw_force_network_writes_a_png(tmp_path, jammed, view):
    import matplotlib.image

    p, c = jammed
    out = draw_force_network(p, c, tmp_path / "sub" / f"{view}.png", view=view)
    image = matplotlib.image.imread(out)
    assert image.ndim == 3 and image.shape[0] > 300 and image.shape[1] > 300
    assert np.unique(image.reshape(-1, image.shape[2]), axis=0).shape[0] > 50  # not blank


def test_draw_force_network_refusals(tmp_path, jammed):
    p, c = jammed
    with pytest.raises(ValueError, match="view"):
        draw_force_network(p, c, tmp_path / "x.png", view="top")
    with pytest.raises(ValueError, match="axis"):
        draw_force_network(p, c, tmp_path / "x.png", axis=3)
    with pytest.raises(ValueError, match="hi > lo"):
        draw_force_network(p, c, tmp_path / "x.png", slab=(2.0, 1.0))
    with pytest.raises(ValueError, match="needs contacts"):
        draw_force_network(p, None, tmp_path / "x.png")
