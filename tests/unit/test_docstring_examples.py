"""The examples in the docstrings run and print what they show (doctest over every module of the package)."""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import contourfollow


def test_every_docstring_example_gives_what_it_shows() -> None:
    attempted, failures, modules = 0, [], 0
    for info in pkgutil.walk_packages(contourfollow.__path__, "contourfollow."):
        try:
            module = importlib.import_module(info.name)
        except ImportError as err:  # an optional extra (ROS 2) that this environment does not have
            assert "rclpy" in str(err) or "ir_sim" in str(err) or "irsim" in str(err), (info.name, err)
            continue
        modules += 1
        result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, report=False)
        attempted += result.attempted
        if result.failed:
            failures.append(f"{info.name}: {result.failed} of {result.attempted}")
    assert not failures, failures
    assert modules > 50 and attempted > 40  # the examples were found and run
