"""Helpers for the grid tests: the shared data folder and hand-made map files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from contourfollow.scenarios import shared_dir

SHARED_MAPS = (shared_dir() or Path("/nonexistent")) / "data" / "maps"  # $CONTOURFOLLOW_SHARED_DIR or ../shared


def shared_map(folder: str, yaml_name: str) -> Path:
    """Path of a map in ../shared/data/maps, or skip the test with the reason."""
    path = SHARED_MAPS / folder / yaml_name
    if not path.is_file():
        pytest.skip(f"shared map {path} is not available (the ../shared data folder is absent)")
    return path


def write_pgm(path: Path, pixels: np.ndarray, plain: bool = False) -> Path:
    """Write an 8-bit PGM, binary (P5) or plain (P2), with a comment line in the header."""
    h, w = pixels.shape
    if plain:
        body = "\n".join(" ".join(str(int(v)) for v in row) for row in pixels)
        path.write_text(f"P2\n# hand-made\n{w} {h}\n255\n{body}\n")
    else:
        path.write_bytes(f"P5\n# hand-made\n{w} {h}\n255\n".encode() + pixels.astype(np.uint8).tobytes())
    return path


def write_map(folder: Path, pixels: np.ndarray, image: str = "m.pgm", plain: bool = False, **fields: object) -> Path:
    """Write an image and its YAML; ``fields`` override the defaults (None removes a field)."""
    if image.endswith(".png"):
        from PIL import Image

        Image.fromarray(pixels.astype(np.uint8), mode="L").save(folder / image)
    else:
        write_pgm(folder / image, pixels, plain=plain)
    data: dict[str, object] = {
        "image": image,
        "resolution": 0.1,
        "origin": [0.0, 0.0, 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    data.update(fields)
    lines = [f"{k}: {v}" for k, v in data.items() if v is not None]
    path = folder / "m.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path
