"""The optional extras of the package and the one install line each is named by.

The README, the command line's help and the errors raised when an extra is
missing all print :func:`install_line`, so that they cannot disagree.
"""

from __future__ import annotations

from railtune.core.errors import RailtuneError

__all__ = ["EXTRAS", "install_line"]

EXTRAS = {
    "batch": "railtune batch --scheduler (a Dask distributed cluster)",
    "docs": "building the documentation (MkDocs)",
    "test": "the tests and the development tools",
}
"""The extras of ``pyproject.toml``'s ``[project.optional-dependencies]``: what each is for."""


def install_line(extra: str) -> str:
    """Return the command that installs ``extra``, run from the repository root.

    The same form as the README's install (``pip install .``, railtune is not on
    PyPI), e.g. ``pip install ".[batch]"``.

    Raises
    ------
    RailtuneError
        If ``extra`` is not one of :data:`EXTRAS`.
    """
    if extra not in EXTRAS:
        raise RailtuneError(f"no extra {extra!r}; the extras are {', '.join(EXTRAS)}")
    return f'pip install ".[{extra}]"'
