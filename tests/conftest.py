import os
import sys

sys.path.insert(0, os.path.dirname(__file__))


def pytest_collection_modifyitems(items):
    """The checks marked slow first: under pytest-xdist the long ones start at once and the
    short ones fill the workers around them (the order within each group is kept)."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)
