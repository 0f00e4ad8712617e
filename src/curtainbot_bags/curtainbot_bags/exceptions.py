"""The package's one root exception."""

from __future__ import annotations


class BagsError(Exception):
    """Any failure of curtainbot_bags: a bag that cannot be read or written, a bad config."""
