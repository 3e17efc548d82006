"""python3 -m facelinked: see facelinked.cli."""
import sys

from .cli import main

sys.exit(main())
