"""Open any recorded log by what it holds: CARMEN text (plain or gzip) or a ROS 1 / ROS 2 bag.

The content is recognised by its first bytes; a file whose name promises one format and whose bytes hold another
(or nothing) is an :class:`~contourfollow.errors.InputError` naming both, so that a mis-named file gets one clear
line instead of a parser's traceback.
"""

from __future__ import annotations

from pathlib import Path

from contourfollow.errors import InputError
from contourfollow.io.recording import Recording

#: content kind -> human name
KINDS = {
    "text": "text",
    "gzip": "gzip-compressed data",
    "mcap": "an MCAP file (ROS 2 bag)",
    "db3": "an SQLite database (ROS 2 sqlite3 bag)",
    "bag": "a ROS 1 bag",
    "ros2-dir": "a ROS 2 bag directory",
    "binary": "binary data of an unknown kind",
    "empty": "nothing (an empty file)",
}
#: name suffix -> content kinds it may hold
_EXPECTED = {
    ".mcap": {"mcap"},
    ".db3": {"db3"},
    ".bag": {"bag"},
    ".log": {"text", "gzip"},
    ".clf": {"text", "gzip"},
    ".gz": {"text", "gzip"},
    ".txt": {"text", "gzip"},
}
_MAGIC = (
    (b"\x89MCAP", "mcap"),
    (b"SQLite format 3\x00", "db3"),
    (b"#ROSBAG V2.0", "bag"),
    (b"\x1f\x8b", "gzip"),
)


def sniff(path: str | Path) -> str:
    """The kind of content at ``path``: a key of :data:`KINDS`.

    Examples
    --------
    >>> sniff("aces-corrected.log.gz")  # doctest: +SKIP
    'gzip'
    """
    path = Path(path)
    if path.is_dir():
        if (path / "metadata.yaml").exists() or any(p.suffix in (".mcap", ".db3") for p in path.iterdir()):
            return "ros2-dir"
        raise InputError(f"{path} is a directory but not a ROS 2 bag (no metadata.yaml, .mcap or .db3 inside)")
    try:
        with path.open("rb") as fh:
            head = fh.read(4096)
    except FileNotFoundError:
        raise InputError(f"log {path} does not exist") from None
    except OSError as err:
        raise InputError(f"cannot read {path}: {err.strerror or err}") from None
    if not head.strip():
        return "empty"
    for magic, kind in _MAGIC:
        if head.startswith(magic):
            return kind
    control = sum(1 for b in head if b < 32 and b not in b"\t\n\r\f\v")
    if b"\x00" in head or control > len(head) // 100:
        return "binary"
    return "text"


def _suffix(path: Path) -> str:
    return path.suffix.lower()


def log_format(path: str | Path) -> str:
    """``"carmen"`` or the bag kind (``"mcap"``, ``"db3"``, ``"bag"``, ``"ros2-dir"``), checked against the name.

    Raises
    ------
    InputError
        The file is missing, empty, of an unknown kind, or holds something else than its name says.
    """
    path = Path(path)
    kind = sniff(path)
    if kind == "empty":
        raise InputError(f"{path} is empty; expected a CARMEN log or a ROS bag")
    expected = _EXPECTED.get(_suffix(path))
    if kind != "ros2-dir" and expected is not None and kind not in expected:
        wanted = "a CARMEN log (text or gzip)" if "text" in expected else KINDS[next(iter(expected))]
        raise InputError(f"{path} is named like {wanted} but holds {KINDS[kind]}")
    if kind == "binary":
        raise InputError(
            f"{path} holds {KINDS[kind]}; expected a CARMEN log (.log, .log.gz) or a ROS bag (.bag, .db3, .mcap)"
        )
    return "carmen" if kind in ("text", "gzip") else kind


def read_log(
    path: str | Path,
    *,
    scan_topic: str = "/scan",
    odom_topic: str | None = "/odom",
    laser: str = "front",
) -> tuple[Recording, str]:
    """Read a CARMEN log or a ROS bag into a :class:`Recording`; also return its format (see :func:`log_format`).

    Examples
    --------
    >>> rec, fmt = read_log("run.mcap")  # doctest: +SKIP
    >>> fmt  # doctest: +SKIP
    'mcap'
    """
    fmt = log_format(path)
    if fmt == "carmen":
        from contourfollow.io.carmen import read_carmen

        return read_carmen(path, laser=laser), fmt
    from contourfollow.io.rosbag import read_bag

    return read_bag(path, scan_topic, odom_topic), fmt
