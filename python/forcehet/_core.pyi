"""
forcehet compute core (C++17). Arrays: float64, C order; lengths in d0, forces in k d0.
"""
from __future__ import annotations
import collections.abc
import numpy
import numpy.typing
import typing
__all__: list[str] = ['CgParams', 'FireParams', 'InvalidArgument', 'LbfgsParams', 'MdParams', 'NewtonParams', 'NumericalError', 'StopCriteria', 'blas_vendor', 'contact_angle_histogram', 'contacts', 'coordination', 'evaluate', 'get_num_threads', 'have_cholmod', 'hessian', 'lowest_modes_csr', 'md_run', 'md_stability_limit', 'minimize', 'neighbor_pairs', 'num_threads_set', 'pair_distance_histogram', 'particle_stress', 'potentials', 'rattlers', 'scene_evaluate', 'set_num_threads', 'thread_block']
class InvalidArgument(ValueError):
    pass
class NumericalError(RuntimeError):
    pass
class StopCriteria:
    """
    When a minimiser stops (see minimize.hpp).
    """
    def __init__(self) -> None:
        ...
    @property
    def etol(self) -> float:
        ...
    @etol.setter
    def etol(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def force_tol(self) -> float:
        ...
    @force_tol.setter
    def force_tol(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def ftol(self) -> float:
        ...
    @ftol.setter
    def ftol(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_steps(self) -> int:
        ...
    @max_steps.setter
    def max_steps(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def progress_every(self) -> int:
        ...
    @progress_every.setter
    def progress_every(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class FireParams:
    """
    FIRE 2.0 parameters; times in sqrt(m/k).
    """
    initial_delay: bool
    def __init__(self) -> None:
        ...
    @property
    def alpha_start(self) -> float:
        ...
    @alpha_start.setter
    def alpha_start(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def dt_max(self) -> float:
        ...
    @dt_max.setter
    def dt_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def dt_min(self) -> float:
        ...
    @dt_min.setter
    def dt_min(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def dt_start(self) -> float:
        ...
    @dt_start.setter
    def dt_start(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def f_alpha(self) -> float:
        ...
    @f_alpha.setter
    def f_alpha(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def f_dec(self) -> float:
        ...
    @f_dec.setter
    def f_dec(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def f_inc(self) -> float:
        ...
    @f_inc.setter
    def f_inc(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def n_delay(self) -> int:
        ...
    @n_delay.setter
    def n_delay(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def n_negative_max(self) -> int:
        ...
    @n_negative_max.setter
    def n_negative_max(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class CgParams:
    """
    Conjugate-gradient parameters.
    """
    def __init__(self) -> None:
        ...
    @property
    def line_max(self) -> int:
        ...
    @line_max.setter
    def line_max(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def line_tol(self) -> float:
        ...
    @line_tol.setter
    def line_tol(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_move(self) -> float:
        ...
    @max_move.setter
    def max_move(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def restart_every(self) -> int:
        ...
    @restart_every.setter
    def restart_every(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class LbfgsParams:
    """
    L-BFGS parameters (see lbfgs.hpp).
    """
    def __init__(self) -> None:
        ...
    @property
    def energy_slack(self) -> float:
        ...
    @energy_slack.setter
    def energy_slack(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def initial_step(self) -> float:
        ...
    @initial_step.setter
    def initial_step(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_backtracks(self) -> int:
        ...
    @max_backtracks.setter
    def max_backtracks(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def max_move(self) -> float:
        ...
    @max_move.setter
    def max_move(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def memory(self) -> int:
        ...
    @memory.setter
    def memory(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class NewtonParams:
    """
    Descent-then-Newton parameters (see newton.hpp).
    """
    descent: str
    def __init__(self) -> None:
        ...
    @property
    def descent_steps(self) -> int:
        ...
    @descent_steps.setter
    def descent_steps(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def max_backtracks(self) -> int:
        ...
    @max_backtracks.setter
    def max_backtracks(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def max_cg(self) -> int:
        ...
    @max_cg.setter
    def max_cg(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def max_move(self) -> float:
        ...
    @max_move.setter
    def max_move(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_shift(self) -> float:
        ...
    @max_shift.setter
    def max_shift(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def shift(self) -> float:
        ...
    @shift.setter
    def shift(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def solve_tol(self) -> float:
        ...
    @solve_tol.setter
    def solve_tol(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def switch_ftol(self) -> float:
        ...
    @switch_ftol.setter
    def switch_ftol(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class MdParams:
    """
    Molecular-dynamics parameters (see integrate.hpp).
    """
    stop_when_static: bool
    def __init__(self) -> None:
        ...
    @property
    def damping(self) -> float:
        ...
    @damping.setter
    def damping(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def dt(self) -> float:
        ...
    @dt.setter
    def dt(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def force_tol(self) -> float:
        ...
    @force_tol.setter
    def force_tol(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def ftol(self) -> float:
        ...
    @ftol.setter
    def ftol(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def ke_tol(self) -> float:
        ...
    @ke_tol.setter
    def ke_tol(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_steps(self) -> int:
        ...
    @max_steps.setter
    def max_steps(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def progress_every(self) -> int:
        ...
    @progress_every.setter
    def progress_every(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def record_every(self) -> int:
        ...
    @record_every.setter
    def record_every(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def seed(self) -> int:
        ...
    @seed.setter
    def seed(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def temperature(self) -> float:
        ...
    @temperature.setter
    def temperature(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
def blas_vendor() -> str:
    """
    The BLAS under CHOLMOD: 'openblas', 'other ...', 'none'.
    """
def contact_angle_histogram(i: numpy.typing.NDArray[numpy.int64], j: numpy.typing.NDArray[numpy.int64], normal: numpy.typing.NDArray[numpy.float64], keep: numpy.typing.NDArray[numpy.bool], nbins: typing.SupportsInt | typing.SupportsIndex) -> numpy.typing.NDArray[numpy.int64]:
    """
    Counts of the angles jik (degrees, nbins bins on [0, 180]) over kept particles i and pairs of their contacts with kept particles.
    """
def contacts(positions: numpy.typing.NDArray[numpy.float64], radii: numpy.typing.NDArray[numpy.float64], box: numpy.typing.NDArray[numpy.float64], periodic: typing.Annotated[collections.abc.Sequence[bool], "FixedSize(3)"], potential: str = 'harmonic', k: typing.SupportsFloat | typing.SupportsIndex = 1.0) -> dict:
    """
    Every contact (r < d_ij): i, j, force, overlap, distance, contact_distance, normal (C, 3), branch (C, 3).
    """
def coordination(i: numpy.typing.NDArray[numpy.int64], j: numpy.typing.NDArray[numpy.int64], n: typing.SupportsInt | typing.SupportsIndex) -> numpy.typing.NDArray[numpy.int64]:
    """
    Contacts per particle.
    """
def evaluate(positions: numpy.typing.NDArray[numpy.float64], radii: numpy.typing.NDArray[numpy.float64], box: numpy.typing.NDArray[numpy.float64], periodic: typing.Annotated[collections.abc.Sequence[bool], "FixedSize(3)"], potential: str = 'harmonic', k: typing.SupportsFloat | typing.SupportsIndex = 1.0) -> dict:
    """
    Energy, forces (N, 3), virial (3, 3) = sum F_ij n_ij (x) r_ij, contact count.
    """
def get_num_threads() -> int:
    """
    Threads the core's loops use now.
    """
def hessian(positions: numpy.typing.NDArray[numpy.float64], radii: numpy.typing.NDArray[numpy.float64], box: numpy.typing.NDArray[numpy.float64], periodic: typing.Annotated[collections.abc.Sequence[bool], "FixedSize(3)"], potential: str = 'harmonic', k: typing.SupportsFloat | typing.SupportsIndex = 1.0, remove_rattlers: bool = True) -> dict:
    """
    Sparse Hessian (unit masses) as CSR arrays indptr, indices (int32), data, with dim, kept (original indices of the rows' particles), contacts, self_contacts, seconds.
    """
def lowest_modes_csr(indptr: numpy.typing.NDArray[numpy.int32], indices: numpy.typing.NDArray[numpy.int32], data: numpy.typing.NDArray[numpy.float64], dim: typing.SupportsInt | typing.SupportsIndex, nev: typing.SupportsInt | typing.SupportsIndex, ncv: typing.SupportsInt | typing.SupportsIndex = 0, sigma: typing.SupportsFloat | typing.SupportsIndex = 0.0, maxit: typing.SupportsInt | typing.SupportsIndex = 1000, tol: typing.SupportsFloat | typing.SupportsIndex = 1e-10, factorization: str = 'ldlt', ordering: str = 'amd', deflate_translations: bool = True, seed: typing.SupportsInt | typing.SupportsIndex = 12345, eigenvectors: bool = False) -> dict:
    """
    Lowest nev eigenpairs of a symmetric CSR matrix by shift-invert Lanczos (Spectra) with the 3 translations deflated: eigenvalues (ascending), participation, residual, eigenvectors (dim, nev) when asked, timings and factor size.
    """
def md_run(positions: numpy.typing.NDArray[numpy.float64], velocities: numpy.typing.NDArray[numpy.float64], radii: numpy.typing.NDArray[numpy.float64], box: numpy.typing.NDArray[numpy.float64], periodic: typing.Annotated[collections.abc.Sequence[bool], "FixedSize(3)"], potential: str, k: typing.SupportsFloat | typing.SupportsIndex, params: MdParams, gravity: typing.SupportsFloat | typing.SupportsIndex = 0.0, base_z: typing.Any = None, skin: typing.SupportsFloat | typing.SupportsIndex = 0.1, progress: typing.Any = None) -> dict:
    """
    One MD run (velocity Verlet / BAOAB) in one call, GIL released. Returns a dict.
    """
def md_stability_limit(potential: str, k: typing.SupportsFloat | typing.SupportsIndex) -> float:
    """
    dt_limit = 2 / sqrt(2 kappa z_max), kappa the contact stiffness, z_max = 12.
    """
def minimize(positions: numpy.typing.NDArray[numpy.float64], radii: numpy.typing.NDArray[numpy.float64], box: numpy.typing.NDArray[numpy.float64], periodic: typing.Annotated[collections.abc.Sequence[bool], "FixedSize(3)"], method: str, potential: str, k: typing.SupportsFloat | typing.SupportsIndex, stop: StopCriteria, skin: typing.SupportsFloat | typing.SupportsIndex, fire: FireParams, cg: CgParams, progress: typing.Any = None, lbfgs: LbfgsParams = ..., newton: NewtonParams = ..., gravity: typing.SupportsFloat | typing.SupportsIndex = 0.0, base_z: typing.Any = None, pinned: typing.Any = None) -> dict:
    """
    Minimise the energy in one call (GIL released), with gravity g (k d0 / m) along -z
    and a flat base at base_z when given (z open), the particles of the (N,) bool mask
    pinned held in place. Returns a dict with new positions.
    """
def neighbor_pairs(positions: numpy.typing.NDArray[numpy.float64], radii: numpy.typing.NDArray[numpy.float64], box: numpy.typing.NDArray[numpy.float64], periodic: typing.Annotated[collections.abc.Sequence[bool], "FixedSize(3)"], skin: typing.SupportsFloat | typing.SupportsIndex, brute_force: bool = False) -> tuple:
    """
    Half neighbour list (i, j, shift) with |x_j - x_i + shift| < r_i + r_j + skin.
    """
def num_threads_set() -> bool:
    """
    Whether set_num_threads chose the count (rather than the default).
    """
def pair_distance_histogram(positions: numpy.typing.NDArray[numpy.float64], keep: numpy.typing.NDArray[numpy.bool], box: numpy.typing.NDArray[numpy.float64], periodic: typing.Annotated[collections.abc.Sequence[bool], "FixedSize(3)"], r_max: typing.SupportsFloat | typing.SupportsIndex, nbins: typing.SupportsInt | typing.SupportsIndex) -> numpy.typing.NDArray[numpy.int64]:
    """
    Counts of minimum-image distances r < r_max over unordered pairs of kept particles.
    """
def particle_stress(i: numpy.typing.NDArray[numpy.int64], j: numpy.typing.NDArray[numpy.int64], force: numpy.typing.NDArray[numpy.float64], branch: numpy.typing.NDArray[numpy.float64], use: numpy.typing.NDArray[numpy.bool], volume: numpy.typing.NDArray[numpy.float64]) -> numpy.typing.NDArray[numpy.float64]:
    """
    (N, 3, 3) per-particle stress (1 / 2 v_i) sum_c F_c n_c (x) r_c over used contacts.
    """
def rattlers(i: numpy.typing.NDArray[numpy.int64], j: numpy.typing.NDArray[numpy.int64], n: typing.SupportsInt | typing.SupportsIndex, min_contacts: typing.SupportsInt | typing.SupportsIndex = 4) -> numpy.typing.NDArray[numpy.bool]:
    """
    Rattler mask: particles left with fewer than min_contacts after iterative removal.
    """
def scene_evaluate(positions: numpy.typing.NDArray[numpy.float64], radii: numpy.typing.NDArray[numpy.float64], box: numpy.typing.NDArray[numpy.float64], periodic: typing.Annotated[collections.abc.Sequence[bool], "FixedSize(3)"], potential: str, k: typing.SupportsFloat | typing.SupportsIndex, gravity: typing.SupportsFloat | typing.SupportsIndex = 0.0, base_z: typing.Any = None) -> dict:
    """
    Energy and forces with gravity and a base; base_contacts and base_force.
    """
def set_num_threads(n: typing.SupportsInt | typing.SupportsIndex) -> None:
    """
    Threads of the core's loops (n >= 1), or 0 for the default (OMP_NUM_THREADS, else the cores this process may use).
    """
__version__: str = '0.1.0'
have_cholmod: bool = True
potentials: tuple = ('harmonic', 'hertzian')
thread_block: int = 1024
