"""Vibrations: the Hessian, its lowest modes and D(omega), and the fcc reference spectrum."""

from forcehet.vibrations.normal_modes import Modes, density_of_states, hessian, modes

__all__ = ["Modes", "density_of_states", "hessian", "modes"]
