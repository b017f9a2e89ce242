"""Output files written atomically: a result is either complete on disk or absent.

Each output goes to a temporary file beside its target and is renamed over it,
so an interrupted write never leaves a half-written file, nor the temporary
file: Ctrl-C and SIGTERM are held back from creating it to noting it for removal
(:func:`railtune.core.interrupts.held`).  The temporary file
is created with mode ``0o666`` filtered by the process umask, as ``open(path,
"w")`` would create it, so outputs get the same permissions as any other file
the user writes (``tempfile.mkstemp`` would make them ``0o600``).  Creating it
with that mode lets the kernel apply the umask; reading the umask would mean
setting it, which is process-wide and not thread-safe.
"""

from __future__ import annotations

import csv
import io
import math
import os
import secrets
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any, BinaryIO

from railtune.core.interrupts import held

__all__ = [
    "csv_rows",
    "csv_table",
    "number_pairs",
    "save_figure_atomic",
    "write_bytes_atomic",
    "write_text_atomic",
]

_ATTEMPTS = 100


def _create_temporary(path: Path) -> tuple[int, Path]:
    """Create a new empty file beside ``path``; return its descriptor and path.

    ``O_EXCL`` makes the name ours alone; ``O_NOFOLLOW`` refuses a planted link.
    """
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0) | \
        getattr(os, "O_BINARY", 0)
    for _ in range(_ATTEMPTS):
        tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")
        try:
            return os.open(tmp, flags, 0o666), tmp
        except FileExistsError:
            continue
    raise FileExistsError(f"no free temporary name beside {path} after {_ATTEMPTS} attempts")


def _write_atomic(path: str | os.PathLike, write: Any) -> None:
    """Call ``write(handle)`` on a fresh temporary file, then rename it to ``path``.

    An OSError names ``path`` as given, never the temporary file.
    """
    target = Path(path)
    tmp: Path | None = None
    try:
        with held():  # an interrupt before ``tmp`` is set would leave the file behind
            try:
                fd, tmp = _create_temporary(target)
            except OSError as exc:
                raise _naming(exc, path) from None
        with os.fdopen(fd, "wb") as handle:
            write(handle)
        os.replace(tmp, target)
    except BaseException as exc:
        if tmp is not None:
            with held():
                tmp.unlink(missing_ok=True)
        if isinstance(exc, OSError) and exc.filename is not None:
            raise _naming(exc, path) from None
        raise


def _naming(exc: OSError, path: str | os.PathLike) -> OSError:
    """Return ``exc`` as the same kind of error about ``path``."""
    return type(exc)(exc.errno, exc.strerror or str(exc), os.fspath(path))


def write_text_atomic(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` (UTF-8, newlines as given) to ``path`` through a temporary file.

    Parameters
    ----------
    path : path-like
        The output file; replaced if it exists.
    text : str
        The content.
    """
    data = text.encode("utf-8")
    _write_atomic(path, lambda handle: handle.write(data))


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file (an image drawn elsewhere, say).

    Parameters
    ----------
    path : path-like
        The output file; replaced if it exists.
    data : bytes
        The content.
    """
    _write_atomic(path, lambda handle: handle.write(data))


def save_figure_atomic(figure: Any, path: str | os.PathLike, *, dpi: float = 120) -> None:
    """Save a matplotlib figure to ``path`` through a temporary file and a rename.

    Parameters
    ----------
    figure : matplotlib.figure.Figure
        The figure (anything with matplotlib's ``savefig``).
    path : path-like
        The image; its suffix names the format (``.png``, ``.svg``, ``.pdf``, ...).
    dpi : float
        Resolution of raster formats, dots per inch.
    """
    fmt = Path(path).suffix.lstrip(".").lower() or None

    def write(handle: BinaryIO) -> None:
        figure.savefig(handle, format=fmt, dpi=dpi)

    _write_atomic(path, write)


def csv_table(header: Sequence[str], rows: Iterable[Sequence[Any]],
              path: str | os.PathLike | None = None) -> str:
    """Return the CSV text of ``header`` and ``rows``, one line each, LF line ends.

    Written atomically to ``path`` when one is given; every result's ``to_csv``
    goes through here.
    """
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    text = buf.getvalue()
    if path is not None:
        write_text_atomic(path, text)
    return text


def csv_rows(path: str | os.PathLike, what: str) -> list[tuple[int, list[str]]]:
    """Return the non-blank rows of a CSV file, each with its line number (from 1).

    Raises
    ------
    RailtuneError
        One line, ``"<what> file <path>: ..."``, for a missing or unreadable file.
    """
    from railtune.core.errors import RailtuneError

    path = Path(path)
    try:
        with path.open(newline="", encoding="utf-8") as handle:
            return [(i, row) for i, row in enumerate(csv.reader(handle), start=1)
                    if any(cell.strip() for cell in row)]
    except FileNotFoundError:
        raise RailtuneError(f"{what} file {path}: not found") from None
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise RailtuneError(f"{what} file {path}: cannot be read: {reason}") from None


def number_pairs(path: str | os.PathLike, what: str, header: tuple[str, str],
                 meaning: str) -> list[tuple[int, str, float, float]]:
    """Return the rows of a two-column numeric CSV file after its header.

    Each row is ``(line, text, a, b)``: its line number, its text as written and its
    two numbers.  Blank lines are skipped (:func:`csv_rows`).

    Parameters
    ----------
    path : path-like
        The file.
    what : str
        What the file is, for messages ("roughness", "wheel transfer").
    header : (str, str)
        The header the first row must be.
    meaning : str
        What the two numbers are, for messages ("wavelength in m and level in dB re 1 um").

    Raises
    ------
    RailtuneError
        One line naming the file (and the row and its text) for a missing or
        unreadable file, a wrong header, a row that is not two numbers, or a
        non-finite value.
    """
    from railtune.core.errors import RailtuneError

    rows = csv_rows(path, what)
    if not rows or tuple(c.strip() for c in rows[0][1]) != header:
        got = ",".join(rows[0][1]) if rows else "an empty file"
        raise RailtuneError(f"{what} file {path}: the first row must be the header "
                            f"{','.join(header)}, got {got!r}")
    out = []
    for line, row in rows[1:]:
        text = ",".join(row)
        try:
            a, b = (float(cell) for cell in row)
        except ValueError:
            raise RailtuneError(f"{what} file {path}: row {line} = {text!r}: must be two "
                                f"numbers, {meaning}") from None
        if not (math.isfinite(a) and math.isfinite(b)):
            raise RailtuneError(f"{what} file {path}: row {line} = {text!r}: values must be "
                                f"finite")
        out.append((line, text, a, b))
    return out
