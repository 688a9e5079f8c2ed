"""ambfdi: model-based fault detection and isolation for flexible rotors on active magnetic
bearings, from Python.

>>> import ambfdi
>>> rig = ambfdi.Rig.default()
>>> m = rig.model()
>>> m["stable"]
True

Classes: :class:`Rig` (a rig file: modes, Campbell diagram, covariances, simulations) and
:class:`Detector` (train, save, load, detect). Errors of the library raise :class:`AmbfdiError`.
"""

from ._ambfdi import AmbfdiError, Detector, Rig, __version__

__all__ = ["AmbfdiError", "Detector", "Rig", "__version__"]
