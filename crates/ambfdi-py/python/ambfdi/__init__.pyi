"""Type stubs of ambfdi (the extension module ambfdi._ambfdi)."""

import os
from typing import Any, Mapping, Optional, Sequence, TypedDict, Union

import numpy as np
import numpy.typing as npt

__version__: str

class AmbfdiError(Exception):
    """An error of the ambfdi library; the message is the library's."""

class Modes(TypedDict):
    natural_frequency_hz: npt.NDArray[np.float64]
    damped_frequency_hz: npt.NDArray[np.float64]
    damping_ratio: npt.NDArray[np.float64]
    mechanical_fraction: npt.NDArray[np.float64]
    eigenvalue: npt.NDArray[np.complex128]
    whirl: list[str]

class Model(TypedDict):
    speed_rpm: float
    n_dof: int
    n_states: int
    stable: bool
    max_real_part: float
    eigenvalues: npt.NDArray[np.complex128]
    modes: Modes

class CampbellPoint(TypedDict):
    speed_rpm: float
    stable: bool
    max_real_part: float
    modes: Modes

PathLike = Union[str, "os.PathLike[str]"]

class Rig:
    """A test rig from a rig file (TOML): rotor, bearings, controllers, excitation."""

    @staticmethod
    def default() -> "Rig":
        """The embedded reference rig (Silva & Pederiva, paper Table 2)."""
    @staticmethod
    def from_toml(path_or_text: Union[PathLike, str]) -> "Rig":
        """A rig from a rig file path or from the TOML text itself."""
    def to_toml(self) -> str:
        """The rig file's TOML text."""
    @property
    def name(self) -> str: ...
    @property
    def speed_rpm(self) -> float: ...
    @property
    def amb_axes(self) -> list[str]: ...
    @property
    def hash(self) -> str: ...
    def model(self, speed_rpm: Optional[float] = None) -> Model:
        """Eigenvalues and modes of the closed loop (as `ambfdi model --json`)."""
    def campbell(self, speeds: Sequence[float]) -> list[CampbellPoint]:
        """Modes at each speed (rpm)."""
    def covariance(
        self, noise_percent: Optional[float] = None, speed_rpm: Optional[float] = None
    ) -> tuple[list[str], npt.NDArray[np.float64]]:
        """(labels, P): stationary correlations of the states, P[i, j] = E[x_i x_j]."""
    def simulate(
        self,
        duration: float = 4.0,
        rate: float = 10000.0,
        noise_percent: Optional[float] = None,
        seed: int = 1,
        faults: Sequence[str] = ...,
        inject: Sequence[str] = ...,
        channels: Optional[Sequence[str]] = None,
        view: str = "true",
        speed_rpm: Optional[float] = None,
        inject_level: Optional[float] = None,
    ) -> tuple[list[str], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """(labels, t, X): X[k, c] is channel labels[c] at time t[k] (as `ambfdi simulate`)."""

class Detector:
    """A trained detector: networks, thresholds and fault signatures for one rig."""

    @staticmethod
    def train(
        rig: Rig,
        seed: int = 1,
        inject: Optional[Sequence[str]] = None,
        samples: Optional[int] = None,
        inject_level: Optional[float] = None,
    ) -> "Detector":
        """Train on the healthy model of `rig` (as `ambfdi train`)."""
    @staticmethod
    def load(path: PathLike) -> "Detector":
        """Load a detector written by `ambfdi train` or `save`."""
    def save(self, path: PathLike) -> None:
        """Write the detector as JSON."""
    @property
    def channels(self) -> list[str]: ...
    @property
    def rig_name(self) -> str: ...
    @property
    def rate_hz(self) -> float: ...
    def detect(
        self,
        data: Union[PathLike, Mapping[str, npt.ArrayLike], Any],
        map: Optional[Union[PathLike, str]] = None,
        view: Optional[str] = None,
        window: Optional[float] = None,
        speed_rpm: Optional[float] = None,
    ) -> dict[str, Any]:
        """Diagnose a record (a path, or a dict / DataFrame of columns with `t`): the document
        of `ambfdi detect --json`."""
