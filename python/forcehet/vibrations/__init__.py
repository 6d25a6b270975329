"""Vibrations: the Hessian, its lowest modes and D(omega), and the fcc reference spectrum."""

from forcehet.vibrations.normal_modes import Modes, hessian, modes

__all__ = ["Modes", "hessian", "modes"]
