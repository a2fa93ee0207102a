"""``python -m primitive_anything_addon abstract ...``: see cli.py."""
import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
