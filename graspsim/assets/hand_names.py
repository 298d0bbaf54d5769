"""The names of graspsim's hands, with no imports: what a hand may be called, the hands built in,
and the default. :mod:`graspsim.assets.hands` (the registry) and
:mod:`graspsim.assets.user_hands` (``graspsim hand add``) both read them, so neither imports the
other to learn them."""

from __future__ import annotations

import re

#: A hand's name: lower-case letters, digits and ``_``.
NAME_PATTERN = re.compile(r"[a-z0-9_]+")
#: The hands that ship with graspsim (the registry builds their specs).
BUILT_IN_HANDS: tuple[str, ...] = ("barrett", "parallel_jaw")
#: The hand of a grasp, dataset or command that names none.
DEFAULT_HAND = "barrett"


def is_default_hand(name: str) -> bool:
    """Whether ``name`` is the default hand, whose name grasp JSON and dataset configs leave out
    (so the files and hashes written before there were other hands stay as they were)."""
    return name == DEFAULT_HAND
