"""placeholder"""
def register(subparsers, common) -> None:
    pass
