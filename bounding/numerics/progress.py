"""Progress bars for long work: tqdm on a terminal, nothing otherwise (and nothing without tqdm)."""
from __future__ import annotations

import sys


class _NoBar:
    def update(self, k=1):
        pass

    def close(self):
        pass

    def set_postfix_str(self, s):
        pass


def progress(total: int, desc: str):
    """A bar of `total` steps on stderr, shown only when stderr is a terminal."""
    try:
        from tqdm import tqdm
    except ImportError:
        return _NoBar()
    return tqdm(total=total, desc=desc, disable=None, file=sys.stderr)
