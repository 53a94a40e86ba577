"""Placeholder: this command group is being written (see the issue tracker)."""


def register(subparsers, common) -> None:
    return None
