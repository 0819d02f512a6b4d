"""COLMAP sparse models with NumPy arrays: read_colmap, write_colmap (over
the C++ examples/colmap readers and writers)."""

from __future__ import annotations

import errno
import os
from typing import Any, Optional

from . import _core
from ._types import Bunch

#: images.points2D_point3D_id of a 2-d point without a 3-d point (2^64 - 1,
#: what images.bin stores; images.txt writes -1).
INVALID_POINT3D_ID = (1 << 64) - 1

_FILES = ("cameras", "images", "points3D")


def _model(raw: dict) -> Bunch:
    return Bunch(cameras=Bunch(raw["cameras"]), images=Bunch(raw["images"]),
                 points=Bunch(raw["points"]), format=raw.get("format"))


def read_colmap(path: Any, format: Optional[str] = None) -> Bunch:
    """Reads the COLMAP sparse model in folder ``path``: cameras, images and
    points3D as .bin (preferred when all three exist, as COLMAP does) or .txt.

    Returns a Bunch with ``format`` and three Bunches of arrays (rows in file
    order, COLMAP's identifiers):

    - ``cameras``: camera_id (c,) uint32, model (list of COLMAP names),
      width, height (c,) uint64, params (list of float64 arrays);
    - ``images``: image_id (i,) uint32, qvec (i, 4) (qw, qx, qy, qz,
      world-to-camera), tvec (i, 3), camera_id (i,), name (list of str),
      points2D_xy (t, 2), points2D_point3D_id (t,) uint64
      (INVALID_POINT3D_ID: none), points2D_offsets (i + 1,): image k's 2-d
      points are rows offsets[k]:offsets[k + 1];
    - ``points``: point3D_id (p,) uint64, xyz (p, 3), rgb (p, 3) uint8,
      error (p,), track_image_id, track_point2D_idx (u,) uint32,
      track_offsets (p + 1,).

    Raises OSError if the folder or its files are missing, ValueError with
    "path:line: ..." (text) or "path: byte N: ..." (binary) for malformed or
    inconsistent content.
    """
    path = os.fspath(path)
    if not os.path.isdir(path):
        if not os.path.exists(path):
            raise FileNotFoundError(errno.ENOENT, os.strerror(errno.ENOENT), path)
        raise NotADirectoryError(errno.ENOTDIR, os.strerror(errno.ENOTDIR), path)
    exts = ("bin", "txt") if format is None else (format,)
    if format is not None and format not in ("txt", "bin"):
        raise ValueError(f"`format` must be None, 'txt' or 'bin'; got {format!r}.")
    if not any(all(os.path.isfile(os.path.join(path, f"{f}.{e}")) for f in _FILES)
               for e in exts):
        raise FileNotFoundError(
            errno.ENOENT, "no COLMAP model (cameras, images and points3D ."
            + " or .".join(exts) + ")", path)
    return _model(_core.read_colmap(path, format or ""))


def write_colmap(path: Any, model: Any, format: str = "txt",
                 overwrite: bool = False) -> None:
    """Writes ``model`` (read_colmap's Bunch, or a dict with its keys) into
    folder ``path`` (created if missing) as COLMAP's three files. Numbers
    are written so that read_colmap gives back the identical arrays.

    Raises ValueError for an inconsistent model (the C++ IndexModel check:
    unknown camera, a track naming a missing 2-d point, ...), FileExistsError
    if a model file exists and not overwrite, OSError if it cannot write.
    """
    path = os.fspath(path)
    if format not in ("txt", "bin"):
        raise ValueError(f"`format` must be 'txt' or 'bin'; got {format!r}.")
    raw = {k: dict(model[k]) for k in ("cameras", "images", "points")}
    try:
        _core.write_colmap(path, raw, format, bool(overwrite))
    except ValueError as e:
        text = str(e)
        if "not overwriting" in text:
            raise FileExistsError(errno.EEXIST, text, path) from None
        if "cannot" in text and "inconsistent" not in text:
            raise OSError(text) from None
        raise
