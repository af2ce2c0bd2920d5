"""Where the data pfea ships is: prompts/, voices/ and config.toml.

They live at the top of the repository. A wheel carries them inside the package, as
pfea_cli/_data/ (pyproject.toml's force-include); an editable install or a source checkout has no
_data/ and reads them from the repository, beside the package. Both are found through
importlib.resources, so neither depends on the working directory.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

SHIPPED = ("prompts", "voices", "config.toml")
"""The top-level data a wheel maps into pfea_cli/_data/."""


class ResourceError(FileNotFoundError):
    """A shipped data file is missing: the installation is broken."""


def data_path(name: str) -> Path:
    """The shipped `name` ('prompts', 'voices' or 'config.toml') as a path on disk."""
    if name not in SHIPPED:
        raise ValueError(f"'{name}' is not data pfea ships; known: {', '.join(SHIPPED)}")
    package = files("pfea_cli")
    if not isinstance(package, Path):  # a zip import; pip always installs wheels unpacked
        raise ResourceError(f"pfea_cli is not installed as files ({package}); reinstall it")
    packaged, checkout = package / "_data" / name, package.parent / name
    for candidate in (packaged, checkout):
        if candidate.exists():
            return candidate
    raise ResourceError(f"pfea's {name} is in neither {packaged} nor {checkout}; reinstall pfea")
