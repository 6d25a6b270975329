"""The packing: positions, radii and box of N soft spheres. Every engine call takes one."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from forcehet._validate import real_array, real_number


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=np.float64, order="C", copy=True)
    a.flags.writeable = False
    return a


#: Lengths (radii, coordinates, box lengths, in d0) the engine computes with in float64: a
#: squared distance of a length below 1e-50 times a stiffness down to 1e-100 leaves the
#: normal range (contacts and forces would silently vanish), and above 1e50 it overflows.
LENGTH_RANGE = (1e-50, 1e50)


def _box_lengths(box) -> np.ndarray:
    """(3,) box lengths from three lengths, one length or a diagonal 3x3 cell matrix."""
    arr = np.asarray(box)
    if arr.ndim == 0:
        arr = np.full(3, real_number(box, "box", low=0.0, low_open=True))
    elif arr.shape == (3, 3):
        cell = real_array(arr, "box", (3, 3))
        off = cell - np.diag(np.diag(cell))
        if np.any(off != 0.0):
            raise ValueError(
                "box: a 3x3 cell must be diagonal (forcehet boxes are orthorhombic); got "
                f"off-diagonal entries up to {np.abs(off).max():g}"
            )
        arr = np.diag(cell)
    lengths = real_array(arr, "box", (3,), positive=True)
    if lengths.min() < LENGTH_RANGE[0] or lengths.max() > LENGTH_RANGE[1]:
        raise ValueError(
            f"box lengths must be in [{LENGTH_RANGE[0]:g}, {LENGTH_RANGE[1]:g}] (d0), got "
            f"{lengths.tolist()}"
        )
    return lengths


@dataclass(frozen=True, eq=False)
class Packing:
    """N spheres in an orthorhombic box, periodic along the flagged axes.

    Args:
        positions: (N, 3) float64 centres, units of d0 (the large diameter). Along a periodic
            axis any value is allowed (minimum image); they are not wrapped.
        radii: (N,) float64, > 0, units of d0 (the monodisperse packing has radii 0.5).
        box: box lengths L_x, L_y, L_z > 0: three lengths, one length (a cube), or a 3x3
            cell matrix (ASE, OVITO) that must be diagonal (the box is orthorhombic).
        periodic: three flags; protocol (iii) has (True, True, False).

    The arrays are stored as read-only copies: a Packing is a value, and engines return new
    ones.
    """

    positions: np.ndarray
    radii: np.ndarray
    box: np.ndarray
    periodic: tuple = field(default=(True, True, True))

    def __post_init__(self):
        pos = real_array(self.positions, "positions", (-1, 3))
        if pos.size and np.abs(pos).max() > LENGTH_RANGE[1]:
            raise ValueError(
                f"positions must lie within +-{LENGTH_RANGE[1]:g} (d0), got {np.abs(pos).max():g}"
            )
        if pos.shape[0] == 0:
            raise ValueError("positions: an empty packing (N = 0) is not allowed; need N >= 1")
        rad = real_array(self.radii, "radii", (-1,), positive=True)
        if rad.size and (rad.min() < LENGTH_RANGE[0] or rad.max() > LENGTH_RANGE[1]):
            raise ValueError(
                f"radii must be in [{LENGTH_RANGE[0]:g}, {LENGTH_RANGE[1]:g}] (d0), got "
                f"{rad.min():g} to {rad.max():g}"
            )
        if rad.shape[0] != pos.shape[0]:
            raise ValueError(
                f"radii must have shape (N,) with N = {pos.shape[0]} (one per particle), "
                f"got {rad.shape}"
            )
        box = _box_lengths(self.box)
        flags = np.asarray(self.periodic)
        if flags.shape not in ((), (3,)) or flags.dtype.kind not in "bi":
            raise ValueError(f"periodic must be one or three booleans, got {self.periodic!r}")
        per = tuple(bool(p) for p in np.broadcast_to(flags.astype(bool), (3,)))
        object.__setattr__(self, "positions", _frozen(pos))
        object.__setattr__(self, "radii", _frozen(rad))
        object.__setattr__(self, "box", _frozen(box))
        object.__setattr__(self, "periodic", per)

    @property
    def n(self) -> int:
        """Number of particles N."""
        return int(self.positions.shape[0])

    @property
    def diameters(self) -> np.ndarray:
        """(N,) diameters 2 r_i."""
        return 2.0 * self.radii

    @property
    def volume(self) -> float:
        """Box volume L_x L_y L_z."""
        return float(np.prod(self.box))

    @property
    def phi(self) -> float:
        """Packing fraction of the box, sum_i (pi/6) d_i^3 / V. For a packing with a wall
        (protocol (iii)) V includes the empty column above the pile, so this is not the
        pile's fraction (protocol (iii) gives that as details["phi_bulk"])."""
        return float(np.pi / 6.0 * np.sum(self.diameters**3) / self.volume)

    def with_phi(self, phi: float) -> Packing:
        """The same packing rescaled affinely (box and positions) to packing fraction phi."""
        phi = real_number(phi, "phi", low=0.0, high=1.0, low_open=True, high_open=True)
        s = (self.phi / phi) ** (1.0 / 3.0)
        try:
            return Packing(self.positions * s, self.radii, self.box * s, self.periodic)
        except ValueError as exc:
            raise ValueError(f"phi = {phi!r} cannot be reached from {self.phi:.6g}: {exc}") from exc

    def with_positions(self, positions) -> Packing:
        """The same radii and box with new positions (N, 3)."""
        return Packing(positions, self.radii, self.box, self.periodic)

    def subset(self, keep) -> Packing:
        """The packing of the particles selected by a slice, a boolean mask (N,) or an array of
        indices in [-N, N).

        >>> import forcehet as fh
        >>> fh.fcc(2).subset(slice(1, None)).n
        31
        """
        if isinstance(keep, slice) and keep.step == 0:
            raise ValueError("keep: a slice step cannot be zero")
        if not isinstance(keep, slice):
            keep = np.asarray(keep)
            if keep.dtype == bool:
                if keep.shape != (self.n,):
                    raise ValueError(
                        f"keep: a boolean mask needs shape ({self.n},), got {keep.shape}"
                    )
            elif keep.dtype.kind in "iu":
                if keep.ndim != 1 or (keep.size and (keep.min() < -self.n or keep.max() >= self.n)):
                    raise ValueError(f"keep: indices must be a 1-D array in [-{self.n}, {self.n})")
            else:
                raise ValueError(
                    f"keep: expected a slice, a boolean mask or indices, got {keep.dtype}"
                )
        if self.radii[keep].size == 0:
            raise ValueError(f"keep selects no particle (N = 0 is not a packing): {keep!r}")
        return Packing(self.positions[keep], self.radii[keep], self.box, self.periodic)

    def __eq__(self, other) -> bool:
        """Value equality: the same positions, radii and box bit for bit, and the same flags."""
        if not isinstance(other, Packing):
            return NotImplemented
        return (
            self.periodic == other.periodic
            and np.array_equal(self.box, other.box)
            and np.array_equal(self.radii, other.radii)
            and np.array_equal(self.positions, other.positions)
        )

    def __hash__(self) -> int:
        return hash(
            (self.periodic, self.box.tobytes(), self.radii.tobytes(), self.positions.tobytes())
        )

    def __repr__(self) -> str:
        per = "".join("p" if p else "f" for p in self.periodic)
        return f"Packing(n={self.n}, phi={self.phi:.6f}, box={self.box.tolist()}, periodic='{per}')"
